// The path tracer: shading, next-event estimation, the one-path and the batched tracers.
#include "integrator/path_tracer.h"

#include "core/ray.h"
#include "core/sampler.h"
#include "integrator/bsdf.h"
#include "integrator/layers.h"
#include "integrator/shading_normal.h"
#include "integrator/surface.h"

#include <array>
#include <cassert>
#include <type_traits>

namespace orbitrace::detail {

namespace {

// KHR_materials_anisotropy's direction in the local frame scatter() shades in (the normal bent
// as there); none without a direction in the surface's plane.
Anisotropy local_anisotropy(const ShadingPoint& sp, const Material& mat, const vec3& ng, const vec3& ns, const vec3& wo) {
    if (!(sp.anisotropy > 0.0f)) return {};
    const Frame frame = Frame::from_normal(mat.normal_texture.valid() ? ensure_valid_reflection(ng, wo, ns) : ns);
    const vec3 d = frame.to_local(sp.anisotropy_direction);
    const vec2 xy(d.x, d.y);
    if (!(glm::length2(xy) > 1e-12f)) return {};
    return {sp.anisotropy, glm::normalize(xy)};
}

// The footprint of the ray leaving a surface through a lobe of this roughness (BsdfSample): never
// narrower than the one that arrived (PathState::texture_blur).
void widen_texture_blur(PathState& path, float roughness) {
    path.texture_blur = std::max(path.texture_blur, kBounceTextureBlur * std::clamp(roughness, 0.0f, 1.0f));
}

// Uniform [0,1) from a hash: stochastic alpha on shadow rays, where no sampler dimension is free.
float hash_to_unit(uint32_t h) { return to_unit_float(hash_u32(h)); }

uint32_t float_bits(float f) { return std::bit_cast<uint32_t>(f); }

// The batch draws run whole SIMD vectors (up to 16 lanes): the lanes past the n asked for, up to
// the arrays' capacity, are computed and ignored, which is cheaper than a remainder loop one
// lane at a time.
size_t simd_lanes(size_t n, size_t capacity) { return std::min((n + 15) & ~size_t(15), capacity); }

// Whether Russian roulette decides the path's continuation after this bounce: the one rule both
// the coin's draw (batched or not) and its use follow, so the sampler dimensions stay in step.
bool roulette_after(int bounce, const RenderSettings& st) { return bounce + 1 >= st.rr_depth; }

// The lobe's part below the geometric surface, folded above it: for a direction wi above the
// surface, the BSDF (times cosine) and pdf at its mirror image below (normal-mapped materials).
vec3 mirror_below(const vec3& w, const vec3& ng) { return w - 2.0f * glm::dot(w, ng) * ng; }
template <class Bsdf>
vec3 folded_eval(const Bsdf& bsdf, const Frame& frame, const vec3& wo_local, const vec3& wi, const vec3& ng) {
    const vec3 m = frame.to_local(mirror_below(wi, ng));
    return bsdf.eval(wo_local, m) * std::abs(m.z);
}
template <class Bsdf>
float folded_pdf(const Bsdf& bsdf, const Frame& frame, const vec3& wo_local, const vec3& wi, const vec3& ng) {
    return bsdf.pdf(wo_local, frame.to_local(mirror_below(wi, ng)));
}

// The bounce's numbers and light sample in shade's two modes (own: what DrawPerPath drew here).
const BounceSamples& bounce_numbers(const DrawnForGroup& group, const BounceSamples&) { return group.numbers; }
const BounceSamples& bounce_numbers(const DrawPerPath&, const BounceSamples& own) { return own; }
const LightPick& light_pick(const DrawnForGroup& group, const LightPick&) { return group.light; }
const LightPick& light_pick(const DrawPerPath&, const LightPick& own) { return own; }

}  // namespace

CameraBasis make_basis(const CameraPose& pose, const PinholeProjection& proj) {
    const dmat3 r = glm::mat3_cast(pose.orientation);
    if (proj.orthographic()) {  // the view rectangle, in metres, in the camera's plane
        const double half_h = proj.ortho_ymag, half_w = half_h * proj.aspect();
        const dvec3 du = r[0] * (2.0 * half_w / double(proj.width));
        const dvec3 dv = r[1] * (-2.0 * half_h / double(proj.height));
        const dvec3 corner = -r[0] * half_w + r[1] * half_h;
        return {vec3(pose.position), vec3(corner), vec3(du), vec3(dv), -r[2], pose.position, true};
    }
    const double tan_half = std::tan(0.5 * proj.yfov_rad), half_w = tan_half * proj.aspect();
    const dvec3 du = r[0] * (2.0 * half_w / double(proj.width));
    const dvec3 dv = r[1] * (-2.0 * tan_half / double(proj.height));
    const dvec3 corner = -r[2] - r[0] * half_w + r[1] * tan_half;
    return {vec3(pose.position), vec3(corner), vec3(du), vec3(dv), -r[2], pose.position};
}

PathTracer::PathTracer(const Scene& scene, const Environment& environment, const Accelerator& accel, const LightSampler& lights)
    : m_scene(scene), m_env(environment), m_accel(accel), m_lights(lights) {
    for (const Material& m : scene.materials) m_has_alpha |= m.has_alpha();
}

// Finds the next surface the ray really stops at: MASK texels below the cutoff and BLEND
// surfaces (with probability 1 - alpha, "stochastic opacity") are passed through.
bool PathTracer::next_surface(Ray& ray, Sampler& sampler, Hit& hit, SurfaceHit& s, TraceCounters& c,
                            const TracedHit* known) const {
    for (int skips = 0; skips < 256; ++skips) {
        if (skips == 0 && known) {
            if (!known->found) return false;
            hit = known->hit;
        } else {
            ++c.closest;
            if (!m_accel.intersect(ray, hit)) return false;
        }
        make_surface_hit(m_scene, hit, ray, s);
        const Material& m = m_scene.materials[s.material];
        if (!m.has_alpha()) return true;
        const float a = eval_opacity(m_scene, m, s);
        const bool pass = m.alpha_mode == AlphaMode::mask ? a < m.alpha_cutoff : sampler.next_1d() >= a;
        if (!pass) return true;
        ray.origin = offset_ray_origin(s.p, s.front_face ? -s.ng : s.ng);
        ray.tmax = std::isinf(ray.tmax) ? ray.tmax : ray.tmax - hit.t;
    }
    return false;
}

// True when nothing blocks the segment. With alpha-tested or blended surfaces in the scene,
// occlusion walks the hits and treats them stochastically, as camera and bounce rays do.
bool PathTracer::visible(Ray ray, uint32_t sample, const vec3& p, TraceCounters& c) const {
    ++c.shadow;
    if (!m_has_alpha) return !m_accel.occluded(ray);
    bool crosses_alpha = false;
    if (m_accel.occluded_opaque(ray, crosses_alpha)) return false;
    return !crosses_alpha || walk_alpha(ray, sample, p, c);
}

// The segment crosses alpha surfaces and no opaque one: each hit in turn decides (below the
// MASK cutoff, or with probability 1 - alpha for BLEND, it lets the light through). An opaque
// hit cannot occur here, short of round-off at the segment's ends; it blocks as before.
bool PathTracer::walk_alpha(Ray ray, uint32_t sample, const vec3& p, TraceCounters& c) const {
    const uint32_t noise = hash_combine(sample, float_bits(p.x) ^ float_bits(p.z));
    for (int skips = 0; skips < 256; ++skips) {
        Hit hit;
        ++c.closest;
        if (!m_accel.intersect(ray, hit)) return true;
        // The material first: an opaque hit needs no surface reconstruction.
        const Material& m = m_scene.materials[m_scene.material_of(hit.instance, hit.prim)];
        if (!m.has_alpha()) return false;
        const SurfaceHit s = make_surface_hit(m_scene, hit, ray);
        const float a = eval_opacity(m_scene, m, s);
        const bool pass = m.alpha_mode == AlphaMode::mask
                              ? a < m.alpha_cutoff
                              : hash_to_unit(hash_combine(noise, float_bits(hit.t) ^ uint32_t(skips))) >= a;
        if (!pass) return false;
        ray.origin = offset_ray_origin(s.p, s.front_face ? -s.ng : s.ng);
        if (!std::isinf(ray.tmax)) ray.tmax -= hit.t;
    }
    return false;
}

void PathTracer::camera_samples(const FrameCamera& cam, const CameraBasis& frame_basis, int x,
                              int y, int first_sample, std::span<CameraSample> out, std::span<CameraBasis> moving,
                              PixelSeeds& seeds) const {
    const size_t n = out.size();
    std::array<uint32_t, kGroup> index{};
    for (size_t j = 0; j < n; ++j) index[j] = reverse_bits(uint32_t(first_sample) + uint32_t(j));
    const std::span<const uint32_t> lanes{index.data(), simd_lanes(n, kGroup)};
    // Dimension 0: the position in the pixel (box filter: uniform over it); 1: the time in the
    // shutter, drawn with or without one, so that turning motion blur on changes nothing but
    // the blur (the rest of the sample sequence stays the same).
    std::array<float, kGroup> jx, jy, u_time;
    draw_2d(lanes, seeds.at(0), jx.data(), jy.data());
    draw_1d(lanes, seeds.at(1), u_time.data());
    for (size_t j = 0; j < n; ++j) {
        CameraSample& cs = out[j];
        cs.sample = first_sample + int(j);
        cs.sampler = Sampler(uint32_t(cs.sample), seeds);
        cs.sampler.skip(2);
        // A still camera's basis is computed once per frame; a moving shutter needs one per ray.
        cs.basis = &frame_basis;
        if (cam.path && cam.shutter > 0.0) {
            moving[j] = make_basis(cam.path->pose_at(cam.frame + cam.shutter * double(u_time[j])), cam.projection);
            cs.basis = &moving[j];
        }
        const CameraBasis& b = *cs.basis;
        const vec3 on_plane = b.corner + (float(x) + jx[j]) * b.du + (float(y) + jy[j]) * b.dv;
        cs.ray = b.orthographic ? Ray{b.origin + on_plane, vec3(b.forward_d)} : Ray{b.origin, glm::normalize(on_plane)};
    }
}

template <class Numbers>
bool PathTracer::shade(PathState& path, int bounce, bool found, const Hit& hit, const SurfaceHit& s,
                       const CameraBasis& basis, const RenderSettings& st, FirstHit& first, ShadowQuery& shadow,
                       const Numbers& numbers) const {
    shadow.wanted = false;
    const Ray& ray = path.ray;
    vec3& radiance = path.radiance;
    vec3& beta = path.beta;
    float& prev_pdf = path.prev_pdf;
    if (!found) {
        if (bounce == 1 && path.features_behind) first.feature_albedo = path.feature_tint;  // the sky behind a mirror
        if (!m_env.is_black() && !(bounce == 0 && st.film_transparent)) {
            const vec3 le = m_env.eval(ray.direction);
            const float w = prev_pdf > 0.0f ? power_heuristic(prev_pdf, m_lights.pdf_environment(st.light_selection, ray.direction)) : 1.0f;
            radiance += beta * le * w;
            if (bounce == 0) first.emitted = le;
        }
        return false;
    }
    // Beer-Lambert: the segment just travelled lay inside an absorbing volume (KHR_materials_volume).
    if (path.absorbing) beta *= glm::exp(-path.sigma * glm::distance(path.prev_p, s.p));
    const Material& mat = m_scene.materials[s.material];
    const ShadingPoint sp = eval_material(m_scene, s, path.texture_blur);
    const vec3 wo = -ray.direction;
    // Back faces reflect like front faces with the normal flipped; they emit only when
    // the material is double-sided.
    const vec3 ng = s.front_face ? s.ng : -s.ng;
    vec3 ns = s.front_face ? sp.normal : -sp.normal;
    if (glm::dot(ns, wo) <= 0.0f) ns = ng;  // interpolated / mapped normal faces away: use the true one

    if (max_component(sp.emission) > 0.0f && (s.front_face || mat.double_sided)) {
        float w = 1.0f;
        if (prev_pdf > 0.0f) w = power_heuristic(prev_pdf, m_lights.pdf_emissive(st.light_selection, hit, path.prev_p, path.prev_n, s));
        radiance += beta * sp.emission * w;
        if (bounce == 0) first.emitted = sp.emission;
    }
    // The first hit's AOVs, and the denoiser's features there or, behind a sharp first bounce, at
    // the second hit; albedo_at(wo in the frame the BSDF shades in, as scatter makes it).
    const auto write_first = [&](const auto& albedo_at) {
        if (bounce > 1 || (bounce == 1 && !path.features_behind)) return;
        const auto albedo_here = [&] {
            const Frame frame = Frame::from_normal(mat.normal_texture.valid() ? ensure_valid_reflection(ng, wo, ns) : ns);
            return albedo_at(frame.to_local(wo));
        };
        if (bounce == 1) {
            first.feature_albedo = path.feature_tint * albedo_here();
            first.feature_normal = ns;
            return;
        }
        first.hit = true;  // the coverage (alpha) is always needed, the rest with AOVs only
        if (st.aovs) {
            first.albedo = albedo_here();
            first.feature_albedo = first.albedo;
            first.feature_normal = ns;
            first.normal = ns;
            first.position = s.p;
            first.depth = float(glm::dot(dvec3(s.p) - basis.origin_d, basis.forward_d));
        }
    };
    if (mat.layered) {
        // Transmission, clearcoat, sheen (integrator/layers.h).
        const LayerPoint lp = eval_layers(m_scene, mat, s, path.texture_blur);
        LayerParams p;
        p.transmission = lp.transmission;
        // ior 1 refracts nothing: a thin wall, which passes light straight through.
        p.thin = lp.thin || std::abs(mat.ior - 1.0f) < 1e-3f;
        p.eta = p.thin || s.front_face ? mat.ior : 1.0f / mat.ior;
        p.clearcoat = lp.clearcoat;
        p.clearcoat_roughness = lp.clearcoat_roughness;
        if (lp.clearcoat > 0.0f) {
            // The coat normal in the local frame scatter() shades in (its normal bent as there).
            const Frame frame = Frame::from_normal(mat.normal_texture.valid() ? ensure_valid_reflection(ng, wo, ns) : ns);
            vec3 nc = s.front_face ? lp.coat_normal : -lp.coat_normal;
            if (glm::dot(nc, wo) <= 0.0f) nc = ng;
            p.coat_normal = glm::normalize(frame.to_local(nc));
        }
        p.sheen_color = lp.sheen_color;
        p.sheen_roughness = lp.sheen_roughness;
        p.iridescence = {sp.iridescence, mat.iridescence_ior, sp.iridescence_thickness};
        p.anisotropy = local_anisotropy(sp, mat, ng, ns, wo);
        const LayeredBsdf bsdf(sp.base_color, sp.metallic, sp.roughness, mat.ior, sp.specular, sp.specular_color, p);
        write_first([&](const vec3& w) { return bsdf.albedo(w); });
        if (bounce == st.max_depth + 1) return false;
        return scatter(path, bounce, s, mat, ng, ns, wo, bsdf, bsdf.transmits(), p.thin, st, shadow, numbers);
    }
    const GltfBsdf bsdf(sp.base_color, sp.metallic, sp.roughness, mat.ior, sp.specular, sp.specular_color,
                        {sp.iridescence, mat.iridescence_ior, sp.iridescence_thickness},
                        local_anisotropy(sp, mat, ng, ns, wo));
    write_first([&](const vec3& w) { return bsdf.albedo(w); });
    if (bounce == st.max_depth + 1) return false;
    return scatter(path, bounce, s, mat, ng, ns, wo, bsdf, false, true, st, shadow, numbers);
}

// Next-event estimation and the next ray, for either BSDF. A transmitting BSDF (transmits) may
// send both the shadow ray and the path through the surface, to the side opposite ng.
template <class Bsdf, class Numbers>
bool PathTracer::scatter(PathState& path, int bounce, const SurfaceHit& s, const Material& mat, const vec3& ng, vec3 ns,
                         const vec3& wo, const Bsdf& bsdf, bool transmits_here, bool thin_here, const RenderSettings& st,
                         ShadowQuery& shadow, const Numbers& numbers) const {
    // GltfBsdf reflects only: its instantiation compiles the transmission code away.
    constexpr bool kLayered = std::is_same_v<Bsdf, LayeredBsdf>;
    const bool transmits = kLayered && transmits_here;
    const bool thin = !kLayered || thin_here;
    vec3& beta = path.beta;
    // A mapped normal may reflect the view below the real surface, where the path would end (the
    // black rims of glossy normal-mapped surfaces): bend it just enough (shading_normal.h).
    // Only mapped normals, so surfaces without normal maps render exactly as before.
    // The rest of the lobe below the surface is folded back above it (folded_* below), except on
    // transmitting surfaces, where below the surface is the transmitted lobe's.
    const bool fold = mat.normal_texture.valid() && !transmits;
    if (mat.normal_texture.valid()) ns = ensure_valid_reflection(ng, wo, ns);

    const Frame frame = Frame::from_normal(ns);
    const vec3 wo_local = frame.to_local(wo);
    const vec3 origin = offset_ray_origin(s.p, ng);

    // The group's numbers and light sample when it drew them, else drawn here (read in place:
    // copying them costs more than the reads).
    constexpr bool kDrawnForGroup = std::is_same_v<Numbers, DrawnForGroup>;
    static_assert(kDrawnForGroup || std::is_same_v<Numbers, DrawPerPath>);
    BounceSamples own_numbers;
    if constexpr (!kDrawnForGroup) own_numbers = BounceSamples::draw(path.sampler, roulette_after(bounce, st));
    const BounceSamples& u = bounce_numbers(numbers, own_numbers);

    // What a ray crossing the surface travels through next (a thin wall changes nothing).
    const bool cross_absorbing = thin ? path.absorbing : s.front_face && max_component(mat.sigma_a()) > 0.0f;
    const vec3 cross_sigma = thin ? path.sigma : (s.front_face ? mat.sigma_a() : vec3(0.0f));

    // Next-event estimation.
    LightPick own_pick;
    if constexpr (!kDrawnForGroup)
        if (!m_lights.empty())
            own_pick.found = m_lights.sample(st.light_selection, s.p, LightSampler::receiver_normal(mat, s), u.light_choice,
                                             vec2(u.light[0], u.light[1]), own_pick.sample);
    const LightPick& pick = light_pick(numbers, own_pick);
    const LightSample& ls = pick.sample;
    const float light_side = pick.found ? glm::dot(ls.wi, ng) : 0.0f;
    if (pick.found && (light_side > 0.0f || (transmits && light_side < 0.0f))) {
        const vec3 wi_local = frame.to_local(ls.wi);
        vec3 f(0.0f);
        if ((wi_local.z > 0.0f) == (light_side > 0.0f)) f = bsdf.eval(wo_local, wi_local) * std::abs(wi_local.z);
        if (fold) f += folded_eval(bsdf, frame, wo_local, ls.wi, ng);
        if (max_component(f * ls.radiance) > 0.0f) {
            const float bsdf_pdf = ls.delta   ? 0.0f
                                   : fold     ? bsdf.pdf(wo_local, wi_local) + folded_pdf(bsdf, frame, wo_local, ls.wi, ng)
                                              : bsdf.pdf(wo_local, wi_local);
            const float w = ls.delta ? 1.0f : power_heuristic(ls.pdf, bsdf_pdf);
            shadow.wanted = true;
            const float tmax = std::isinf(ls.distance) ? ls.distance : ls.distance * (1.0f - 1e-4f);
            shadow.ray = Ray{light_side > 0.0f ? origin : offset_ray_origin(s.p, -ng), ls.wi, tmax};
            shadow.p = s.p;
            shadow.contribution = beta * f * ls.radiance * (w / ls.pdf);
            // The segment to the light through an absorbing volume (a light inside glass).
            const bool absorbing = light_side > 0.0f ? path.absorbing : cross_absorbing;
            if (absorbing) {
                const vec3 sigma = light_side > 0.0f ? path.sigma : cross_sigma;
                shadow.contribution *= std::isinf(ls.distance) ? vec3(0.0f) : glm::exp(-sigma * ls.distance);
            }
        }
    }

    // Continue the path by sampling the BSDF.
    BsdfSample bs;
    if (!bsdf.sample(wo_local, u.lobe, vec2(u.bsdf[0], u.bsdf[1]), u.cosine, bs)) return false;
    if (st.texture_mips) widen_texture_blur(path, bs.roughness);
    vec3 wi = frame.to_world(bs.wi);
    if (fold) {
        // Folded lobe: a direction below the surface is mirrored above it, so a direction above
        // is reached two ways, and its weight is (f cos)(wi) + (f cos)(mirror) over their pdfs' sum.
        if (glm::dot(wi, ng) <= 0.0f) wi = mirror_below(wi, ng);
        const vec3 wi_local = frame.to_local(wi);
        bs.pdf = bsdf.pdf(wo_local, wi_local) + folded_pdf(bsdf, frame, wo_local, wi, ng);
        if (!(bs.pdf > 0.0f)) return false;
        bs.weight = (bsdf.eval(wo_local, wi_local) * std::abs(wi_local.z) + folded_eval(bsdf, frame, wo_local, wi, ng)) / bs.pdf;
    }
    const bool through = transmits && bs.wi.z < 0.0f;  // transmitted: must leave on the other side of the true surface
    const float side = glm::dot(wi, ng);
    if (through ? side >= 0.0f : side <= 0.0f) return false;  // no light leaks through the wrong side
    beta *= bs.weight;
    path.prev_pdf = bs.pdf;
    path.prev_p = s.p;
    path.prev_n = LightSampler::receiver_normal(mat, s);  // the light tree's, for the MIS of an emitter hit next
    if (through) {
        path.absorbing = cross_absorbing;
        path.sigma = cross_sigma;
    }
    if (roulette_after(bounce, st)) {
        const float q = std::min(0.95f, max_component(beta));
        if (u.rr >= q) return false;
        beta /= q;
    }
    if (max_component(beta) <= 0.0f) return false;
    path.ray = Ray{through ? offset_ray_origin(s.p, -ng) : origin, wi};  // unit: a unit local direction through an orthonormal frame
    if (bounce == 0 && st.half_buffers && st.aovs && bs.roughness <= kSharpRoughness) {
        path.features_behind = true;
        path.feature_tint = glm::min(bs.weight, vec3(1.0f));
    }
    return true;
}

vec3 PathTracer::trace_path(const CameraSample& cs, const RenderSettings& st, TraceCounters& c) const {
    PathState path(cs);
    FirstHit first;  // not kept: the film records the batched tracer's
    for (int bounce = 0;; ++bounce) {
        Hit hit;
        SurfaceHit s;
        const bool found = next_surface(path.ray, path.sampler, hit, s, c);
        ShadowQuery q;
        const bool more = shade(path, bounce, found, hit, s, *cs.basis, st, first, q, DrawPerPath{});
        if (q.wanted && visible(q.ray, path.sample, q.p, c)) path.radiance += q.contribution;
        if (!more) break;
    }
    return path.radiance;
}

void PathTracer::draw_bounce_samples(std::span<PathState> paths, std::span<const uint16_t> alive, bool with_rr,
                                   PixelSeeds& seeds, std::span<BounceSamples> out) {
    const size_t n = alive.size();
    if (n == 0) return;
    std::array<uint32_t, kGroup> index{};
    for (size_t k = 0; k < n; ++k) index[k] = paths[alive[k]].sampler.index_reversed();
    const std::span<const uint32_t> lanes{index.data(), simd_lanes(n, kGroup)};
    const uint32_t d = paths[alive[0]].sampler.dimension();
    static_assert(VertexNumbers::kLanes == size_t(kGroup));
    VertexNumbers v;
    draw_vertex_numbers(lanes, seeds, d, v);
    using F = VertexNumbers::Field;
    auto at = [&](F f, size_t k) { return v.field[f][k]; };
    for (size_t k = 0; k < n; ++k) {
        assert(paths[alive[k]].sampler.dimension() == d);  // the caller's promise: nothing drew out of step
        out[k] = BounceSamples{at(F::choice_a, k), at(F::choice_b, k), {at(F::light_u, k), at(F::light_v, k)},
                               {at(F::bsdf_u, k), at(F::bsdf_v, k)}, with_rr ? at(F::coin, k) : 0.0f,
                               vec3(at(F::diffuse_x, k), at(F::diffuse_y, k), at(F::diffuse_z, k))};
        paths[alive[k]].sampler.skip(with_rr ? 4 : 3);
    }
}

void PathTracer::trace_group(std::span<CameraSample> cams, const RenderSettings& st, TraceCounters& c,
                           std::span<vec3> radiance, std::span<FirstHit> first, PixelSeeds& seeds) const {
    const size_t n = cams.size();
    std::array<PathState, kGroup> paths;
    std::array<Ray, kGroup> rays;
    std::array<Hit, kGroup> hits;
    std::array<bool, kGroup> found;
    std::array<uint16_t, kGroup> alive;  // indices of the paths still going, in order
    std::array<Ray, kGroup> shadow_rays;
    std::array<vec3, kGroup> shadow_add;
    std::array<uint16_t, kGroup> shadow_path;
    std::array<bool, kGroup> blocked, crosses_alpha;
    std::array<vec3, kGroup> shadow_p;
    std::array<BounceSamples, kGroup> drawn;
    std::array<bool, kGroup> stopped;  // the ray stopped at a surface (not passed through, not escaped)
    std::array<SurfaceHit, kGroup> surfaces;
    std::array<LightPick, kGroup> lights;
    for (size_t j = 0; j < n; ++j) {
        paths[j].start(cams[j]);  // in place: a temporary's copy stalls on store forwarding
        rays[j] = cams[j].ray;
        alive[j] = uint16_t(j);
    }
    // Camera rays: a pixel's are nearly parallel, so Embree traces them as packets.
    for (size_t base = 0; base < n; base += Accelerator::kPacketSize) {
        const size_t count = std::min<size_t>(Accelerator::kPacketSize, n - base);
        m_accel.intersect_coherent({rays.data() + base, count}, {hits.data() + base, count}, {found.data() + base, count});
    }
    c.closest += n;

    size_t n_alive = n;
    for (int bounce = 0; n_alive > 0; ++bounce) {
        if (bounce > 0) {
            for (size_t k = 0; k < n_alive; ++k) rays[k] = paths[alive[k]].ray;
            m_accel.intersect_many({rays.data(), n_alive}, {hits.data(), n_alive}, {found.data(), n_alive});
            c.closest += n_alive;
        }
        // Without alpha nothing draws between bounces, so every path is at the same sampler
        // dimension: the bounce's numbers are drawn for all of them at once, in SIMD (with
        // alpha, after the surfaces are found, when none drew).
        bool batch_draw = !m_has_alpha && bounce <= st.max_depth;
        if (batch_draw) draw_bounce_samples({paths.data(), n}, {alive.data(), n_alive}, roulette_after(bounce, st), seeds, drawn);
        // The bounce in stages, each a loop over the group: short loop bodies let the CPU overlap
        // independent paths' long-latency arithmetic (square roots, divisions), which one long
        // body per path serialises. First where each ray really stopped (alpha skips, if any),
        // and at once the texel loads of its material: the group's texture cache misses (bounce
        // rays read textures at random) overlap with each other and with the rest of the group's
        // surface reconstruction and light sampling, instead of following one another in shading.
        if (!m_has_alpha) {  // every surface stops a ray: the traced hits are the surfaces
            for (size_t k = 0; k < n_alive; ++k)
                if ((stopped[k] = found[k])) {
                    make_surface_hit(m_scene, hits[k], paths[alive[k]].ray, surfaces[k]);
                    prefetch_material_textures(m_scene, surfaces[k], paths[alive[k]].texture_blur);
                }
        } else {
            for (size_t k = 0; k < n_alive; ++k) {
                const TracedHit known{found[k], hits[k]};
                stopped[k] = next_surface(paths[alive[k]].ray, paths[alive[k]].sampler, hits[k], surfaces[k], c, &known);
                if (stopped[k]) prefetch_material_textures(m_scene, surfaces[k], paths[alive[k]].texture_blur);
            }
            // Only a BLEND surface passed through draws from the sampler; when no path of the
            // group drew, all are still at one dimension and the bounce's numbers are drawn for
            // all at once as above (the same numbers: the sequence depends on the dimension only).
            if (bounce <= st.max_depth) {
                const uint32_t d = paths[alive[0]].sampler.dimension();
                batch_draw = true;
                for (size_t k = 1; k < n_alive && batch_draw; ++k) batch_draw = paths[alive[k]].sampler.dimension() == d;
                if (batch_draw)
                    draw_bounce_samples({paths.data(), n}, {alive.data(), n_alive}, roulette_after(bounce, st), seeds, drawn);
            }
        }
        // Then next-event estimation's light samples, when the bounce's numbers are known up front.
        if (batch_draw) {
            const bool any_light = !m_lights.empty();
            for (size_t k = 0; k < n_alive; ++k)
                lights[k].found = any_light && stopped[k] &&
                                  m_lights.sample(st.light_selection, surfaces[k].p,
                                                  LightSampler::receiver_normal(m_scene.materials[surfaces[k].material], surfaces[k]),
                                                  drawn[k].light_choice, vec2(drawn[k].light[0], drawn[k].light[1]),
                                                  lights[k].sample);
        }
        size_t n_next = 0, n_shadow = 0;
        ShadowQuery q;  // shade sets every field it reads: not constructed again for each path
        for (size_t k = 0; k < n_alive; ++k) {
            const uint16_t j = alive[k];
            PathState& path = paths[j];
            const bool more =
                batch_draw ? shade(path, bounce, stopped[k], hits[k], surfaces[k], *cams[j].basis, st, first[j], q,
                                   DrawnForGroup{drawn[k], lights[k]})
                           : shade(path, bounce, stopped[k], hits[k], surfaces[k], *cams[j].basis, st, first[j], q,
                                   DrawPerPath{});
            if (q.wanted) {
                shadow_rays[n_shadow] = q.ray;
                shadow_add[n_shadow] = q.contribution;
                shadow_p[n_shadow] = q.p;
                shadow_path[n_shadow++] = j;
            }
            if (more) alive[n_next++] = j;  // n_next <= k: compaction in place
        }
        n_alive = n_next;
        // The shadow rays after the shading loop: each path gets at most one, and nothing of the
        // path is added between its query and here, so the sums are trace_path's. With alpha
        // surfaces, one occlusion query that only opaque surfaces stop settles most of them;
        // those that cross alpha surfaces (and no opaque one) are walked hit by hit.
        if (n_shadow) {
            if (!m_has_alpha) {
                m_accel.occluded_many({shadow_rays.data(), n_shadow}, {blocked.data(), n_shadow});
            } else {
                m_accel.occluded_opaque_many({shadow_rays.data(), n_shadow}, {blocked.data(), n_shadow},
                                             {crosses_alpha.data(), n_shadow});
                for (size_t i = 0; i < n_shadow; ++i)
                    if (!blocked[i] && crosses_alpha[i])
                        blocked[i] = !walk_alpha(shadow_rays[i], paths[shadow_path[i]].sample, shadow_p[i], c);
            }
            c.shadow += n_shadow;
            for (size_t i = 0; i < n_shadow; ++i)
                if (!blocked[i]) paths[shadow_path[i]].radiance += shadow_add[i];
        }
    }
    for (size_t j = 0; j < n; ++j) radiance[j] = paths[j].radiance;
}

}  // namespace orbitrace::detail
