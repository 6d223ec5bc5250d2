// Light sources for next-event estimation: emissive triangles (area lights), KHR_lights_punctual
// lights and the environment, chosen in proportion to their estimated power.
#pragma once

#include "core/sampling.h"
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

class LightSampler {
public:
    LightSampler(const Scene& scene, const Environment* environment);

    bool empty() const { return m_select.empty(); }
    bool sample(const vec3& p, float u_select, vec2 u, LightSample& out) const;

    // Solid-angle density with which sample() would produce the emissive point `s`, seen from `from`.
    float pdf_emissive(const Hit& hit, const vec3& from, const SurfaceHit& s) const;
    float pdf_environment(const vec3& dir) const;

    size_t emissive_triangle_count() const { return m_triangles.size(); }

private:
    struct EmissiveTriangle {
        uint32_t instance, prim;
        vec3 p0, e1, e2, n;
        float area;
        bool double_sided;
        const Material* textured;  // set when the emission needs a texture lookup
        vec3 emission;             // the material's emissive radiance (times the texture where textured)
        float pdf_scale = 0.0f;    // selection probability / area: pdf = pdf_scale * dist^2 / |cos|
    };
    static uint64_t key(uint32_t instance, uint32_t prim) { return (uint64_t(instance) << 32) | prim; }

    const Scene& m_scene;
    const Environment* m_env;
    std::vector<EmissiveTriangle> m_triangles;
    std::unordered_map<uint64_t, uint32_t> m_triangle_of;
    AliasTable m_select;  // over [triangles..., punctual lights..., environment], by power
    size_t m_env_index = SIZE_MAX;
};

}  // namespace orbitrace
