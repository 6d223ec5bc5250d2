// KHR_materials_pbrSpecularGlossiness, converted to metallic-roughness (Khronos's conversion).
#include "scene/gltf_loader.h"

#include <gtest/gtest.h>

namespace orbitrace {
namespace {

Material load_material(const std::string& extension) {
    const std::string json = R"({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_materials_pbrSpecularGlossiness"],
      "extensionsRequired": ["KHR_materials_pbrSpecularGlossiness"], "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
      "materials": [{"extensions": {"KHR_materials_pbrSpecularGlossiness": )" + extension + R"(}}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
      "buffers": [{"byteLength": 44, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA="}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]})";
    std::vector<std::string> w;
    LoadOptions opt;
    opt.warn = [&w](const std::string& m) { w.push_back(m); };
    const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(json.data()), json.size());
    const Scene s = load_gltf_memory(bytes, {}, "sg.gltf", opt);
    EXPECT_TRUE(w.empty()) << w.front();
    return s.materials.at(0);
}

TEST(SpecularGlossiness, ADielectricKeepsItsDiffuseColour) {
    const Material m = load_material(R"({"diffuseFactor": [0.5, 0.25, 0.1, 0.8], "specularFactor": [0.04, 0.04, 0.04], "glossinessFactor": 0.3})");
    EXPECT_NEAR(m.metallic, 0.0f, 1e-5f);
    EXPECT_NEAR(m.base_color.r, 0.5f, 1e-5f);
    EXPECT_NEAR(m.base_color.g, 0.25f, 1e-5f);
    EXPECT_NEAR(m.base_color.a, 0.8f, 1e-6f);
    EXPECT_NEAR(m.roughness, 0.7f, 1e-5f);
}

TEST(SpecularGlossiness, AMetalTakesItsSpecularColour) {
    const Material m = load_material(R"({"diffuseFactor": [0, 0, 0, 1], "specularFactor": [1.0, 0.766, 0.336], "glossinessFactor": 0.9})");
    EXPECT_NEAR(m.metallic, 1.0f, 1e-3f);
    EXPECT_NEAR(m.base_color.r, 1.0f, 1e-3f);
    EXPECT_NEAR(m.base_color.g, 0.766f, 1e-3f);
    EXPECT_NEAR(m.base_color.b, 0.336f, 1e-3f);
    EXPECT_NEAR(m.roughness, 0.1f, 1e-5f);
}

}  // namespace
}  // namespace orbitrace
