// Path tracing a frame: unidirectional paths with next-event estimation and multiple importance
// sampling (power heuristic), Russian roulette, tiles in parallel. The Renderer is built once per
// scene (BVH, light tables) and renders any number of frames from any camera.
#pragma once

#include "accel/accelerator.h"
#include "camera/camera.h"
#include "camera/camera_path.h"
#include "core/sampler.h"
#include "film/film.h"
#include "film/render_output.h"
#include "integrator/lights.h"
#include "scene/scene.h"

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <stdexcept>
#include <vector>

namespace orbitrace {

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

// Every ray a render traced, for replaying the integrator's exact ray mix against raw Embree
// (bench/). Tiles append in completion order.
struct RayLog {
    std::mutex mutex;
    std::vector<Ray> camera, closest, shadow;  // closest = bounce and alpha-skip rays
};

// Thrown by Renderer::render when RenderControl::cancel became true: nothing of the frame is kept.
struct RenderCancelled : std::runtime_error {
    RenderCancelled() : std::runtime_error("render cancelled") {}
};

struct RenderControl {
    std::function<void(int done, int total)> on_tile;  // called from worker threads
    const std::atomic<bool>* cancel = nullptr;          // checked between tiles
    std::atomic<uint64_t>* rays_traced = nullptr;       // if set, rays of finished tiles are added (progress)
    RayLog* ray_log = nullptr;                          // if set, every ray traced is recorded (slow)
};

class Renderer {
public:
    // The scene and environment must outlive the renderer.
    // Both are kept by reference and must outlive the Renderer (a temporary is refused).
    Renderer(const Scene& scene, const Environment& environment);
    Renderer(const Scene&&, const Environment&) = delete;
    Renderer(const Scene&, const Environment&&) = delete;
    ~Renderer();

    const AccelStats& accel_stats() const { return m_accel_stats; }
    const Accelerator& accelerator() const { return *m_accel; }
    const LightSampler& lights() const { return *m_lights; }

    // Throws RenderCancelled if control.cancel became true.
    RenderOutput render(const FrameCamera& camera, const RenderSettings& settings, const RenderControl& control = {}) const;

    // One sample of one pixel, for debugging a NaN (--pixel x,y --sample s).
    vec3 trace_sample(const FrameCamera& camera, const RenderSettings& settings, int x, int y, int sample) const;

    // Camera pose and projection as the float basis the per-sample code uses: the world-space
    // direction through continuous pixel (px, py) is normalize(corner + px * du + py * dv).
    // Perspective: ray direction = corner + x du + y dv from origin. Orthographic: ray origin =
    // origin + corner + x du + y dv, direction forward.
    struct CameraBasis {
        vec3 origin, corner, du, dv;
        dvec3 forward_d, origin_d;
        bool orthographic = false;
    };

private:
    struct TraceCounters {
        uint64_t closest = 0, shadow = 0;
        std::vector<Ray>* log_camera = nullptr;  // set when the render records its rays
        std::vector<Ray>* log_closest = nullptr;
        std::vector<Ray>* log_shadow = nullptr;
    };
    // A camera sample: the ray, the sampler positioned after the camera's dimensions, and the
    // camera basis at the sample's time.
    struct CameraSample {
        Ray ray;
        Sampler sampler;
        const CameraBasis* basis = nullptr;
        int sample = 0;
    };
    // Pixel (x, y)'s camera samples first_sample, first_sample + 1, ... (at most kGroup). A
    // still camera's samples point at frame_basis; with a moving shutter sample j's basis is
    // made in moving[j].
    void camera_samples(const FrameCamera& camera, const CameraBasis& frame_basis, int x, int y, int first_sample,
                        std::span<CameraSample> out, std::span<CameraBasis> moving, PixelSeeds& seeds) const;
    // A closest-hit query already answered (trace_group traces a group's rays in one call).
    struct TracedHit {
        bool found = false;
        Hit hit;
    };
    // A path between bounces.
    struct PathState {
        PathState() = default;
        explicit PathState(const CameraSample& cs) { start(cs); }
        void start(const CameraSample& cs) {
            ray = cs.ray;
            sampler = cs.sampler;
            radiance = vec3(0.0f);
            beta = vec3(1.0f);
            prev_pdf = 0.0f;
            prev_p = cs.ray.origin;
            sample = uint32_t(cs.sample);
            absorbing = false;
            sigma = vec3(0.0f);
        }
        Ray ray;
        Sampler sampler;
        vec3 radiance{0.0f}, beta{1.0f};
        float prev_pdf = 0.0f;  // solid-angle pdf of the BSDF sample that made `ray`; 0 = camera ray
        vec3 prev_p{0.0f};
        uint32_t sample = 0;
        // Inside an absorbing volume (entered through a KHR_materials_volume surface): absorption
        // coefficient sigma per metre. One medium at a time: leaving any volume leaves it.
        bool absorbing = false;
        vec3 sigma{0.0f};
    };
    // Next-event estimation's shadow ray, and what it adds to the path when the segment is clear.
    struct ShadowQuery {
        bool wanted = false;
        Ray ray;
        vec3 p{0.0f};  // the shaded point (keys stochastic opacity along the segment)
        vec3 contribution{0.0f};
    };
    // The sampler's numbers for one bounce: (light choice, lobe choice), the point on the
    // light, the BSDF direction, and from the Russian-roulette bounce on its coin; with the
    // diffuse lobe's direction sample_cosine_hemisphere(bsdf), which depends on them alone.
    struct BounceSamples {
        float light_choice = 0.0f, lobe = 0.0f, light[2]{}, bsdf[2]{}, rr = 0.0f;
        vec3 cosine{0.0f, 0.0f, 1.0f};
        static BounceSamples draw(Sampler& s, bool with_rr) {
            BounceSamples b;
            s.next_2d(b.light_choice, b.lobe);
            s.next_2d(b.light[0], b.light[1]);
            s.next_2d(b.bsdf[0], b.bsdf[1]);
            if (with_rr) b.rr = s.next_hashed();  // a coin toss gains nothing from stratification
            b.cosine = sample_cosine_hemisphere(vec2(b.bsdf[0], b.bsdf[1]));
            return b;
        }
    };
    // A light sample for next-event estimation; found = false when the light gave none.
    struct LightPick {
        bool found = false;
        LightSample sample;
    };
    // Shades where the path's ray stopped (found = false: it escaped): emission, the first-hit
    // AOVs, an NEE query in `shadow` (the caller traces it), then the next ray. Returns false
    // when the path ends; a query made on the way must still be traced. The bounce's sampler
    // numbers are `drawn` (from draw_bounce_samples) or, when null, drawn from the path's sampler;
    // the light sample is `light` (taken with drawn's numbers) or, when null, taken here.
    bool shade(PathState& p, int bounce, bool found, const Hit& hit, const SurfaceHit& s, const CameraBasis& basis,
               const RenderSettings& settings, FirstHit* first, ShadowQuery& shadow, const BounceSamples* drawn,
               const LightPick* light) const;
    // shade's second half for either BSDF (GltfBsdf, or LayeredBsdf for Material::layered):
    // next-event estimation and the next ray.
    template <class Bsdf>
    bool scatter(PathState& p, int bounce, const SurfaceHit& s, const Material& mat, const vec3& ng, vec3 ns,
                 const vec3& wo, const Bsdf& bsdf, bool transmits, bool thin, const RenderSettings& settings,
                 ShadowQuery& shadow, const BounceSamples* drawn, const LightPick* light) const;
    // One path, one ray at a time: trace_sample's tracer, and the reference the batched tracer
    // is tested against.
    vec3 trace_path(const CameraSample& cs, const RenderSettings& settings, TraceCounters& counters) const;
    // Up to kGroup paths (one pixel's samples) in lock step: camera rays as packets, then per
    // bounce one Embree call for all bounce rays and one for all shadow rays. Gives the same
    // per-path radiance as trace_path.
    static constexpr int kGroup = 64;
    void trace_group(std::span<CameraSample> cams, const RenderSettings& settings, TraceCounters& counters,
                     std::span<vec3> radiance, std::span<FirstHit> first, PixelSeeds& seeds) const;
    // BounceSamples::draw for the paths `alive` (all at the same sampler dimension), in SIMD.
    static void draw_bounce_samples(std::span<PathState> paths, std::span<const uint16_t> alive, bool with_rr,
                                    PixelSeeds& seeds, std::span<BounceSamples> out);
    bool next_surface(Ray& ray, Sampler& sampler, Hit& hit, SurfaceHit& s, TraceCounters& c,
                      const TracedHit* known = nullptr) const;
    // Stochastic opacity along the segment is keyed on the sample index and the shaded point p.
    bool visible(Ray ray, uint32_t sample, const vec3& p, TraceCounters& c) const;

    const Scene& m_scene;
    const Environment& m_env;
    AccelStats m_accel_stats;
    std::unique_ptr<Accelerator> m_accel;
    std::unique_ptr<LightSampler> m_lights;
    bool m_has_alpha = false;
};

}  // namespace orbitrace
