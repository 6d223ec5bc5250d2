// Scene value types: meshes, instances, glTF materials, textures, lights and cameras, linked by
// uint32_t indices. World space is glTF's (right-handed, +Y up, metres). Colours are linear.
#pragma once

#include "camera/camera.h"
#include "core/math.h"
#include "scene/texture.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace orbitrace {

struct Bounds {
    vec3 lo{std::numeric_limits<float>::max()};
    vec3 hi{-std::numeric_limits<float>::max()};

    void extend(const vec3& p) { lo = glm::min(lo, p); hi = glm::max(hi, p); }
    void extend(const Bounds& b) { lo = glm::min(lo, b.lo); hi = glm::max(hi, b.hi); }
    bool empty() const { return lo.x > hi.x; }
    vec3 centre() const { return 0.5f * (lo + hi); }
    float radius() const { return 0.5f * glm::length(hi - lo); }
};

// A texture slot of a material: which texture, which UV set, and KHR_texture_transform.
struct TextureRef {
    int32_t texture = -1;  // index into Scene::textures, -1 = none
    uint8_t texcoord = 0;  // TEXCOORD_n
    mat3 uv_transform{1.0f};  // KHR_texture_transform as a 2D affine matrix (identity if absent)

    bool valid() const { return texture >= 0; }
    vec2 apply(vec2 uv) const { return vec2(uv_transform * vec3(uv, 1.0f)); }
};

enum class AlphaMode : uint8_t { opaque, mask, blend };

// glTF 2.0 pbrMetallicRoughness with KHR_materials_specular and KHR_materials_emissive_strength.
struct Material {
    std::string name;
    vec4 base_color{1.0f};           // baseColorFactor (linear RGBA)
    TextureRef base_color_texture;
    float metallic = 1.0f;           // metallicFactor (glTF default 1)
    float roughness = 1.0f;          // perceptual roughness; GGX alpha = roughness^2
    TextureRef metallic_roughness_texture;  // B = metallic, G = roughness
    TextureRef normal_texture;
    float normal_scale = 1.0f;
    vec3 emissive{0.0f};             // emissiveFactor * emissive_strength, radiance
    TextureRef emissive_texture;
    float ior = 1.5f;                // KHR_materials_ior (default 1.5)
    float specular = 1.0f;           // KHR_materials_specular specularFactor
    vec3 specular_color{1.0f};       // KHR_materials_specular specularColorFactor
    TextureRef specular_texture;     // A = specular
    TextureRef specular_color_texture;
    AlphaMode alpha_mode = AlphaMode::opaque;
    float alpha_cutoff = 0.5f;
    bool double_sided = false;
    // COLOR_0 multiplies base colour and alpha. Set only on the loader's copies of a material for
    // primitives that have COLOR_0, so shading reads SurfaceHit::color only where there is one.
    bool vertex_color = false;
    // KHR_materials_unlit: the loader makes the surface black and its emission the base colour
    // (factor, texture); the vertex colour multiplies that emission too.
    bool unlit = false;
    // KHR_materials_transmission, _volume, _clearcoat, _sheen (scene/gltf_material_extensions.cpp;
    // integrator/layers.h). Defaults are the extensions' own, and leave the material as glTF core.
    float transmission = 0.0f;        // transmissionFactor
    TextureRef transmission_texture;  // R
    float thickness = 0.0f;           // KHR_materials_volume thicknessFactor; 0 = thin-walled
    TextureRef thickness_texture;     // G
    vec3 attenuation_color{1.0f};     // KHR_materials_volume
    float attenuation_distance = std::numeric_limits<float>::infinity();
    bool volume = false;              // KHR_materials_volume present
    float clearcoat = 0.0f;           // clearcoatFactor
    TextureRef clearcoat_texture;     // R
    float clearcoat_roughness = 0.0f;
    TextureRef clearcoat_roughness_texture;  // G
    TextureRef clearcoat_normal_texture;
    float clearcoat_normal_scale = 1.0f;
    vec3 sheen_color{0.0f};           // sheenColorFactor
    TextureRef sheen_color_texture;   // RGB, sRGB
    float sheen_roughness = 0.0f;
    TextureRef sheen_roughness_texture;  // A
    // KHR_materials_anisotropy: the base's specular lobe, anisotropic GGX along a direction in the
    // tangent frame (integrator/bsdf.h).
    float anisotropy = 0.0f;            // anisotropyStrength; 0 = isotropic
    float anisotropy_rotation = 0.0f;   // radians, counter-clockwise from the tangent
    TextureRef anisotropy_texture;      // RG direction in [-1, 1] (linear), B strength
    // KHR_materials_pbrSpecularGlossiness with a texture (scene/spec_gloss.h): base_color holds
    // the diffuse factor (base_color_texture the diffuseTexture), and shading converts diffuse x
    // texture x COLOR_0, these factors x spec_gloss_texture to metallic-roughness at each point.
    bool spec_gloss = false;
    vec3 spec_gloss_specular{1.0f};   // specularFactor
    float spec_gloss_glossiness = 1.0f;  // glossinessFactor
    TextureRef spec_gloss_texture;    // specularGlossinessTexture: RGB specular (sRGB), A glossiness
    // KHR_materials_iridescence: a thin film on the base's Fresnel (integrator/iridescence.h).
    // Not a lobe: the base shades with it in GltfBsdf, layered or not.
    float iridescence = 0.0f;                 // iridescenceFactor; 0 = no film
    TextureRef iridescence_texture;           // R
    float iridescence_ior = 1.3f;
    float iridescence_thickness_min = 100.0f;  // nm
    float iridescence_thickness_max = 400.0f;  // nm; the thickness without a texture
    TextureRef iridescence_thickness_texture;  // G: mix(min, max, g)
    // Any of the lobes above is present (the integrator then shades with integrator/layers.h;
    // materials without them take exactly the path they took before).
    bool layered = false;

    // Absorption coefficient inside the volume (Beer-Lambert), per metre: -ln(attenuationColor) / attenuationDistance.
    vec3 sigma_a() const {
        if (!volume || !std::isfinite(attenuation_distance) || !(attenuation_distance > 0.0f)) return vec3(0.0f);
        const vec3 c = glm::clamp(attenuation_color, vec3(1e-6f), vec3(1.0f));
        return -glm::log(c) / attenuation_distance;
    }
    bool is_emissive() const { return max_component(emissive) > 0.0f; }
    bool has_alpha() const { return alpha_mode != AlphaMode::opaque; }
};

// Triangles of one glTF mesh (all its triangle primitives), in the mesh's object space.
struct Mesh {
    std::string name;
    std::vector<vec3> positions;
    std::vector<vec3> normals;      // per vertex, unit; generated when the file has none
    std::vector<vec4> tangents;     // per vertex (xyz, w = bitangent sign); may be empty
    std::vector<vec2> uv0, uv1;     // may be empty
    std::vector<vec4> colors;       // COLOR_0, linear RGBA; empty unless a primitive has it (white for the others)
    std::vector<uint32_t> indices;  // 3 per triangle
    std::vector<uint32_t> triangle_material;  // per triangle, index into Scene::materials
    std::vector<uint32_t> triangle_primitive;  // per triangle, the glTF primitive it came from

    size_t triangle_count() const { return indices.size() / 3; }
};

// One placement of a mesh. Meshes placed once are baked into world space by the loader (the
// instance then has an identity transform); meshes placed several times stay instanced.
struct Instance {
    uint32_t mesh = 0;
    mat4 world_from_object{1.0f};
    mat3 normal_to_world{1.0f};  // inverse transpose of the upper 3x3
    bool identity = true;
    bool mirrored = false;  // negative determinant: glTF reverses the front-face winding
    // glTF meshes that share all their accessors share one Mesh; when their materials differ,
    // this maps the primitive index to this placement's material (empty = the Mesh's own).
    std::vector<uint32_t> primitive_material;
    std::string node_name;
};

// KHR_lights_punctual, in renderer units: 1 candela = radiant intensity 1, 1 lux = irradiance 1.
struct PunctualLight {
    enum class Type : uint8_t { point, spot, directional } type = Type::point;
    vec3 position{0.0f};
    vec3 direction{0.0f, 0.0f, -1.0f};  // world direction the light points to (spot, directional)
    vec3 intensity{1.0f};               // colour * intensity
    float range = 0.0f;                 // 0 = infinite
    float cos_inner = 1.0f;
    float cos_outer = 0.70710678f;
    std::string name;
};

// A keyframed property of a node (glTF animation channel + sampler), times in seconds.
struct AnimationChannel {
    enum class Target : uint8_t { translation, rotation, scale } target = Target::translation;
    enum class Interpolation : uint8_t { step, linear, cubic_spline } interpolation = Interpolation::linear;
    std::vector<double> times;
    std::vector<dvec4> values;  // xyz (w unused) or a quaternion as stored, [x, y, z, w]; CUBICSPLINE: in, value, out per key
};

// A node of the default scene with its rest transform and any animation channels on it, so a
// camera can be placed by the node hierarchy at any time t.
struct SceneNode {
    std::string name;
    int32_t parent = -1;
    bool has_matrix = false;
    dmat4 matrix{1.0};
    dvec3 translation{0.0};
    dquat rotation{1.0, 0.0, 0.0, 0.0};
    dvec3 scale{1.0};
    std::vector<AnimationChannel> channels;
    int32_t camera = -1;  // index into Scene::cameras

    dmat4 local_at(double t) const;
};

struct SceneCamera {
    std::string name;
    int32_t node = -1;  // index into Scene::nodes
    CameraPose pose;
    double yfov_rad = radians(40.0);
    std::optional<double> aspect;
    double ortho_ymag = 0.0;  // > 0: orthographic (glTF ymag, half the view height in metres)
};

struct Scene {
    std::filesystem::path file;
    std::vector<Mesh> meshes;
    std::vector<Instance> instances;
    std::vector<Material> materials;
    std::vector<Texture> textures;
    std::vector<PunctualLight> lights;
    std::vector<SceneCamera> cameras;  // in node order of the default scene
    std::vector<SceneNode> nodes;      // glTF nodes (same indices); only those in the default scene have parents set
    Bounds bounds;                     // world-space bounds of all instances
    std::vector<std::string> extensions_used, extensions_required;  // as the file lists them
    std::vector<std::string> material_variants;  // KHR_materials_variants names, in file order
    uint64_t content_hash = 0;         // of the file and all it references (ContentHash; load_gltf sets it)

    uint32_t material_of(uint32_t instance, uint32_t prim) const {
        const Instance& inst = instances[instance];
        const Mesh& mesh = meshes[inst.mesh];
        return inst.primitive_material.empty() ? mesh.triangle_material[prim]
                                               : inst.primitive_material[mesh.triangle_primitive[prim]];
    }

    // World matrix of a node at time t (seconds), with every animation channel on it and its
    // parents applied; and the time span those channels cover (0, 0 when none).
    dmat4 node_world_at(int32_t node, double t) const;
    std::pair<double, double> node_animation_span(int32_t node) const;
    int32_t find_node(const std::string& name) const;  // -1 if none

    size_t stored_triangle_count() const;
    size_t rendered_triangle_count() const;
    size_t memory_bytes() const;  // meshes, textures and instances as held in memory
};

}  // namespace orbitrace
