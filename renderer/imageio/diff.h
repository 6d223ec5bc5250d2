// Numerical comparison of two images of the same size and channels (`orbitrace diff`, golden
// tests). B is the reference. Errors are per channel value, |a - b|, over all channels.
#pragma once

#include "imageio/image.h"

#include <cstddef>
#include <filesystem>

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
    std::size_t nonfinite_a = 0;    // NaN or Inf values in A
    std::size_t nonfinite_b = 0;
};

// Throws std::invalid_argument if the sizes or channel counts differ (callers check first and
// report the files). A NaN or Inf in either image makes every metric infinite (OIIO's compare
// treats their difference as infinite), so no threshold passes it.
DiffStats compare_images(const Image& a, const Image& b, double pixel_threshold);

// A false-colour PNG of the largest per-channel error of each pixel, |a - b| / scale mapped
// through matplotlib's "inferno" ramp (black = equal, yellow-white >= scale). scale <= 0 uses
// the largest error. Throws InputError naming the file if it cannot be written.
void write_diff_png(const std::filesystem::path& file, const Image& a, const Image& b,
                    double scale = 0);

}  // namespace orbitrace
