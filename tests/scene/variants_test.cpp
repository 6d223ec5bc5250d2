// KHR_materials_variants: LoadOptions::variant picks each primitive's material from its mappings;
// the names are listed in Scene::material_variants; an unknown name is refused naming the others.
#include "core/error.h"
#include "scene/gltf_loader.h"
#include "scene/variants_scene.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace orbitrace {
namespace {

Scene load_variant(const std::string& variant, std::vector<std::string>* warnings = nullptr) {
    LoadOptions opt;
    opt.variant = variant;
    opt.warn = [warnings](const std::string& w) { if (warnings) warnings->push_back(w); };
    const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(test::kVariants.data()), test::kVariants.size());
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
