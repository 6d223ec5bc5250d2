// LDR-FLIP (Andersson et al. 2020, "FLIP: A Difference Evaluator for Alternating Images"): the
// perceived difference of two displayed images, per pixel in [0, 1]. Written from the paper.
// Inputs are linear RGB; they are shown as `orbitrace preview` shows them at exposure 0
// (clamped to [0, 1]; the sRGB encoding FLIP would undo is skipped).
#pragma once

#include "imageio/image.h"

#include <vector>

namespace orbitrace {

// The paper's default observer: 0.7 m from a 0.7 m wide 3840-pixel monitor, 3840 pi / 180.
inline constexpr double kFlipPixelsPerDegree = 67.02064327658225;

struct FlipResult {
    double mean = 0.0;       // the number FLIP reports for an image pair
    double max = 0.0;
    std::vector<float> map;  // width * height per-pixel errors
};

// Colour: both images to YCxCz, each channel filtered with its contrast-sensitivity Gaussian(s)
// at `pixels_per_degree`, back to linear RGB clamped to [0, 1], to Hunt-adjusted L*a*b*, HyAB
// distance, raised to qc = 0.7 and mapped to [0, 1] (the lowest pc = 0.4 of the range to
// [0, pt = 0.95]). Features: edge and point detectors (first and second Gaussian derivatives,
// peak-to-trough 0.082 deg) on the achromatic channel; their largest change, scaled by 1/sqrt 2
// and raised to qf = 0.5, is df. Error = colour^(1 - df). Channels 0-2 are R, G, B.
// Throws std::invalid_argument if the sizes differ or an image has fewer than 3 channels.
FlipResult flip_ldr(const Image& test, const Image& reference,
                    double pixels_per_degree = kFlipPixelsPerDegree);

}  // namespace orbitrace
