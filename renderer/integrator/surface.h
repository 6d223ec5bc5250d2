// What the integrator knows about a ray's hit: world-space geometry (position, geometric and
// shading normals, UVs) and the material evaluated there (textures applied).
#pragma once

#include "accel/accelerator.h"
#include "scene/scene.h"

namespace orbitrace {

struct SurfaceHit {
    vec3 p{0.0f};
    vec3 ng{0.0f, 0.0f, 1.0f};  // unit geometric normal on the front side (glTF winding)
    vec3 ns{0.0f, 0.0f, 1.0f};  // unit interpolated vertex normal, same side as ng
    vec4 tangent{0.0f};         // world tangent (w = bitangent sign), zero when the mesh has none
    vec2 uv[2]{};
    uint32_t material = 0;
    bool front_face = true;  // the ray arrived from the side ng points to
};

struct ShadingPoint {
    vec3 base_color{1.0f};
    float opacity = 1.0f;
    float metallic = 0.0f;
    float roughness = 1.0f;
    vec3 emission{0.0f};  // radiance emitted from the front side (both sides if double-sided)
    vec3 normal{0.0f, 0.0f, 1.0f};  // shading normal after normal mapping, front side
};

SurfaceHit make_surface_hit(const Scene& scene, const Hit& hit, const Ray& ray);
// The same, written into `out` (assigning a returned SurfaceHit copies it through the stack,
// which stalls on store forwarding when it is read right away).
void make_surface_hit(const Scene& scene, const Hit& hit, const Ray& ray, SurfaceHit& out);

// Position and normal of a point given by barycentrics on a triangle (for light sampling).
SurfaceHit make_surface_point(const Scene& scene, uint32_t instance, uint32_t prim, float b1, float b2);

// Alpha (base colour alpha x texture alpha) without evaluating the rest of the material.
float eval_opacity(const Scene& scene, const Material& m, const SurfaceHit& s);
vec3 eval_emission(const Scene& scene, const Material& m, const SurfaceHit& s);
ShadingPoint eval_material(const Scene& scene, const SurfaceHit& s);

}  // namespace orbitrace
