#include "imageio/preview.h"

#include "core/error.h"
#include "imageio/exr.h"
#include "imageio/oiio_plugin.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace orbitrace {
namespace {

// Picks the channels `indices` of every pixel of an interleaved buffer.
Image select_channels(int width, int height, int stride, const std::vector<float>& pixels,
                      const std::vector<int>& indices) {
    Image out{width, height, 3, std::vector<float>(size_t(width) * height * 3)};
    for (size_t p = 0; p < size_t(width) * height; ++p)
        for (int c = 0; c < 3; ++c) out.pixels[p * 3 + c] = pixels[p * stride + indices[c]];
    return out;
}

std::vector<int> rgb_indices(int channels) {
    if (channels >= 3) return {0, 1, 2};
    return {0, 0, 0};  // grey (and grey + alpha)
}

float srgb_encode(float linear) {
    return linear <= 0.0031308f ? 12.92f * linear
                                : 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
}

// Digits and '-' in a 3x5 pixel font, one row per 3 bits, top row first. A built-in font needs
// no FreeType font on the machine (OIIO's render_text does, and fails without one).
constexpr uint8_t kGlyphs[11][5] = {
    {7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1},
    {7, 4, 7, 1, 7}, {7, 4, 7, 5, 7}, {7, 1, 1, 1, 1}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7},
    {0, 0, 7, 0, 0}};
constexpr int kGlyphScale = 2;  // screen pixels per font pixel
constexpr int kLabelHeight = 5 * kGlyphScale + 2 * kGlyphScale;  // text plus a margin above

void draw_text(Image& image, int x0, int y0, const std::string& text, float value) {
    for (size_t k = 0; k < text.size(); ++k) {
        const int glyph = text[k] == '-' ? 10 : text[k] - '0';
        if (glyph < 0 || glyph > 10) continue;
        for (int row = 0; row < 5; ++row)
            for (int col = 0; col < 3; ++col) {
                if (!(kGlyphs[glyph][row] & (4 >> col))) continue;
                for (int dy = 0; dy < kGlyphScale; ++dy)
                    for (int dx = 0; dx < kGlyphScale; ++dx) {
                        const int x = x0 + int(k) * 4 * kGlyphScale + col * kGlyphScale + dx;
                        const int y = y0 + row * kGlyphScale + dy;
                        if (x < 0 || y < 0 || x >= image.width || y >= image.height) continue;
                        for (int c = 0; c < image.channels; ++c)
                            image.pixels[(size_t(y) * image.width + x) * image.channels + c] = value;
                    }
            }
    }
}

}  // namespace

Image read_preview_frame(const std::filesystem::path& file) {
    std::string extension = file.extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    if (extension == ".exr") {
        const ExrImage exr = read_exr(file);
        const ExrLayer* layer = exr.find_layer("");
        if (!layer) layer = &exr.layers.front();
        const int n = int(layer->channels.size());
        std::vector<int> indices = rgb_indices(n);
        // read_exr orders R, G, B first, but a main layer may also be, say, Y only.
        const auto at = [&](const char* name) {
            return int(std::find(layer->channels.begin(), layer->channels.end(), name) -
                       layer->channels.begin());
        };
        if (at("R") < n && at("G") < n && at("B") < n) indices = {at("R"), at("G"), at("B")};
        return select_channels(exr.width, exr.height, n, layer->pixels, indices);
    }
    const Image image = read_image(file);
    return select_channels(image.width, image.height, image.channels, image.pixels,
                           rgb_indices(image.channels));
}

Image tonemap_srgb(const Image& linear, double exposure_ev) {
    const float gain = float(std::exp2(exposure_ev));
    const std::vector<int> indices = rgb_indices(linear.channels);
    Image out{linear.width, linear.height, 3, std::vector<float>(size_t(linear.width) * linear.height * 3)};
    for (size_t p = 0; p < size_t(linear.width) * linear.height; ++p) {
        float rgb[3];
        bool nan = false;
        for (int c = 0; c < 3; ++c) {
            rgb[c] = linear.pixels[p * linear.channels + indices[c]];
            nan |= std::isnan(rgb[c]);
        }
        for (int c = 0; c < 3; ++c)
            out.pixels[p * 3 + c] =
                nan ? (c == 1 ? 0.0f : 1.0f) : srgb_encode(std::clamp(rgb[c] * gain, 0.0f, 1.0f));
    }
    return out;
}

Image resize_to_width(const Image& image, int width) {
    if (width <= 0) throw std::invalid_argument("resize_to_width: width must be positive");
    if (width == image.width) return image;
    // A very tall frame (1 x 16384) would become a thumbnail millions of pixels high: no side of
    // the result exceeds 16384 (the decoder's own limit), the aspect is kept and the width shrinks.
    constexpr double kMaxSide = 16384.0;
    const double h = double(image.height) * width / image.width;
    if (h > kMaxSide) width = std::max(1, int(std::lround(kMaxSide * image.width / image.height)));
    const int height = std::clamp(int(std::lround(std::min(h, kMaxSide))), 1, int(kMaxSide));
    if (width == image.width && height == image.height) return image;
    Image out;
    oiio_call(oiio_plugin().resize, image, width, height, out);
    return out;
}

Image make_contact_sheet(const std::vector<ContactSheetCell>& cells, const ContactSheetLayout& layout) {
    if (cells.empty()) throw std::invalid_argument("make_contact_sheet: no cells");
    const int count = int(cells.size());
    const int columns = std::min(count, layout.columns > 0
                                            ? layout.columns
                                            : int(std::ceil(std::sqrt(double(count)))));
    const int rows = (count + columns - 1) / columns;
    int cell_w = 0, cell_h = 0;
    for (const ContactSheetCell& c : cells) {
        cell_w = std::max(cell_w, c.image.width);
        cell_h = std::max(cell_h, c.image.height);
    }
    const int label_h = layout.labels ? kLabelHeight : 0;
    const int pad = std::max(0, layout.padding);
    Image sheet;
    sheet.width = columns * cell_w + (columns + 1) * pad;
    sheet.height = rows * (cell_h + label_h) + (rows + 1) * pad;
    sheet.channels = 3;
    sheet.pixels.assign(size_t(sheet.width) * sheet.height * 3, 0.1f);
    for (int i = 0; i < count; ++i) {
        const Image& thumb = cells[i].image;
        const int x0 = pad + (i % columns) * (cell_w + pad);
        const int y0 = pad + (i / columns) * (cell_h + label_h + pad);
        const std::vector<int> indices = rgb_indices(thumb.channels);
        for (int y = 0; y < thumb.height; ++y)
            for (int x = 0; x < thumb.width; ++x)
                for (int c = 0; c < 3; ++c)
                    sheet.pixels[(size_t(y0 + y) * sheet.width + x0 + x) * 3 + c] =
                        thumb.at(x, y, indices[c]);
        if (layout.labels)
            draw_text(sheet, x0, y0 + cell_h + 2 * kGlyphScale, std::to_string(cells[i].frame), 0.9f);
    }
    return sheet;
}

void write_png(const std::filesystem::path& file, const Image& display) {
    oiio_call(oiio_plugin().write_png, file, display);
}

// The writer itself is the plugin's; this side checks the calls' arguments.
struct GifWriter::Impl {
    void* gif = nullptr;
    int width = 0, height = 0;
    int frame_count = 0;
    int written = 0;
};

GifWriter::GifWriter(const std::filesystem::path& file, int width, int height, int frame_count,
                     double fps)
    : m_impl(std::make_unique<Impl>()) {
    Impl& g = *m_impl;
    g.width = width;
    g.height = height;
    g.frame_count = frame_count;
    if (width <= 0 || height <= 0 || frame_count <= 0 || !(fps > 0))
        throw std::invalid_argument("GifWriter: empty animation or bad frame rate");
    g.gif = oiio_call(oiio_plugin().gif_open, file, width, height, frame_count, fps);
}

GifWriter::~GifWriter() {
    if (m_impl && m_impl->gif) oiio_plugin().gif_destroy(m_impl->gif);
}

void GifWriter::add_frame(const Image& display) {
    Impl& g = *m_impl;
    if (display.width != g.width || display.height != g.height || display.channels != 3 ||
        g.written >= g.frame_count)
        throw std::invalid_argument("GifWriter::add_frame: wrong frame size or too many frames");
    oiio_call(oiio_plugin().gif_add_frame, g.gif, display);
    ++g.written;
}

void GifWriter::close() {
    Impl& g = *m_impl;
    if (g.written != g.frame_count)
        throw std::invalid_argument("GifWriter::close: " + std::to_string(g.written) + " of " +
                                    std::to_string(g.frame_count) + " frames written");
    oiio_call(oiio_plugin().gif_close, g.gif);
}

}  // namespace orbitrace
