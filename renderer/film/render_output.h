// A rendered frame as the film develops it: beauty, coverage, AOVs, the denoiser's half-buffers,
// the samples each pixel took, and the render's statistics.
#pragma once

#include "core/math.h"

#include <array>
#include <cstdint>
#include <vector>

namespace orbitrace {

struct RenderStats {
    uint64_t camera_rays = 0;
    uint64_t closest_rays = 0;   // all closest-hit queries (camera + bounces + alpha skips)
    uint64_t shadow_rays = 0;    // all occlusion queries
    uint64_t nonfinite_samples = 0;  // NaN/Inf samples, dropped
    int first_nonfinite_x = -1, first_nonfinite_y = -1, first_nonfinite_sample = -1;
    double spp_mean = 0.0;       // camera samples per pixel, on average (below spp with adaptive sampling)
    double seconds = 0.0;
};

struct RenderOutput {
    int width = 0;
    int height = 0;
    std::vector<vec4> rgba;      // linear radiance; A = fraction of camera samples that hit geometry
    std::vector<vec3> albedo;    // first-hit AOVs (pixel means over samples that hit); empty unless requested
    std::vector<vec3> normal;    // world-space shading normal
    std::vector<vec3> position;  // world-space position
    std::vector<float> depth;    // camera-space distance along -Z; +inf where nothing was hit
    // With RenderSettings::half_buffers: the mean reflected radiance (the sample's radiance minus
    // what its camera ray saw emitted) of the even-numbered samples (half[0]) and of the odd ones
    // (half[1]), two independent estimates whose difference measures the noise; and the mean over
    // all samples of what the camera rays saw emitted (lights, the sky), which needs no denoising:
    // rgb = (half[0] + half[1]) / 2 + emitted, up to rounding and when both halves count alike.
    std::array<std::vector<vec3>, 2> half;
    std::vector<vec3> emitted;
    // With the half-buffers too, the denoiser's albedo and normal (FirstHit::feature_albedo): the
    // albedo and normal AOVs, but behind a sharp first bounce the second hit's. Means over the
    // hits, the normal normalised.
    std::vector<vec3> feature_albedo, feature_normal;
    // With the half-buffers too, the surface split (FilmTile::same_surface): the share of the hits
    // on another surface than the first hit's (0 where every hit is on one), and the two parts'
    // mean albedo, normal (unit) and position: [0] the first surface's, [1] the other's.
    std::vector<float> split;
    std::array<std::vector<vec3>, 2> split_albedo, split_normal, split_position, split_reflected;  // reflected: mean radiance less emission
    std::vector<float> spp;      // adaptive sampling: the samples each pixel took; empty otherwise
    std::vector<vec3> noisy;     // the raw beauty of a denoised frame (rgba then holds the denoised one)
    RenderStats stats;
};

}  // namespace orbitrace
