// KHR_materials_pbrSpecularGlossiness with textures: the shading point is Khronos's conversion
// (scene/spec_gloss.h) of the factors times the texels there. specularGlossinessTexture was
// ignored (the factors alone converted), and a diffuseTexture under a non-dielectric specular
// was a per-channel scale of the factors' conversion, exact only for dielectric results.
#include "integrator/surface.h"
#include "scene/gltf_loader.h"
#include "scene/spec_gloss.h"

#include <gtest/gtest.h>

#include <span>
#include <string>
#include <vector>

namespace orbitrace {
namespace {

// 1x1 PNGs: sRGB (255, 230, 158) alpha 204, and sRGB (128, 64, 32) alpha 255.
const char* kGold = "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR4nGP4/2zeGQAIuwNQXK+7BwAAAABJRU5ErkJggg==";
const char* kBrown = "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR4nGNocFD4DwAEBAHg8uuA+QAAAABJRU5ErkJggg==";

Scene load(const std::string& extension, std::vector<std::string>* warnings) {
    const std::string json = R"({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_materials_pbrSpecularGlossiness"],
      "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
      "materials": [{"extensions": {"KHR_materials_pbrSpecularGlossiness": )" + extension + R"(}}],
      "textures": [{"source": 0}, {"source": 1}],
      "images": [{"uri": "data:image/png;base64,)" + std::string(kGold) + R"("}, {"uri": "data:image/png;base64,)" + kBrown + R"("}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
      "buffers": [{"byteLength": 44, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA="}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]})";
    LoadOptions opt;
    opt.warn = [warnings](const std::string& m) { warnings->push_back(m); };
    const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(json.data()), json.size());
    return load_gltf_memory(bytes, {}, "sg_textured.gltf", opt);
}

ShadingPoint shade(const Scene& scene) {
    SurfaceHit s;
    s.material = 0;
    s.uv[0] = vec2(0.5f);
    return eval_material(scene, s);
}

vec3 linear(int r, int g, int b) { return {srgb_to_linear(r / 255.0f), srgb_to_linear(g / 255.0f), srgb_to_linear(b / 255.0f)}; }

TEST(SpecGlossTexture, TheSpecularGlossinessTextureIsConvertedPerPoint) {
    std::vector<std::string> w;
    // Black diffuse, white factors: the texel alone makes a gold metal of glossiness 0.8.
    const Scene scene = load(R"({"diffuseFactor": [0, 0, 0, 1], "specularGlossinessTexture": {"index": 0}})", &w);
    for (const std::string& m : w) EXPECT_EQ(m.find("specularGlossinessTexture"), std::string::npos) << m;
    const ShadingPoint sp = shade(scene);
    const vec3 gold = linear(255, 230, 158);
    EXPECT_GT(sp.metallic, 0.99f);
    EXPECT_NEAR(sp.roughness, 1.0f - 204.0f / 255.0f, 1e-5f);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(sp.base_color[c], gold[c], 2e-3f) << c;
}

TEST(SpecGlossTexture, ADiffuseTextureUnderAGreySpecularIsConvertedPerPoint) {
    std::vector<std::string> w;
    const Scene scene = load(R"({"diffuseFactor": [1, 1, 1, 0.5], "specularFactor": [0.3, 0.3, 0.3], "glossinessFactor": 0.6,
                                  "diffuseTexture": {"index": 1}})", &w);
    const ShadingPoint sp = shade(scene);
    const MetalRoughness want = spec_gloss_to_metal_rough(linear(128, 64, 32), vec3(0.3f), 0.6f);
    EXPECT_GT(want.metallic, 0.1f);  // not a dielectric: a per-channel scale of the factors' result would be wrong
    EXPECT_NEAR(sp.metallic, want.metallic, 1e-6f);
    EXPECT_NEAR(sp.roughness, 0.4f, 1e-6f);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(sp.base_color[c], want.base_color[c], 1e-6f) << c;
    EXPECT_NEAR(sp.opacity, 0.5f, 1e-6f);
    // The factors' conversion scaled per channel by the texture (what was rendered) differs.
    const MetalRoughness factors = spec_gloss_to_metal_rough(vec3(1.0f), vec3(0.3f), 0.6f);
    EXPECT_GT(std::abs(factors.metallic - want.metallic), 0.05f);
}

TEST(SpecGlossTexture, UntexturedMaterialsAreConvertedAtLoad) {
    std::vector<std::string> w;
    const Scene scene = load(R"({"diffuseFactor": [0.5, 0.25, 0.1, 1], "specularFactor": [0.04, 0.04, 0.04], "glossinessFactor": 0.3})", &w);
    const Material& m = scene.materials[0];
    EXPECT_FALSE(m.spec_gloss);
    EXPECT_NEAR(m.base_color.r, 0.5f, 1e-5f);
    EXPECT_NEAR(m.roughness, 0.7f, 1e-5f);
}

}  // namespace
}  // namespace orbitrace
