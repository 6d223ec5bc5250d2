// KHR_materials_variants: LoadOptions::variant picks each primitive's material from its mappings;
// the names are listed in Scene::material_variants; an unknown name is refused naming the others.
#include "core/error.h"
#include "scene/gltf_loader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace orbitrace {
namespace {

// One triangle (positions (0,0,0) (1,0,0) (0,1,0), indices 0 1 2) with material 0 by default, and
// materials 1 and 2 in variants "red" and "blue"; "green" maps nothing and keeps the default.
const std::string kVariants = R"({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_materials_variants"],
  "extensions": {"KHR_materials_variants": {"variants": [{"name": "red"}, {"name": "blue"}, {"name": "green"}]}},
  "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
  "materials": [{"name": "default"}, {"name": "red"}, {"name": "blue"}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0,
    "extensions": {"KHR_materials_variants": {"mappings": [{"material": 1, "variants": [0]}, {"material": 2, "variants": [1]}]}}}]}],
  "buffers": [{"byteLength": 44, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA="}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]})";

Scene load_variant(const std::string& variant, std::vector<std::string>* warnings = nullptr) {
    LoadOptions opt;
    opt.variant = variant;
    opt.warn = [warnings](const std::string& w) { if (warnings) warnings->push_back(w); };
    const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(kVariants.data()), kVariants.size());
    return load_gltf_memory(bytes, {}, "variants.gltf", opt);
}

std::string material_of_triangle(const Scene& s) {
    return s.materials.at(s.meshes.at(0).triangle_material.at(0)).name;
}

TEST(Variants, NamesAreListedAndTheDefaultMaterialIsUsedWithoutOne) {
    std::vector<std::string> w;
    const Scene s = load_variant("", &w);
    EXPECT_THAT(s.material_variants, ::testing::ElementsAre("red", "blue", "green"));
    EXPECT_EQ(material_of_triangle(s), "default");
    EXPECT_TRUE(w.empty()) << w.front();
}

TEST(Variants, AVariantPicksItsMappedMaterial) {
    EXPECT_EQ(material_of_triangle(load_variant("red")), "red");
    EXPECT_EQ(material_of_triangle(load_variant("blue")), "blue");
    EXPECT_EQ(material_of_triangle(load_variant("green")), "default");  // not mapped: the default
    EXPECT_NE(load_variant("red").content_hash, load_variant("").content_hash);  // --resume sees the change
}

TEST(Variants, AnUnknownNameIsRefusedListingTheNames) {
    try {
        load_variant("purple");
        FAIL() << "loaded an unknown variant";
    } catch (const InputError& e) {
        EXPECT_STREQ(e.what(), "variants.gltf:/extensions/KHR_materials_variants/variants: no material variant named 'purple'; "
                               "expected one of 'red', 'blue', 'green', found purple");
    }
}

}  // namespace
}  // namespace orbitrace
