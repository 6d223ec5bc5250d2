// A feature-guided denoiser for path-traced frames: NFOR-style first-order regression (Bitterli et
// al. 2016, "Nonlinearly Weighted First-order Regression for Denoising Monte Carlo Renderings") on
// the first-hit features, with weights from NL-means on two independent half-buffers (Rousselle et
// al. 2012/2013) cross-filtered, on radiance demodulated by the albedo. Pixels are row-major, top
// row first, as in RenderOutput. Deterministic: each output pixel is computed by one thread from
// the inputs alone, so the result is bit-identical for any thread count.
#pragma once

#include "core/math.h"
#include "film/render_output.h"

#include <array>
#include <span>
#include <vector>

namespace orbitrace {

struct DenoiseSettings {
    int window_radius = 8;     // px: neighbours within (2r+1)^2 enter each pixel's regression
    int patch_radius = 3;      // px: NL-means compares (2r+1)^2 patches
    // NL-means bandwidths, in units of the noise's standard deviation: each is a candidate filter,
    // and per pixel the one that does best is kept (k[0] must be > 0; a 0 ends the list).
    std::array<float, 4> k = {0.45f, 0.8f, 0.45f, 0.45f};
    // Per candidate, a factor on the exponent of the geometry's feature weights below (1: as
    // given; 0.1: ten times more tolerant of a neighbour's other normal or depth).
    std::array<float, 4> gate = {1.0f, 1.0f, 0.1f, 0.1f};
    // Per candidate, a Gaussian on the neighbour's distance, px (0: none, the whole window).
    std::array<float, 4> spatial = {0.0f, 0.0f, 0.0f, 4.0f};
    // The raw halves compete in the per-pixel choice too, their error estimated as raw_factor times
    // (u0 - u1)^2 (2: the same per-half comparison the filters get; 1 chose them far too often).
    bool raw_candidate = true;
    float raw_factor = 2.0f;
    // A partly covered pixel's reflected radiance is divided by its coverage too (then it is the
    // surface's, filtered with its covered neighbours, and multiplied back); with coverage_one_way
    // the coverage gate below holds only towards less covered neighbours.
    bool coverage_demodulate = true;
    bool coverage_one_way = true;
    int selection_radius = 6;  // px: a candidate's error is compared over (2r+1)^2 pixels
    // Per pixel the convex combination of the candidates that minimises their summed cross-half
    // error over the same window, instead of the one candidate with the least (combine_candidates);
    // combine_ridge, a share of the largest error added to the Gram matrix's diagonal; candidates
    // whose own error is more than (1 + combine_margin) times the best one's are left out.
    bool combine = true;
    float combine_ridge = 0.0f;
    float combine_margin = 0.5f;  // only candidates whose own error is at most (1 + margin) times the least
    bool sure = false;         // the error by SURE on each half, else by the other half's raw values
                               // (SURE with its own fit's divergence measured worse: bench/)
    float alpha = 1.0f;        // NL-means variance cancellation (Rousselle 2012)
    float normal_sigma = 0.1f; // feature weight exp(-(1 - n.n') / sigma)
    float plane_sigma = 1.5f;  // distance from a pixel's tangent plane, in pixel footprints
    float albedo_sigma = 0.15f;
    float coverage_sigma = 0.1f;  // feature weight exp(-dc^2 / (2 sigma^2)) on the coverage; 0 = none
    int feature_radius = 0;    // px: features box-prefiltered over (2r+1)^2; 0 = not (1 measured no better)
    // A partly covered pixel on an outline against the sky (a sky pixel within its window): its
    // coverage, 16 samples' fraction of hits, re-estimated from its (2r+1)^2 neighbours' coverages
    // (refined_coverage; docs/denoising.md). coverage_order 0 fits one straight edge through the
    // window, every neighbour's coverage predicted as the box pixel's area on the edge's covered
    // side; 1 / 2 fit a plane / a quadric in x, y to the partly covered neighbours' coverages
    // (measured worse). The fit is used where its residual per degree of freedom is within
    // coverage_residual times one pixel's binomial variance c (1 - c) / DenoiseInput::samples
    // (0 samples: off); elsewhere (a corner, two outlines) the pixel keeps its own. 0 = off.
    int coverage_radius = 1;
    int coverage_order = 0;
    float coverage_normal_sigma = 0.3f;    // neighbour weight exp(-(1 - n.n') / sigma): one surface's outline
    float coverage_gradient_sigma = 0.3f;  // orders 1, 2: the same on the direction to the covered side
    float coverage_residual = 0.3f;
    bool coverage_whole = true;     // order 0: also the all-hit / all-sky pixels beside an outline (a sliver below 1/16)
    bool coverage_corners = false;  // order 0: where no straight edge fits, a corner of two lines (fit_corner; ~1 %, bench)
    float coverage_spatial = 0.0f;  // order 0: a Gaussian of this sigma (px) on the neighbour's distance; 0 = none
    // A pixel straddling a crease or a depth edge (DenoiseInput::split: its hits on two surfaces)
    // is two parts: each part's radiance is taken from the filtered pixels of its own surface
    // within (2 split_radius + 1)^2 (wholly on one surface, its normal and plane, weighted by a
    // Gaussian of split_spatial px on the distance), demodulated by their albedo and remodulated by
    // the part's, and the two are mixed by the pixel's share of hits on each. 0 = off.
    int split_radius = 2;
    float split_spatial = 1.0f;
    float split_gap = 3.0f;  // only where the parts' mean positions are this many footprints apart (a depth edge)
    int split_order = 0;  // 0: the parts' neighbours' weighted mean; 1: a plane in x, y through them
    // At a crease (parts that meet), each part's radiance is the mean of the own parts of the split
    // pixels along the crease within (2 r + 1)^2 whose part is on the same surface, weighted by
    // its hits and a Gaussian of crease_spatial px (needs DenoiseInput::split_reflected). 0 = off.
    int crease_radius = 5;
    float crease_spatial = 3.0f;
    float crease_blend = 0.3f;  // the crease estimate's share, the filtered value's the rest (a fixed mix: bench)
    // A neighbour's part enters the crease estimate at most crease_cap times the pixel's own filtered
    // value (demodulated, per channel, + 0.01): those parts are raw, and a firefly in one was spread
    // along the crease to every pixel within reach (a lamp's glass in the courtyard). 0 = no cap.
    float crease_cap = 4.0f;
    // The outline of an emitter set into a surface: its pixels' share of samples on the emitter
    // re-estimated by the coverage's straight-edge fit (needs DenoiseInput::samples).
    bool emitter_edges = true;
    // Its corners, where no straight edge fits: a corner of two of the lines fitted beside them.
    bool emitter_corners = true;
    // And the pixels beside its outline that saw none of it (an edge's share below 1/16).
    bool emitter_dark = true;
    float corner_residual = 0.3f;  // fit_corner's residual test, as coverage_residual is fit_edge's
    // --temporal (denoise_frame_exr): a neighbouring frame's pixel is averaged in only where its
    // spatially denoised radiance (its guide) is within temporal_tolerance of the frame's own,
    // relative to the brighter channel of the frame's plus temporal_floor, plus what noise alone
    // explains: the two pixels' raw standard deviations, the reflected light's times
    // temporal_reflected_noise (the guides are filtered: far less noisy than the raw) and the
    // emitted light's times temporal_emitted_noise (not filtered: a lamp's anti-aliased edge).
    // Chosen on orbits of two real models and a 4-spp static hold (docs/denoising.md).
    float temporal_tolerance = 0.3f;
    float temporal_floor = 0.05f;
    float temporal_reflected_noise = 0.5f;
    float temporal_emitted_noise = 2.0f;
    int threads = 0;           // 0 = all cores
};

// One frame's buffers. half[0] and half[1] are two independent estimates of the reflected radiance
// (the means of the even and odd samples, RenderOutput::half); emitted, if not empty, is what the
// camera rays saw emitted (lights, the sky), added back unfiltered: a lamp coplanar with its
// ceiling shares its position and normal, and only this keeps it from bleeding; albedo, normal (unit or zero) and position are first-hit
// means over the samples that hit; coverage the fraction of samples that hit (0: the sky).
struct DenoiseInput {
    int width = 0;
    int height = 0;
    std::span<const vec3> half[2];
    std::span<const vec3> albedo, normal, position;
    std::span<const float> coverage;
    std::span<const vec3> emitted;
    // Camera samples per pixel the coverage is the fraction of (its noise: the coverage
    // regression needs it); 0 = unknown, the coverage is taken as it is.
    float samples = 0.0f;
    // The surface split (RenderOutput::split), or empty: per pixel the share of its hits on a
    // second surface, and the two parts' mean albedo, normal and position ([0] the first's).
    std::span<const float> split;
    std::span<const vec3> split_albedo[2], split_normal[2], split_position[2];
    std::span<const vec3> split_reflected[2];  // each part's mean reflected radiance, or empty
};

// The denoised radiance, width * height. Throws std::invalid_argument on inconsistent sizes.
std::vector<vec3> denoise(const DenoiseInput& in, const DenoiseSettings& settings = {});

// The coverage denoise() gives each pixel's output (DenoiseSettings::coverage_radius): the input's,
// but re-estimated along outlines against the sky where a local fit explains the neighbours.
std::vector<float> refined_coverage(const DenoiseInput& in, const DenoiseSettings& settings = {});

// What `orbitrace render --denoise` does to a frame rendered with RenderSettings::aovs and
// half_buffers: the raw beauty moves to out.noisy and rgba's R, G, B become the denoised radiance
// (A, the coverage, is kept).
void denoise_render_output(RenderOutput& out, const DenoiseSettings& settings = {});

}  // namespace orbitrace
