#include "integrator/surface.h"

#include "scene/spec_gloss.h"

namespace orbitrace {

namespace {

// blur: the path's texture footprint (integrator/path_tracer.h, PathState::texture_blur); 0 reads
// level 0, exactly as without MIP levels.
vec4 sample_texture(const Scene& scene, const TextureRef& ref, const SurfaceHit& s, float blur) {
    return scene.textures[ref.texture].sample(ref.apply(s.uv[ref.texcoord]), blur);
}

// Everything but front_face, which needs the ray. Inlined into its callers: the surface stage
// calls it once per hit, and a call's register saves were a tenth of its instructions.
[[gnu::always_inline]] inline void fill_surface_point(const Scene& scene, uint32_t instance, uint32_t prim, float b1,
                                                      float b2, SurfaceHit& s) {
    const Instance& inst = scene.instances[instance];
    const Mesh& mesh = scene.meshes[inst.mesh];
    const uint32_t i0 = mesh.indices[3 * prim], i1 = mesh.indices[3 * prim + 1], i2 = mesh.indices[3 * prim + 2];
    const float b0 = 1.0f - b1 - b2;
    s.tangent = vec4(0.0f);
    s.uv[0] = s.uv[1] = vec2(0.0f);
    vec3 p0 = mesh.positions[i0], p1 = mesh.positions[i1], p2 = mesh.positions[i2];
    vec3 n = b0 * mesh.normals[i0] + b1 * mesh.normals[i1] + b2 * mesh.normals[i2];
    if (!mesh.tangents.empty()) s.tangent = b0 * mesh.tangents[i0] + b1 * mesh.tangents[i1] + b2 * mesh.tangents[i2];
    if (!inst.identity) {
        p0 = vec3(inst.world_from_object * vec4(p0, 1.0f));
        p1 = vec3(inst.world_from_object * vec4(p1, 1.0f));
        p2 = vec3(inst.world_from_object * vec4(p2, 1.0f));
        n = inst.normal_to_world * n;
        // Mirrored: the bitangent flips with the texture (as bake_transform does for baked meshes).
        s.tangent = vec4(mat3(inst.world_from_object) * vec3(s.tangent), inst.mirrored ? -s.tangent.w : s.tangent.w);
    }
    s.p = b0 * p0 + b1 * p1 + b2 * p2;
    vec3 ng = glm::cross(p1 - p0, p2 - p0);
    if (inst.mirrored) ng = -ng;
    s.ng = glm::normalize(ng);
    s.ns = glm::length2(n) > 0.0f ? glm::normalize(n) : s.ng;
    if (glm::dot(s.ns, s.ng) < 0.0f) s.ns = -s.ns;  // keep vertex normals on the winding's side
    if (!mesh.uv0.empty()) s.uv[0] = b0 * mesh.uv0[i0] + b1 * mesh.uv0[i1] + b2 * mesh.uv0[i2];
    if (!mesh.uv1.empty()) s.uv[1] = b0 * mesh.uv1[i0] + b1 * mesh.uv1[i1] + b2 * mesh.uv1[i2];
    // No store for meshes without colours: only their vertex_color materials read it.
    if (!mesh.colors.empty()) s.color = b0 * mesh.colors[i0] + b1 * mesh.colors[i1] + b2 * mesh.colors[i2];
    s.material = scene.material_of(instance, prim);
    s.front_face = true;
}

// The shading normal of a normal texture (the vertex normal without one, or without tangents).
vec3 mapped_normal(const Scene& scene, const TextureRef& ref, float scale, const SurfaceHit& s, float blur) {
    if (!ref.valid() || s.tangent == vec4(0.0f)) return s.ns;
    const vec3 t_raw = vec3(s.tangent) - s.ns * glm::dot(s.ns, vec3(s.tangent));
    if (!(glm::length2(t_raw) > 1e-12f)) return s.ns;
    const vec3 t = glm::normalize(t_raw);
    const vec3 b = glm::cross(s.ns, t) * (s.tangent.w < 0.0f ? -1.0f : 1.0f);
    vec3 tn = vec3(sample_texture(scene, ref, s, blur)) * 2.0f - 1.0f;
    tn.x *= scale;
    tn.y *= scale;
    const vec3 n = tn.x * t + tn.y * b + tn.z * s.ns;
    return glm::length2(n) > 1e-12f ? glm::normalize(n) : s.ns;
}

}  // namespace

SurfaceHit make_surface_point(const Scene& scene, uint32_t instance, uint32_t prim, float b1, float b2) {
    SurfaceHit s;
    fill_surface_point(scene, instance, prim, b1, b2, s);
    return s;
}

void make_surface_hit(const Scene& scene, const Hit& hit, const Ray& ray, SurfaceHit& s) {
    fill_surface_point(scene, hit.instance, hit.prim, hit.b1, hit.b2, s);
    s.front_face = glm::dot(ray.direction, s.ng) < 0.0f;
}

SurfaceHit make_surface_hit(const Scene& scene, const Hit& hit, const Ray& ray) {
    SurfaceHit s;
    make_surface_hit(scene, hit, ray, s);
    return s;
}

float eval_opacity(const Scene& scene, const Material& m, const SurfaceHit& s) {
    float a = m.base_color.a;
    if (m.base_color_texture.valid()) a *= sample_texture(scene, m.base_color_texture, s, 0.0f).a;
    if (m.vertex_color) a *= s.color.a;
    return a;
}

vec3 eval_emission(const Scene& scene, const Material& m, const SurfaceHit& s) {
    vec3 e = m.emissive;
    // No lookup under a zero factor (0 x a finite texel is 0): most emissive textures of real
    // scenes sit on materials that do not emit, or are read for their alpha channel elsewhere.
    if (m.emissive_texture.valid() && m.is_emissive()) e *= vec3(sample_texture(scene, m.emissive_texture, s, 0.0f));
    if (m.unlit && m.vertex_color) e *= vec3(s.color);
    return e;
}

// The textures (and the vertex colour) read here are the ones eval_material (surface.h) checks
// before taking its inline, untextured path: a texture added here must be added to that check.
ShadingPoint eval_textured_material(const Scene& scene, const SurfaceHit& s, float blur) {
    const Material& m = scene.materials[s.material];
    ShadingPoint sp;
    vec4 base = m.base_color;
    if (m.base_color_texture.valid()) base *= sample_texture(scene, m.base_color_texture, s, blur);
    if (m.vertex_color) base *= s.color;
    sp.base_color = glm::clamp(vec3(base), vec3(0.0f), vec3(1.0f));
    sp.opacity = base.a;
    sp.metallic = m.metallic;
    sp.roughness = m.roughness;
    if (m.metallic_roughness_texture.valid()) {
        const vec4 mr = sample_texture(scene, m.metallic_roughness_texture, s, blur);
        sp.roughness *= mr.g;
        sp.metallic *= mr.b;
    }
    if (m.anisotropy > 0.0f && s.tangent != vec4(0.0f)) {
        // KHR_materials_anisotropy: the direction (cos, sin of the rotation), or the texture's RG
        // in [-1, 1] rotated by it; the strength x texture B; in the tangent frame about the
        // shading normal.
        const float c = std::cos(m.anisotropy_rotation), si = std::sin(m.anisotropy_rotation);
        vec2 dir(c, si);
        float strength = m.anisotropy;
        if (m.anisotropy_texture.valid()) {
            const vec4 t = sample_texture(scene, m.anisotropy_texture, s, blur);
            vec2 d = vec2(t) * 2.0f - 1.0f;
            d = glm::length2(d) > 1e-12f ? glm::normalize(d) : vec2(1.0f, 0.0f);
            dir = vec2(c * d.x - si * d.y, si * d.x + c * d.y);
            strength *= t.b;
        }
        const vec3 n = sp.normal;
        const vec3 t_raw = vec3(s.tangent) - n * glm::dot(n, vec3(s.tangent));
        if (glm::length2(t_raw) > 1e-12f && strength > 0.0f) {
            const vec3 t = glm::normalize(t_raw);
            const vec3 b = glm::cross(n, t) * (s.tangent.w < 0.0f ? -1.0f : 1.0f);
            sp.anisotropy = std::min(strength, 1.0f);
            sp.anisotropy_direction = glm::normalize(dir.x * t + dir.y * b);
        }
    }
    if (m.spec_gloss) {
        // KHR_materials_pbrSpecularGlossiness with textures: converted here (scene/spec_gloss.h).
        vec3 specular = m.spec_gloss_specular;
        float glossiness = m.spec_gloss_glossiness;
        if (m.spec_gloss_texture.valid()) {
            const vec4 t = sample_texture(scene, m.spec_gloss_texture, s, blur);
            specular *= vec3(t);
            glossiness *= t.a;
        }
        const MetalRoughness mr = spec_gloss_to_metal_rough(glm::clamp(vec3(base), vec3(0.0f), vec3(1.0f)), specular, glossiness);
        sp.base_color = mr.base_color;
        sp.metallic = mr.metallic;
        sp.roughness = mr.roughness;
    }
    // KHR_materials_specular: the strength in specularTexture's alpha, the F0 colour in
    // specularColorTexture's RGB (sRGB, linearised at load).
    sp.specular = m.specular;
    sp.specular_color = m.specular_color;
    if (m.specular_texture.valid()) sp.specular *= sample_texture(scene, m.specular_texture, s, blur).a;
    if (m.specular_color_texture.valid()) sp.specular_color *= vec3(sample_texture(scene, m.specular_color_texture, s, blur));
    sp.emission = eval_emission(scene, m, s);
    sp.normal = mapped_normal(scene, m.normal_texture, m.normal_scale, s, blur);
    // KHR_materials_iridescence: strength x texture R; thickness mix(min, max, texture G), else the maximum.
    sp.iridescence = m.iridescence;
    sp.iridescence_thickness = m.iridescence_thickness_max;
    if (m.iridescence > 0.0f) {
        if (m.iridescence_texture.valid()) sp.iridescence *= sample_texture(scene, m.iridescence_texture, s, blur).r;
        if (m.iridescence_thickness_texture.valid())
            sp.iridescence_thickness = glm::mix(m.iridescence_thickness_min, m.iridescence_thickness_max,
                                                sample_texture(scene, m.iridescence_thickness_texture, s, blur).g);
    }
    return sp;
}

void prefetch_material_textures(const Scene& scene, const SurfaceHit& s, float blur) {
    const Material& m = scene.materials[s.material];
    auto prefetch = [&](const TextureRef& ref, float b) {
        if (ref.valid()) scene.textures[ref.texture].prefetch(ref.apply(s.uv[ref.texcoord]), b);
    };
    prefetch(m.base_color_texture, blur);
    prefetch(m.metallic_roughness_texture, blur);
    if (s.tangent != vec4(0.0f)) prefetch(m.normal_texture, blur);
    if (m.is_emissive()) prefetch(m.emissive_texture, 0.0f);
}

LayerPoint eval_layers(const Scene& scene, const Material& m, const SurfaceHit& s, float blur) {
    LayerPoint lp;
    lp.transmission = m.transmission;
    if (m.transmission_texture.valid()) lp.transmission *= sample_texture(scene, m.transmission_texture, s, blur).r;
    if (m.volume) {
        float thickness = m.thickness;
        if (m.thickness_texture.valid()) thickness *= sample_texture(scene, m.thickness_texture, s, blur).g;
        lp.thin = !(thickness > 0.0f);
    }
    lp.clearcoat = m.clearcoat;
    if (m.clearcoat > 0.0f) {
        if (m.clearcoat_texture.valid()) lp.clearcoat *= sample_texture(scene, m.clearcoat_texture, s, blur).r;
        lp.clearcoat_roughness = m.clearcoat_roughness;
        if (m.clearcoat_roughness_texture.valid())
            lp.clearcoat_roughness *= sample_texture(scene, m.clearcoat_roughness_texture, s, blur).g;
        lp.coat_normal = mapped_normal(scene, m.clearcoat_normal_texture, m.clearcoat_normal_scale, s, blur);
    }
    lp.sheen_color = m.sheen_color;
    if (max_component(m.sheen_color) > 0.0f) {
        if (m.sheen_color_texture.valid()) lp.sheen_color *= vec3(sample_texture(scene, m.sheen_color_texture, s, blur));
        lp.sheen_roughness = m.sheen_roughness;
        if (m.sheen_roughness_texture.valid()) lp.sheen_roughness *= sample_texture(scene, m.sheen_roughness_texture, s, blur).a;
    }
    return lp;
}

}  // namespace orbitrace
