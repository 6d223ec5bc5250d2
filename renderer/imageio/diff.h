// Numerical comparison of two images of the same size and channels (`orbitrace diff`, golden
// tests). B is the reference. Errors are per channel value, |a - b|, over all channels.
// Non-finite values: equal infinities are equal (depth is +inf where nothing was hit); a NaN, or
// an infinity the other image does not have at the same place, is a mismatch that makes every
// error metric infinite, so no threshold passes it.
#pragma once

#include "imageio/exr.h"
#include "imageio/image.h"

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace orbitrace {

struct DiffStats {
    int width = 0, height = 0, channels = 0;
    double rmse = 0;    // sqrt(mean (a - b)^2)
    double relmse = 0;  // mean (a - b)^2 / (b^2 + 0.01): squared error relative to the reference,
                        // the 0.01 keeps black pixels from dominating (Rousselle et al. 2011)
    double mae = 0;     // mean |a - b|
    double max_error = 0;           // max |a - b| ...
    int max_x = 0, max_y = 0, max_channel = 0;  // ... and where (top row is y = 0)
    std::size_t pixels_over = 0;    // pixels whose largest channel error exceeds pixel_threshold
    double fraction_over = 0;       // pixels_over / (width * height)
    double psnr = 0;    // 10 log10(1 / mean (a - b)^2), peak 1 (display white); +inf if equal
    std::size_t nonfinite_a = 0;    // NaN or Inf values in A
    std::size_t nonfinite_b = 0;
    std::size_t nonfinite_mismatch = 0;  // values where A and B are not both the same infinity
                                         // yet one of them is NaN or Inf
};

// Throws std::invalid_argument if the sizes or channel counts differ (callers check first and
// report the files). Any non-finite mismatch makes rmse, relmse, mae and max_error +inf and
// psnr -inf, and counts its pixel as an outlier.
DiffStats compare_images(const Image& a, const Image& b, double pixel_threshold);

// compare_images' relMSE of two RGB pixel lists of the same length: mean over pixels and channels
// of (x - ref)^2 / (ref^2 + 0.01), the noise measure of the benchmarks and tests.
double rel_mse(const std::vector<vec3>& x, const std::vector<vec3>& ref);

// Every image orbitrace writes, with channel names: EXRs through read_exr (all layers), other
// formats as one main layer named by channel count (Y; Y, A; R, G, B; R, G, B, A).
// Throws InputError naming the file.
ExrImage read_image_layers(const std::filesystem::path& file);

// The full channel names ("R", "albedo.R") of `image`, in read_exr's order.
std::vector<std::string> channel_names(const ExrImage& image);

// The channels of `image` named `names` (full names, e.g. "depth.Z"), interleaved in that
// order. Throws InputError naming `file` and the first missing channel.
Image extract_channels(const ExrImage& image, const std::vector<std::string>& names, const std::string& file);

// A false-colour PNG of the largest per-channel error of each pixel, |a - b| / scale mapped
// through matplotlib's "inferno" ramp (black = equal, yellow-white >= scale). scale <= 0 uses
// the largest error. Throws InputError naming the file if it cannot be written.
void write_diff_png(const std::filesystem::path& file, const Image& a, const Image& b,
                    double scale = 0);

}  // namespace orbitrace
