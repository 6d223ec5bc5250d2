// Light sources for next-event estimation: emissive triangles (area lights), KHR_lights_punctual
// lights and the environment, chosen by a light tree for the shaded point (LightSelection::tree)
// or in proportion to their estimated power (LightSelection::power).
#pragma once

#include "core/sampling.h"
#include "integrator/light_tree.h"
#include "integrator/surface.h"
#include "scene/scene.h"

#include <optional>
#include <unordered_map>
#include <vector>

namespace orbitrace {

// Radiance arriving from infinitely far away: a constant colour or an equirectangular image.
// Equirectangular convention (documented in the README): u = 0.5 + atan2(d.x, -d.z) / 2pi, so the
// image centre is world -Z; v = acos(d.y) / pi, so the top row is +Y. Lookups are nearest-texel,
// so the importance-sampling density is exactly proportional to luminance * sin(theta).
class Environment {
public:
    static Environment constant(vec3 radiance);
    // pixels: RGB(A) floats, row-major, top row first.
    static Environment equirect(int width, int height, int channels, const std::vector<float>& pixels);
    // orbitrace's neutral studio (--env studio), an equirect map of this formula, for a direction
    // d (world, +Y up) with elevation cosine y = d.y:
    //   key     6 exp((d . k - 1) / 0.08), k = normalize(-0.35, 1, 0.45): a soft overhead box
    //           light above, in front and to the left (glTF models face +Z);
    //   sky     0.5 (0.35 + 0.65 y) for y >= 0: brightest overhead, dim at the horizon;
    //   ground  0.18 for y < 0, fading in over 2 degrees below the horizon: a grey floor's bounce.
    // White (equal R, G, B). An upward white Lambert surface receives about 1.2 pi, so its pixel
    // reads about its albedo.
    static Environment studio(int width = 1024, int height = 512);
    static vec3 studio_radiance(const vec3& d);

    // The same environment turned by `radians` about world +Y (a direction d reads the map at
    // R_y(-radians) d), and with its radiance times `strength` (>= 0). On a temporary they
    // change it in place: a 1024 x 512 map and its sampling tables are not copied (start-up).
    Environment rotated(float radians) const&;
    Environment rotated(float radians) &&;
    Environment scaled(float strength) const&;
    Environment scaled(float strength) &&;

    bool is_black() const { return m_black; }
    bool is_constant() const { return m_texels.empty(); }
    vec3 eval(const vec3& dir) const;
    // Samples a direction with density roughly proportional to eval(); returns radiance.
    vec3 sample(vec2 u, vec3& dir, float& pdf) const;
    float pdf(const vec3& dir) const;
    float average_luminance() const { return m_average; }

private:
    // R_y(-angle) d and R_y(angle) d; R_y(a) (x, y, z) = (cos a x + sin a z, y, -sin a x + cos a z).
    vec3 to_map(const vec3& d) const { return {m_cos * d.x - m_sin * d.z, d.y, m_sin * d.x + m_cos * d.z}; }
    vec3 from_map(const vec3& d) const { return {m_cos * d.x + m_sin * d.z, d.y, -m_sin * d.x + m_cos * d.z}; }

    vec3 m_constant{0.0f};
    float m_cos = 1.0f, m_sin = 0.0f;  // rotation about +Y
    int m_width = 0, m_height = 0;
    std::vector<vec3> m_texels;
    Distribution1D m_rows;
    std::vector<Distribution1D> m_columns;
    float m_average = 0.0f;
    bool m_black = true;
};

struct LightSample {
    vec3 wi{0.0f};        // unit direction from the shaded point to the light
    float distance = 0.0f;  // to the light point; infinity for directional and environment
    vec3 radiance{0.0f};  // incident radiance (or, for delta lights, irradiance-like Li)
    float pdf = 0.0f;     // solid-angle density including the light choice; selection prob for delta lights
    bool delta = false;   // point, spot, directional: no MIS
};

// How next-event estimation chooses the light it samples (--light-sampler).
//   tree   emissive triangles, point and spot lights by the light tree (integrator/light_tree.h):
//          each shading point prefers the emitters that can light it most (near, bright,
//          facing it, above its horizon). The environment and directional lights, which are
//          equally far from every point, keep the share of the total estimated power they get
//          under `power`, and the tree the rest: the two samplers differ only in which finite
//          emitter they choose.
//   power  every light in proportion to its estimated power, one alias table for all points
//          (the sampler of earlier releases, bit-identical images).
enum class LightSelection { tree, power };

class LightSampler {
public:
    LightSampler(const Scene& scene, const Environment* environment);

    bool empty() const { return m_select.empty(); }
    // A light sample for the point p with unit geometric normal n on the side the light must be
    // (receiver_normal; zero: either side).
    bool sample(LightSelection selection, const vec3& p, const vec3& n, float u_select, vec2 u, LightSample& out) const;
    // The power sampler's sample (no receiver normal needed).
    bool sample(const vec3& p, float u_select, vec2 u, LightSample& out) const {
        return sample(LightSelection::power, p, vec3(0.0f), u_select, u, out);
    }

    // Solid-angle density with which sample() from the point `from` with normal `from_n` would
    // produce the emissive point `s`.
    float pdf_emissive(LightSelection selection, const Hit& hit, const vec3& from, const vec3& from_n, const SurfaceHit& s) const;
    float pdf_emissive(const Hit& hit, const vec3& from, const SurfaceHit& s) const {
        return pdf_emissive(LightSelection::power, hit, from, vec3(0.0f), s);
    }
    float pdf_environment(LightSelection selection, const vec3& dir) const;
    float pdf_environment(const vec3& dir) const { return pdf_environment(LightSelection::power, dir); }

    // The normal sample() takes for a surface point: the geometric normal on the side the ray
    // came from, where next-event estimation keeps only lights above it; zero for a material
    // that may transmit (light from either side counts).
    static vec3 receiver_normal(const Material& m, const SurfaceHit& s) {
        if (m.layered && m.transmission > 0.0f) return vec3(0.0f);
        return s.front_face ? s.ng : -s.ng;
    }

    size_t emissive_triangle_count() const { return m_triangles.size(); }
    const LightTree& tree() const { return m_tree; }

private:
    struct EmissiveTriangle {
        uint32_t instance, prim;
        vec3 p0, e1, e2, n;
        float area;
        bool double_sided;
        const Material* textured;  // set when the emission needs a texture lookup
        vec3 emission;             // the material's emissive radiance (times the texture where textured)
        float pdf_scale = 0.0f;    // selection probability / area: pdf = pdf_scale * dist^2 / |cos|
        // The emissive texture's TEXCOORD at the three vertices (zero where the mesh has none), so
        // that a light sample finds its UV without reconstructing the surface point (whose index
        // and vertex loads were cache misses in every sample); only_uv: the emission needs nothing
        // else of the point (no vertex colour).
        vec2 uv[3]{};
        bool only_uv = false;
        // Every texel a lookup on the triangle can read is `texel` (say a lit tile of a mostly
        // black emissive texture): the emission needs no texel load, which missed the cache in
        // most light samples on such emitters.
        bool uniform = false;
        vec4 texel{0.0f};
    };
    static uint64_t key(uint32_t instance, uint32_t prim) { return (uint64_t(instance) << 32) | prim; }

    const Scene& m_scene;
    const Environment* m_env;
    std::vector<EmissiveTriangle> m_triangles;
    std::unordered_map<uint64_t, uint32_t> m_triangle_of;
    AliasTable m_select;  // over [triangles..., punctual lights..., environment], by power
    size_t m_env_index = SIZE_MAX;
    // LightSelection::tree: the tree over [triangles..., punctual lights...] (directional lights
    // left out), chosen with probability m_tree_probability; else one of m_infinite (indices as
    // m_select's: directional lights, the environment) with m_infinite_probability (their power
    // shares, as m_select gives them), by the cumulative m_infinite_cdf within that branch.
    LightTree m_tree;
    float m_tree_probability = 0.0f;
    std::vector<uint32_t> m_infinite;
    std::vector<float> m_infinite_probability, m_infinite_cdf;
};

}  // namespace orbitrace
