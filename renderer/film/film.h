// The film: what a frame's camera samples add up to. Tiles accumulate their pixels' samples on
// their own (FilmTile, one per worker at a time, as pbrt-v4's and Mitsuba 3's image blocks), the
// Film merges finished tiles and develops them into a RenderOutput: beauty and coverage, the AOV
// means, the denoiser's half-buffers, the non-finite sample report, and for adaptive sampling
// every pixel's sums across passes and the rule that picks the pixels of the next pass.
//
// Determinism: a pixel's sums are taken in sample order, in double, and tiles do not overlap, so
// the developed frame is the same whatever order the tiles are merged in and whichever thread
// merges them; the first non-finite sample reported is the first in scan order, not in time.
#pragma once

#include "core/math.h"
#include "film/render_output.h"

#include <atomic>
#include <cstdint>
#include <mutex>
#include <vector>

namespace orbitrace {

struct FilmOptions {
    int width = 0;
    int height = 0;
    bool aovs = false;          // albedo / normal / position / depth means
    bool half_buffers = false;  // the even / odd half means and the emitted mean (RenderOutput::half)
    bool adaptive = false;      // keep every pixel's sums between passes; RenderOutput::spp
};

// What a camera sample saw at its first hit, beside its radiance: whether it hit (coverage),
// the first-hit AOVs (filled when the render asks for AOVs) and what it saw emitted there (a
// light, the sky), which the half-buffers keep apart from the reflected light.
struct FirstHit {
    bool hit = false;
    vec3 albedo{0.0f}, normal{0.0f}, position{0.0f};
    float depth = 0.0f;
    vec3 emitted{0.0f};
    // The denoiser's albedo and normal (with the half-buffers): the first hit's, or behind a sharp
    // first bounce (a mirror, a clear coat, clear glass: PathState::features_behind) the second
    // hit's, the albedo tinted by that bounce (the sky's: the tint alone).
    vec3 feature_albedo{0.0f}, feature_normal{0.0f};
};

// What a pixel's samples add up to (sums in double, in sample order).
struct PixelAccum {
    dvec3 sum{0.0}, half_sum[2] = {dvec3(0.0), dvec3(0.0)}, emitted_sum{0.0};
    dvec3 albedo{0.0}, normal{0.0}, position{0.0};
    dvec3 feature_albedo{0.0}, feature_normal{0.0};  // with the half-buffers
    double depth = 0.0;
    double lum_even = 0.0;  // adaptive: sum of the even-numbered samples' luminances, and their count
    int even = 0;
    int half_valid[2] = {0, 0};
    int valid = 0, hits = 0;  // finite samples, and those of them that hit geometry
    int samples = 0;          // samples taken, finite or not
};

// With the half-buffers, a pixel's surface split (FilmTile::same_surface): the first hit's normal,
// position and depth (the pixel's first surface), the reflected light of all hits, and the sums of
// the hits on another surface. Kept beside PixelAccum, only when the half-buffers are asked for
// (adaptive sampling keeps every pixel's sums); in float, in sample order (deterministic like the
// rest): they are the denoiser's features, not the beauty.
struct SplitAccum {
    vec3 first_normal{0.0f}, first_position{0.0f};
    float first_depth = 0.0f;
    vec3 albedo1{0.0f}, normal1{0.0f}, position1{0.0f}, reflected1{0.0f}, reflected_hits{0.0f};
    int hits1 = 0;
};

class Film;

// The pixels [x0, x1) x [y0, y1) of a film while a worker samples them.
class FilmTile {
public:
    int x0() const { return m_x0; }
    int y0() const { return m_y0; }
    int x1() const { return m_x1; }
    int y1() const { return m_y1; }

    // Samples pixel (x, y) took so far (with adaptive sampling, in earlier passes too): the
    // number of its next sample.
    int samples(int x, int y) const { return m_pixels[index(x, y)].samples; }

    // Adds the pixel's next sample, number `sample`. Samples must come in order, as the sums are
    // kept in sample order. A non-finite radiance is dropped (the pixel is the mean of its finite
    // samples) and counted; the tile keeps the first one it saw.
    void add_sample(int x, int y, int sample, const vec3& radiance, const FirstHit& first) {
        PixelAccum& p = m_pixels[index(x, y)];
        ++p.samples;
        if (!all_finite(radiance)) {
            if (m_nonfinite++ == 0) {
                m_first_bad_x = x;
                m_first_bad_y = y;
                m_first_bad_sample = sample;
            }
            return;
        }
        p.sum += dvec3(radiance);
        if (m_adaptive && (sample & 1) == 0) {
            p.lum_even += luminance(radiance);
            ++p.even;
        }
        ++p.valid;
        if (m_half_buffers) {
            p.half_sum[sample & 1] += dvec3(radiance - first.emitted);
            p.emitted_sum += dvec3(first.emitted);
            ++p.half_valid[sample & 1];
        }
        if (first.hit) {
            if (m_half_buffers) split_sample(m_split[index(x, y)], p.hits == 0, first, radiance - first.emitted);
            ++p.hits;
            if (m_half_buffers) {
                p.feature_albedo += dvec3(first.feature_albedo);
                p.feature_normal += dvec3(first.feature_normal);
            }
            p.albedo += dvec3(first.albedo);
            p.normal += dvec3(first.normal);
            p.position += dvec3(first.position);
            p.depth += first.depth;
        }
    }

    uint64_t nonfinite_samples() const { return m_nonfinite; }

    // The surface split (with the half-buffers, for the denoiser): a hit is on the pixel's first
    // surface when its feature normal (FirstHit::feature_normal: behind a mirror, that of what the
    // mirror shows) is within ~25 degrees of the first hit's and its position within 2 %
    // of the first hit's depth from that hit's tangent plane; otherwise on "another" surface,
    // whose hits and feature sums are kept apart. A pixel straddling a crease or a depth edge is
    // then two parts, each with its own albedo, normal, position and share of the hits.
    static bool same_surface(const vec3& first_normal, const vec3& first_position, float first_depth, const FirstHit& hit) {
        return glm::dot(hit.feature_normal, first_normal) >= 0.9f &&
               std::abs(glm::dot(hit.position - first_position, first_normal)) <= 0.02f * std::abs(first_depth);
    }

private:
    static void split_sample(SplitAccum& p, bool first_hit, const FirstHit& first, const vec3& reflected) {
        p.reflected_hits += reflected;
        if (first_hit) {
            p.first_normal = first.feature_normal;
            p.first_position = first.position;
            p.first_depth = first.depth;
            return;
        }
        if (same_surface(p.first_normal, p.first_position, p.first_depth, first)) return;
        ++p.hits1;
        // The split is the denoiser's alone: its parts and which part a hit is on go by the
        // denoiser's features (behind a mirror, the surfaces it shows).
        p.albedo1 += first.feature_albedo;
        p.normal1 += first.feature_normal;
        p.position1 += first.position;
        p.reflected1 += reflected;
    }

    friend class Film;
    FilmTile(int x0, int y0, int x1, int y1, bool half_buffers, bool adaptive)
        : m_x0(x0), m_y0(y0), m_x1(x1), m_y1(y1), m_half_buffers(half_buffers), m_adaptive(adaptive),
          m_pixels(size_t(x1 - x0) * size_t(y1 - y0)), m_split(half_buffers ? m_pixels.size() : 0) {}
    size_t index(int x, int y) const { return size_t(y - m_y0) * size_t(m_x1 - m_x0) + size_t(x - m_x0); }

    int m_x0, m_y0, m_x1, m_y1;
    bool m_half_buffers, m_adaptive;
    std::vector<PixelAccum> m_pixels;  // row-major within the tile
    std::vector<SplitAccum> m_split;   // the same pixels' surface split, with the half-buffers only
    uint64_t m_nonfinite = 0;
    int m_first_bad_x = -1, m_first_bad_y = -1, m_first_bad_sample = -1;
};

class Film {
public:
    explicit Film(const FilmOptions& options);
    Film(const Film&) = delete;
    Film& operator=(const Film&) = delete;

    const FilmOptions& options() const { return m_options; }
    int width() const { return m_options.width; }
    int height() const { return m_options.height; }

    // A tile over [x0, x1) x [y0, y1) (clipped to the film). With adaptive sampling it starts from
    // the sums its pixels have from earlier passes, otherwise from nothing.
    FilmTile make_tile(int x0, int y0, int x1, int y1) const;

    // Develops the tile's pixels into the frame (and with adaptive sampling keeps their sums for
    // the next pass). Tiles that do not overlap may be merged from several threads at once, in
    // any order: the frame is the same.
    void merge(const FilmTile& tile);

    // Adaptive sampling's stopping rule (needs FilmOptions::adaptive): which pixels the next pass
    // samples. Per pixel: the difference between the mean of all samples and of the even-numbered
    // ones (the sampler is stratified, so this tracks the real error better than the iid
    // variance), relative to sqrt(mean^2 + 0.01); then averaged over the 3x3 neighbourhood (one
    // pixel's difference is itself noisy); the pixel stays active while that average is above the
    // threshold, so a pixel whose own first samples were lucky keeps sampling with its neighbours.
    // A firefly makes the difference large, so it asks for more samples, never fewer; a pixel
    // with non-finite samples and fewer than two finite ones keeps sampling. Decisions read only
    // pixel sums: the same for any thread count.
    std::vector<uint8_t> pixels_above_noise(double threshold) const;

    // The developed frame: what the merged tiles gave (pixels no tile reached stay black, with
    // infinite depth), the per-pixel sample counts (adaptive sampling), and the sample statistics:
    // camera_rays (samples taken), spp_mean and the non-finite report. Leaves the film empty.
    RenderOutput develop();

private:
    void develop_pixel(size_t i, const PixelAccum& p, const SplitAccum* split);

    FilmOptions m_options;
    RenderOutput m_out;
    std::vector<PixelAccum> m_sums;  // adaptive sampling: every pixel's sums; empty otherwise
    std::vector<SplitAccum> m_split_sums;  // adaptive sampling with the half-buffers: their surface split
    std::atomic<uint64_t> m_samples{0}, m_nonfinite{0};
    std::mutex m_report_mutex;  // the first non-finite sample, in m_out.stats
};

}  // namespace orbitrace
