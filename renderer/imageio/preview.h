// Quick looks at rendered sequences: linear frames tone-mapped to display sRGB, contact sheets
// and animated GIFs. Display images are Images with 3 channels of sRGB-encoded values in [0, 1].
#pragma once

#include "imageio/image.h"

#include <filesystem>
#include <memory>
#include <vector>

namespace orbitrace {

// A frame as linear RGB (3 channels). EXR frames use their main layer's R, G, B (written by
// write_exr; AOV layers are ignored), other formats their first channels; grey is replicated.
// Throws InputError naming the file.
Image read_preview_frame(const std::filesystem::path& file);

// Linear -> display: c * 2^exposure_ev, clamped to [0, 1], then the sRGB transfer curve
// (IEC 61966-2-1; 0.18 -> 0.46). No tone curve beyond the clamp, so what clips is visible.
// Takes channels 0-2 (1 or 2 channels: grey); alpha is dropped, which shows premultiplied frames
// over black. A pixel with a NaN channel turns magenta, to be noticed.
Image tonemap_srgb(const Image& linear, double exposure_ev);

// Filtered resize to `width` keeping the aspect ratio (height at least 1). Resize linear values,
// before tone mapping, so that averaging is physically right.
// Keeps the aspect; no side of the result exceeds 16384 px (a very tall frame gets a narrower thumbnail).
Image resize_to_width(const Image& image, int width);

struct ContactSheetCell {
    int frame = 0;  // printed under the thumbnail when labels are on
    Image image;    // display sRGB
};

struct ContactSheetLayout {
    int columns = 0;     // 0: ceil(sqrt(cell count)), a roughly square grid
    int padding = 4;     // pixels around every cell
    bool labels = true;  // frame numbers under the thumbnails, in a built-in 3x5 pixel font
};

// The cells left to right, top to bottom on a dark grey background.
Image make_contact_sheet(const std::vector<ContactSheetCell>& cells, const ContactSheetLayout& layout);

// 8-bit PNG of a display image. Throws InputError naming the file if it cannot be written.
void write_png(const std::filesystem::path& file, const Image& display);

// An animated GIF, written frame by frame so a long sequence is never all in memory. GIF stores
// frame delays in 1/100 s, so the rate is rounded (24 fps plays at 25) and colours are quantised
// to 256 per frame by OIIO. The GIF loops forever.
class GifWriter {
public:
    GifWriter(const std::filesystem::path& file, int width, int height, int frame_count, double fps);
    ~GifWriter();
    GifWriter(const GifWriter&) = delete;
    GifWriter& operator=(const GifWriter&) = delete;

    void add_frame(const Image& display);  // width x height, 3 channels; frame_count of them
    void close();                          // throws InputError naming the file on failure

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

}  // namespace orbitrace
