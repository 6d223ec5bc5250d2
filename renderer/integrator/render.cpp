// Renderer: the frame's tiles in parallel, each sampling its pixels with the path tracer
// (path_tracer.h) into a FilmTile, merged into the frame's Film; adaptive sampling's passes.
#include "integrator/render.h"

#include "film/film.h"
#include "integrator/path_tracer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

#include <algorithm>
#include <array>
#include <chrono>

namespace orbitrace {

namespace {

// Flush-to-zero and denormals-are-zero for the scope of a tile, as Embree asks of its callers
// (denormal arithmetic is slow; no radiance we keep is that small). The worker's previous mode
// is restored, so threads the renderer borrows are left as they were.
class DenormalsAreZero {
public:
#if defined(__SSE__)
    DenormalsAreZero() : m_saved(_mm_getcsr()) { _mm_setcsr(m_saved | 0x8040u); }  // FTZ | DAZ
    ~DenormalsAreZero() { _mm_setcsr(m_saved); }
    DenormalsAreZero(const DenormalsAreZero&) = delete;
    DenormalsAreZero& operator=(const DenormalsAreZero&) = delete;

private:
    unsigned m_saved;
#endif
};

}  // namespace

using detail::CameraBasis;
using detail::CameraSample;
using detail::kGroup;
using detail::make_basis;
using detail::TraceCounters;

uint32_t sample_pattern_frame(const RenderSettings& st, double frame) {
    return st.fixed_seed ? 0u : uint32_t(std::lround(frame));
}

Renderer::Renderer(const Scene& scene, const Environment& environment)
    : Renderer(scene, environment, nullptr) {}

Renderer::Renderer(const Scene& scene, const Environment& environment, std::unique_ptr<Accelerator> accel)
    : m_scene(scene), m_env(environment), m_accel(std::move(accel)) {
    if (!m_accel) m_accel = make_embree_accelerator(scene, &m_accel_stats);
    m_lights = std::make_unique<LightSampler>(scene, &environment);
    m_tracer = std::make_unique<detail::PathTracer>(scene, environment, *m_accel, *m_lights);
}

Renderer::~Renderer() = default;

RenderOutput Renderer::render(const FrameCamera& cam, const RenderSettings& st, const RenderControl& control) const {
    const auto start = std::chrono::steady_clock::now();
    // Adaptive sampling (noise_threshold > 0): passes over the frame, each doubling the samples
    // of the pixels whose estimated error is still above the threshold (Film::pixels_above_noise).
    const bool adaptive = st.noise_threshold > 0.0 && st.spp > 1;
    Film film({.width = st.width, .height = st.height, .aovs = st.aovs, .half_buffers = st.half_buffers, .adaptive = adaptive});
    const CameraBasis basis = make_basis(cam.path ? cam.path->pose_at(cam.frame) : cam.pose, cam.projection);
    const int ts = std::max(1, st.tile_size);
    const int tiles_x = (st.width + ts - 1) / ts, tiles_y = (st.height + ts - 1) / ts;
    const int tiles = tiles_x * tiles_y;
    std::atomic<int> done{0};
    std::atomic<uint64_t> closest{0}, shadow{0};
    std::atomic<bool> cancelled{false};
    std::vector<uint8_t> active;  // empty: every pixel
    int pass_end = st.spp;

    struct Scratch {  // per tile, reused for each of its pixels
        std::array<CameraSample, kGroup> cams;
        std::array<CameraBasis, kGroup> moving_bases;
        PixelSeeds seeds;
        std::array<vec3, kGroup> group_radiance;
        std::array<FirstHit, kGroup> group_first;
    };
    // One pixel's samples [its samples so far, s1) added to the tile, in sample order (so a pixel
    // sampled in several adaptive passes sums exactly what one pass would). False: cancelled.
    auto sample_pixel = [&](int x, int y, int s1, FilmTile& tile, Scratch& w, TraceCounters& c) {
        auto& [cams, moving_bases, seeds, group_radiance, group_first] = w;
        seeds.reset(Sampler::pixel_key(uint32_t(x), uint32_t(y), sample_pattern_frame(st, cam.frame), st.seed));
        const int s0 = tile.samples(x, y);
        for (int s = s0; s < s1; ++s) {
            const int k = (s - s0) % kGroup;
            if (k == 0) {  // the next group of this pixel's samples
                // A tile of a huge --spp can take minutes: stop within it when asked.
                if (control.cancel && control.cancel->load(std::memory_order_relaxed)) {
                    cancelled = true;
                    return false;
                }
                const int count = std::min(kGroup, s1 - s);
                m_tracer->camera_samples(cam, basis, x, y, s, {cams.data(), size_t(count)}, moving_bases, seeds);
                for (int j = 0; j < count; ++j) group_first[j] = FirstHit{};
                m_tracer->trace_group({cams.data(), size_t(count)}, st, c, group_radiance, group_first, seeds);
            }
            tile.add_sample(x, y, s, group_radiance[k], group_first[k]);
        }
        return true;
    };

    auto render_tile = [&](int tile_index) {
        if (control.cancel && control.cancel->load(std::memory_order_relaxed)) {
            cancelled = true;
            return;
        }
        const DenormalsAreZero ftz;
        const int x0 = (tile_index % tiles_x) * ts, y0 = (tile_index / tiles_x) * ts;
        FilmTile tile = film.make_tile(x0, y0, x0 + ts, y0 + ts);
        TraceCounters c;
        Scratch scratch;
        const int s1 = std::min(pass_end, st.spp);
        for (int y = tile.y0(); y < tile.y1(); ++y)
            for (int x = tile.x0(); x < tile.x1(); ++x) {
                if (!active.empty() && !active[size_t(y) * st.width + x]) continue;
                if (!sample_pixel(x, y, s1, tile, scratch, c)) return;
            }
        film.merge(tile);
        closest += c.closest;
        shadow += c.shadow;
        if (control.rays_traced) *control.rays_traced += c.closest + c.shadow;
        const int d = ++done;
        if (control.on_tile) control.on_tile(d, tiles);
    };

    tbb::task_arena arena(st.threads > 0 ? st.threads : tbb::task_arena::automatic);
    auto run_pass = [&] {
        done = 0;
        arena.execute([&] {
            tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), [&](const tbb::blocked_range<int>& r) {
                for (int t = r.begin(); t != r.end(); ++t) render_tile(t);
            });
        });
    };
    if (!adaptive) {
        run_pass();
    } else {
        // Pass 0 takes min_spp samples everywhere (a power of two: the sampler's strata); each
        // later pass doubles the samples of the pixels still active. A pass's decisions depend
        // only on pixel values, so the frame is the same for any thread count. time_limit_s stops
        // between passes: the image is then the one of the samples reached.
        int taken = std::clamp(st.min_spp > 0 ? st.min_spp : std::max(4, st.spp / 64), 1, st.spp);
        pass_end = taken;
        run_pass();
        while (!cancelled && taken < st.spp) {
            if (st.time_limit_s > 0.0 &&
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >= st.time_limit_s)
                break;
            active = film.pixels_above_noise(st.noise_threshold);
            if (std::find(active.begin(), active.end(), uint8_t(1)) == active.end()) break;
            taken = std::min(st.spp, taken * 2);
            pass_end = taken;
            run_pass();
        }
    }
    if (cancelled) throw RenderCancelled();

    RenderOutput out = film.develop();
    RenderStats& stats = out.stats;
    stats.closest_rays = closest;
    stats.shadow_rays = shadow;
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
}

vec3 Renderer::trace_sample(const FrameCamera& cam, const RenderSettings& st, int x, int y, int sample) const {
    TraceCounters c;
    const CameraBasis basis = make_basis(cam.path ? cam.path->pose_at(cam.frame) : cam.pose, cam.projection);
    PixelSeeds seeds(Sampler::pixel_key(uint32_t(x), uint32_t(y), sample_pattern_frame(st, cam.frame), st.seed));
    CameraSample cs;
    CameraBasis moving;
    m_tracer->camera_samples(cam, basis, x, y, sample, {&cs, 1}, {&moving, 1}, seeds);
    return m_tracer->trace_path(cs, st, c);
}

}  // namespace orbitrace
