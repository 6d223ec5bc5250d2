// Internal to the integrator, not part of orbitrace's API (Renderer in render.h is): the path
// tracer behind Renderer, and the batching state it keeps between bounces. A pixel's samples run
// in lock step as a group of up to kGroup paths: camera rays as packets, then per bounce one
// Embree call for all bounce rays and one for all shadow rays. trace_path is the one path at a
// time tracer (--pixel's, and the reference the batched tracer is tested against).
#pragma once

#include "accel/accelerator.h"
#include "camera/camera.h"
#include "core/sampler.h"
#include "film/film.h"
#include "integrator/lights.h"
#include "integrator/render.h"
#include "integrator/surface.h"
#include "scene/scene.h"

#include <cstdint>
#include <span>

namespace orbitrace::detail {

// Up to kGroup paths (one pixel's samples) are traced together.
inline constexpr int kGroup = 64;

// Camera pose and projection as the float basis the per-sample code uses: the world-space
// direction through continuous pixel (px, py) is normalize(corner + px * du + py * dv).
// Perspective: ray direction = corner + x du + y dv from origin. Orthographic: ray origin =
// origin + corner + x du + y dv, direction forward.
struct CameraBasis {
    vec3 origin, corner, du, dv;
    dvec3 forward_d, origin_d;
    bool orthographic = false;
};
// The pixel -> direction map of PinholeProjection::direction_camera, folded into world space
// once per pose (in double).
CameraBasis make_basis(const CameraPose& pose, const PinholeProjection& proj);

// Rays a tile traced (RenderStats; bench/ checks them against accel/RecordingAccelerator's log).
struct TraceCounters {
    uint64_t closest = 0, shadow = 0;
};

// A camera sample: the ray, the sampler positioned after the camera's dimensions, and the
// camera basis at the sample's time.
struct CameraSample {
    Ray ray;
    Sampler sampler;
    const CameraBasis* basis = nullptr;
    int sample = 0;
};

// A closest-hit query already answered (trace_group traces a group's rays in one call).
struct TracedHit {
    bool found = false;
    Hit hit;
};

// A path between bounces.
// A lobe this smooth or smoother (BsdfSample::roughness, sqrt of GGX alpha) shows an image of its
// surroundings, which its own surface's albedo and normal do not predict: behind such a first
// bounce, the denoiser's features are the second hit's (FirstHit::feature_albedo; Cycles and OIDN
// do the same; docs/denoising.md, "Sharp reflections").
inline constexpr float kSharpRoughness = 0.2f;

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
        prev_n = vec3(0.0f);
        sample = uint32_t(cs.sample);
        absorbing = false;
        sigma = vec3(0.0f);
        texture_blur = 0.0f;
        features_behind = false;
    }
    Ray ray;
    Sampler sampler;
    vec3 radiance{0.0f}, beta{1.0f};
    // The first bounce left through a sharp lobe: the second hit writes the denoiser's features,
    // its albedo tinted by that bounce's weight (feature_tint, at most 1).
    bool features_behind = false;
    vec3 feature_tint{1.0f};
    float prev_pdf = 0.0f;  // solid-angle pdf of the BSDF sample that made `ray`; 0 = camera ray
    vec3 prev_p{0.0f};
    vec3 prev_n{0.0f};  // LightSampler::receiver_normal at prev_p: the light tree's pdf of an emitter hit depends on it
    uint32_t sample = 0;
    // Inside an absorbing volume (entered through a KHR_materials_volume surface): absorption
    // coefficient sigma per metre. One medium at a time: leaving any volume leaves it.
    bool absorbing = false;
    vec3 sigma{0.0f};
    // The width, as a fraction of each texture, over which the surface the ray finds is read
    // (Texture::sample's blur; RenderSettings::texture_mips). 0 for camera rays; after each
    // bounce at least kBounceTextureBlur x the roughness of the lobe sampled (BsdfSample), so a
    // mirror, glass or clearcoat keeps what it shows sharp and a diffuse bounce reads a small,
    // cache-resident MIP level.
    float texture_blur = 0.0f;
};

// 1/64 of the image after a diffuse bounce (roughness 1): Cycles's default texture blur for
// diffuse bounces (0.0156, its OIIO texture-cache path), 32 texels of a 2048-texel image: level 5.
inline constexpr float kBounceTextureBlur = 1.0f / 64.0f;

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

// Where a bounce's sampler numbers (BounceSamples) and its light sample come from, the typed
// mode of PathTracer::shade. The same numbers either way, so both give the same path.
// DrawPerPath: drawn from the path's own sampler as the path goes (one path at a time, and a
// group whose alpha skips put its paths' samplers out of step).
struct DrawPerPath {};
// DrawnForGroup: drawn for all of a group's paths at once (draw_bounce_samples, in SIMD) and the
// light sample taken with them before shading.
struct DrawnForGroup {
    const BounceSamples& numbers;
    const LightPick& light;  // found = false when the scene has no lights
};

class PathTracer {
public:
    // Everything is kept by reference and must outlive the tracer.
    PathTracer(const Scene& scene, const Environment& environment, const Accelerator& accel, const LightSampler& lights);

    // Pixel (x, y)'s camera samples first_sample, first_sample + 1, ... (at most kGroup). A
    // still camera's samples point at frame_basis; with a moving shutter sample j's basis is
    // made in moving[j].
    void camera_samples(const FrameCamera& camera, const CameraBasis& frame_basis, int x, int y, int first_sample,
                        std::span<CameraSample> out, std::span<CameraBasis> moving, PixelSeeds& seeds) const;
    // One path, one ray at a time: trace_sample's tracer, and the reference the batched tracer
    // is tested against.
    vec3 trace_path(const CameraSample& cs, const RenderSettings& settings, TraceCounters& counters) const;
    // Up to kGroup paths (one pixel's samples) in lock step: camera rays as packets, then per
    // bounce one Embree call for all bounce rays and one for all shadow rays. Gives the same
    // per-path radiance as trace_path.
    void trace_group(std::span<CameraSample> cams, const RenderSettings& settings, TraceCounters& counters,
                     std::span<vec3> radiance, std::span<FirstHit> first, PixelSeeds& seeds) const;

private:
    // Shades where the path's ray stopped (found = false: it escaped): emission, at bounce 0 the
    // sample's first hit in `first`, an NEE query in `shadow` (the caller traces it), then the
    // next ray. Returns false when the path ends; a query made on the way must still be traced.
    // `numbers` says where the bounce's sampler numbers and light sample come from: DrawPerPath
    // or DrawnForGroup.
    template <class Numbers>
    bool shade(PathState& p, int bounce, bool found, const Hit& hit, const SurfaceHit& s, const CameraBasis& basis,
               const RenderSettings& settings, FirstHit& first, ShadowQuery& shadow, const Numbers& numbers) const;
    // shade's second half for either BSDF (GltfBsdf, or LayeredBsdf for Material::layered):
    // next-event estimation and the next ray.
    template <class Bsdf, class Numbers>
    bool scatter(PathState& p, int bounce, const SurfaceHit& s, const Material& mat, const vec3& ng, vec3 ns,
                 const vec3& wo, const Bsdf& bsdf, bool transmits, bool thin, const RenderSettings& settings,
                 ShadowQuery& shadow, const Numbers& numbers) const;
    // BounceSamples::draw for the paths `alive` (all at the same sampler dimension), in SIMD.
    static void draw_bounce_samples(std::span<PathState> paths, std::span<const uint16_t> alive, bool with_rr,
                                    PixelSeeds& seeds, std::span<BounceSamples> out);
    bool next_surface(Ray& ray, Sampler& sampler, Hit& hit, SurfaceHit& s, TraceCounters& c,
                      const TracedHit* known = nullptr) const;
    // Stochastic opacity along the segment is keyed on the sample index and the shaded point p.
    bool visible(Ray ray, uint32_t sample, const vec3& p, TraceCounters& c) const;
    // visible's walk over the alpha surfaces of a segment that no opaque surface blocks.
    bool walk_alpha(Ray ray, uint32_t sample, const vec3& p, TraceCounters& c) const;

    const Scene& m_scene;
    const Environment& m_env;
    const Accelerator& m_accel;
    const LightSampler& m_lights;
    bool m_has_alpha = false;
};

}  // namespace orbitrace::detail
