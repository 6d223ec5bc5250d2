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
    vec4 color{1.0f};  // COLOR_0; set only on meshes that have it, read only by vertex_color materials
    uint32_t material = 0;
    bool front_face = true;  // the ray arrived from the side ng points to
};

struct ShadingPoint {
    vec3 base_color{1.0f};
    float opacity = 1.0f;
    float metallic = 0.0f;
    float roughness = 1.0f;
    float specular = 1.0f;          // KHR_materials_specular, textures applied
    vec3 specular_color{1.0f};
    vec3 emission{0.0f};  // radiance emitted from the front side (both sides if double-sided)
    vec3 normal{0.0f, 0.0f, 1.0f};  // shading normal after normal mapping, front side
    float iridescence = 0.0f;       // KHR_materials_iridescence, textures applied
    float iridescence_thickness = 0.0f;  // nm
    float anisotropy = 0.0f;             // KHR_materials_anisotropy strength, textures applied; 0 without tangents
    vec3 anisotropy_direction{0.0f};     // world, in the plane of `normal`
};

// The lobes of KHR_materials_transmission, _volume, _clearcoat and _sheen at a point, textures
// applied (Material::layered materials; integrator/layers.h).
struct LayerPoint {
    float transmission = 0.0f;
    bool thin = true;  // no KHR_materials_volume, or its thickness is 0 here
    float clearcoat = 0.0f;
    float clearcoat_roughness = 0.0f;
    vec3 coat_normal{0.0f, 0.0f, 1.0f};  // world, front side: the clearcoat normal map's, else the vertex normal
    vec3 sheen_color{0.0f};
    float sheen_roughness = 0.0f;
};

SurfaceHit make_surface_hit(const Scene& scene, const Hit& hit, const Ray& ray);
// The same, written into `out` (assigning a returned SurfaceHit copies it through the stack,
// which stalls on store forwarding when it is read right away).
void make_surface_hit(const Scene& scene, const Hit& hit, const Ray& ray, SurfaceHit& out);

// Position and normal of a point given by barycentrics on a triangle (for light sampling).
SurfaceHit make_surface_point(const Scene& scene, uint32_t instance, uint32_t prim, float b1, float b2);

// Alpha (base colour alpha x texture alpha x vertex alpha) without evaluating the rest of the
// material. It and the emission always read level 0 of their textures (alpha-test silhouettes
// and emitters as the file draws them; the light sampler's emitted power is level 0's).
float eval_opacity(const Scene& scene, const Material& m, const SurfaceHit& s);
vec3 eval_emission(const Scene& scene, const Material& m, const SurfaceHit& s);
// The material at s with its textures and vertex colour applied (any material). blur: the
// texture footprint as a fraction of each image (Texture::sample; 0 = level 0, unfiltered).
ShadingPoint eval_textured_material(const Scene& scene, const SurfaceHit& s, float blur = 0.0f);
LayerPoint eval_layers(const Scene& scene, const Material& m, const SurfaceHit& s, float blur = 0.0f);
// Texture::prefetch of the textures eval_material reads most (base colour, metallic-roughness,
// normal, and the emissive texture of an emitting material) at s.
void prefetch_material_textures(const Scene& scene, const SurfaceHit& s, float blur);
// The same; inline for a material without textures or vertex colours, whose shading point is its factors, so the
// integrator's shading works on registers, not on a ShadingPoint returned through memory.
inline ShadingPoint eval_material(const Scene& scene, const SurfaceHit& s, float blur = 0.0f) {
    const Material& m = scene.materials[s.material];
    if (m.base_color_texture.valid() || m.metallic_roughness_texture.valid() || m.emissive_texture.valid() ||
        m.normal_texture.valid() || m.specular_texture.valid() || m.specular_color_texture.valid() || m.vertex_color ||
        m.iridescence_texture.valid() || m.iridescence_thickness_texture.valid() || m.spec_gloss ||
        m.anisotropy > 0.0f)
        return eval_textured_material(scene, s, blur);
    ShadingPoint sp;
    sp.base_color = glm::clamp(vec3(m.base_color), vec3(0.0f), vec3(1.0f));
    sp.opacity = m.base_color.a;
    sp.metallic = m.metallic;
    sp.roughness = m.roughness;
    sp.specular = m.specular;
    sp.specular_color = m.specular_color;
    sp.emission = m.emissive;
    sp.normal = s.ns;
    sp.iridescence = m.iridescence;
    sp.iridescence_thickness = m.iridescence_thickness_max;
    return sp;
}

}  // namespace orbitrace
