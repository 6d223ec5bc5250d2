// Path tracing a frame: unidirectional paths with next-event estimation and multiple importance
// sampling (power heuristic), Russian roulette, tiles in parallel. The Renderer is built once per
// scene (BVH, light tables) and renders any number of frames from any camera. This header is the
// public renderer; the path tracer's batching state is internal (integrator/path_tracer.h).
#pragma once

#include "accel/accelerator.h"
#include "camera/camera.h"
#include "camera/camera_path.h"
#include "film/render_output.h"
#include "integrator/lights.h"
#include "scene/scene.h"

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <vector>

namespace orbitrace {

namespace detail {
class PathTracer;
}

struct RenderSettings {
    int width = 640;
    int height = 480;
    int spp = 16;            // samples per pixel
    int max_depth = 8;       // indirect bounces after the first hit, as Cycles's "max bounces" (0 = direct only)
    int rr_depth = 3;        // Russian roulette from this bounce on; a huge value disables it
    uint32_t seed = 0;       // decorrelates renders of the same frame
    int threads = 0;         // 0 = all cores
    bool aovs = false;       // fill albedo / normal / depth / position
    bool film_transparent = false;  // camera rays that miss see nothing (the environment still lights)
    int tile_size = 8;       // px; small tiles keep the cores busy to the end of a small frame
                             // (16 px was 2-3 % slower on 64x64 frames with 2 threads)
    bool fixed_seed = false; // every frame gets frame 0's sample pattern (Blender without "animated seed")
    bool half_buffers = false;  // also fill RenderOutput::half (the denoiser's variance estimate)
    // Adaptive sampling: with noise_threshold > 0, spp is the most a pixel gets; every pixel
    // takes min_spp (0: max(4, spp / 64)), then passes double the samples of the pixels whose
    // relative error (Film::pixels_above_noise) is above the threshold. time_limit_s > 0 stops
    // between passes once the frame has taken that long.
    double noise_threshold = 0.0;
    int min_spp = 0;
    double time_limit_s = 0.0;
    // Bounce rays read textures at a MIP level from the path's footprint (PathState::texture_blur
    // in integrator/path_tracer.h; camera rays always read level 0); false reads level 0 always
    // (--texture-filter exact).
    bool texture_mips = true;
    // How next-event estimation chooses a light (integrator/lights.h; --light-sampler tree|power).
    LightSelection light_selection = LightSelection::tree;
};

// The sampler key's frame: the frame's own number, or 0 for every frame with fixed_seed.
uint32_t sample_pattern_frame(const RenderSettings& settings, double frame);

// The camera for one frame. With a path and a shutter > 0, each camera ray samples a time in
// [frame, frame + shutter) and the path gives the pose at that time (motion blur).
struct FrameCamera {
    PinholeProjection projection;
    CameraPose pose;                 // used when path is null
    const CameraPath* path = nullptr;
    double frame = 0.0;
    double shutter = 0.0;            // fraction of a frame
};

// Thrown by Renderer::render when RenderControl::cancel became true: nothing of the frame is kept.
struct RenderCancelled : std::runtime_error {
    RenderCancelled() : std::runtime_error("render cancelled") {}
};

struct RenderControl {
    std::function<void(int done, int total)> on_tile;  // called from worker threads
    const std::atomic<bool>* cancel = nullptr;          // checked between tiles
    std::atomic<uint64_t>* rays_traced = nullptr;       // if set, rays of finished tiles are added (progress)
};

class Renderer {
public:
    // The scene and environment are kept by reference and must outlive the Renderer (a
    // temporary is refused).
    Renderer(const Scene& scene, const Environment& environment);
    Renderer(const Scene&&, const Environment&) = delete;
    Renderer(const Scene&, const Environment&&) = delete;
    // With the caller's accelerator over the same scene instead of building Embree's, e.g. an
    // accel/RecordingAccelerator around another renderer's (bench/); accel_stats() is then empty.
    // A null accel builds Embree's, as the constructor above.
    Renderer(const Scene& scene, const Environment& environment, std::unique_ptr<Accelerator> accel);
    Renderer(const Scene&&, const Environment&, std::unique_ptr<Accelerator>) = delete;
    Renderer(const Scene&, const Environment&&, std::unique_ptr<Accelerator>) = delete;
    ~Renderer();

    const AccelStats& accel_stats() const { return m_accel_stats; }
    const Accelerator& accelerator() const { return *m_accel; }
    const LightSampler& lights() const { return *m_lights; }

    // Throws RenderCancelled if control.cancel became true.
    RenderOutput render(const FrameCamera& camera, const RenderSettings& settings, const RenderControl& control = {}) const;

    // One sample of one pixel, for debugging a NaN (--pixel x,y --sample s).
    vec3 trace_sample(const FrameCamera& camera, const RenderSettings& settings, int x, int y, int sample) const;

private:
    const Scene& m_scene;
    const Environment& m_env;
    AccelStats m_accel_stats;
    std::unique_ptr<Accelerator> m_accel;
    std::unique_ptr<LightSampler> m_lights;
    std::unique_ptr<const detail::PathTracer> m_tracer;  // integrator/path_tracer.h (internal)
};

}  // namespace orbitrace
