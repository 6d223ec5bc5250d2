// KHR_materials_transmission, _volume, _clearcoat and _sheen read into Material
// (scene/gltf_material_extensions.cpp): values, defaults, textures, and errors that name the place.
#include "core/error.h"
#include "scene/gltf_loader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "scratch.h"

#include <cmath>
#include <filesystem>
#include <fstream>

namespace orbitrace {
namespace {

namespace fs = std::filesystem;

// One triangle (positions (0,0,0) (1,0,0) (0,1,0)) with one material whose "extensions" object is `ext`,
// and one texture (a 1x1 PNG as a data URI) the extensions may name as texture 0.
std::string triangle_with(const std::string& name, const std::string& ext) {
    const std::string png =
        "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8DwHwAFBQIAX8jx0gAAAABJRU5ErkJggg==";
    const std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
      "materials": [{"extensions": )" + ext + R"(}],
      "textures": [{"source": 0}], "images": [{"uri": ")" + png + R"("}],
      "buffers": [{"byteLength": 44, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA="}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]})";
    static const fs::path dir = test::scratch_dir("material_extensions", /*whole_program=*/true);
    const fs::path p = dir / name;
    std::ofstream(p) << json;
    return p.string();
}

Material load_material(const std::string& file, std::vector<std::string>* warnings = nullptr) {
    LoadOptions opt;
    opt.warn = [warnings](const std::string& w) {
        if (warnings) warnings->push_back(w);
    };
    return load_gltf(file, opt).materials.at(0);
}

TEST(MaterialExtensions, TransmissionAndVolume) {
    std::vector<std::string> w;
    const Material m = load_material(triangle_with("glass.gltf", R"({
        "KHR_materials_transmission": {"transmissionFactor": 0.8, "transmissionTexture": {"index": 0}},
        "KHR_materials_volume": {"thicknessFactor": 0.2, "thicknessTexture": {"index": 0},
                                 "attenuationColor": [0.5, 0.25, 1.0], "attenuationDistance": 2.0}})"), &w);
    EXPECT_TRUE(m.layered);
    EXPECT_FLOAT_EQ(m.transmission, 0.8f);
    EXPECT_TRUE(m.transmission_texture.valid());
    EXPECT_TRUE(m.volume);
    EXPECT_FLOAT_EQ(m.thickness, 0.2f);
    EXPECT_TRUE(m.thickness_texture.valid());
    EXPECT_FLOAT_EQ(m.attenuation_distance, 2.0f);
    const vec3 sigma = m.sigma_a();  // -ln(c) / d
    EXPECT_NEAR(sigma.x, std::log(2.0f) / 2.0f, 1e-6f);
    EXPECT_NEAR(sigma.y, std::log(4.0f) / 2.0f, 1e-6f);
    EXPECT_NEAR(sigma.z, 0.0f, 1e-6f);
    for (const std::string& s : w) EXPECT_THAT(s, ::testing::Not(::testing::HasSubstr("not supported"))) << s;
}

TEST(MaterialExtensions, DefaultsAreTheExtensionsOwn) {
    const Material m = load_material(triangle_with("defaults.gltf", R"({
        "KHR_materials_transmission": {}, "KHR_materials_volume": {}, "KHR_materials_clearcoat": {}, "KHR_materials_sheen": {}})"));
    EXPECT_FALSE(m.layered);  // every factor 0: the material is glTF core
    EXPECT_EQ(m.transmission, 0.0f);
    EXPECT_TRUE(m.volume);
    EXPECT_EQ(m.thickness, 0.0f);
    EXPECT_TRUE(std::isinf(m.attenuation_distance));
    EXPECT_EQ(m.sigma_a(), vec3(0.0f));
    EXPECT_EQ(m.clearcoat, 0.0f);
    EXPECT_EQ(m.sheen_color, vec3(0.0f));
}

TEST(MaterialExtensions, ClearcoatAndSheen) {
    const Material m = load_material(triangle_with("coat.gltf", R"({
        "KHR_materials_clearcoat": {"clearcoatFactor": 1.0, "clearcoatTexture": {"index": 0}, "clearcoatRoughnessFactor": 0.3,
                                    "clearcoatRoughnessTexture": {"index": 0}, "clearcoatNormalTexture": {"index": 0, "scale": 0.5}},
        "KHR_materials_sheen": {"sheenColorFactor": [1.0, 0.5, 0.0], "sheenColorTexture": {"index": 0},
                                "sheenRoughnessFactor": 0.4, "sheenRoughnessTexture": {"index": 0}}})"));
    EXPECT_TRUE(m.layered);
    EXPECT_FLOAT_EQ(m.clearcoat, 1.0f);
    EXPECT_FLOAT_EQ(m.clearcoat_roughness, 0.3f);
    EXPECT_TRUE(m.clearcoat_texture.valid());
    EXPECT_TRUE(m.clearcoat_roughness_texture.valid());
    EXPECT_TRUE(m.clearcoat_normal_texture.valid());
    EXPECT_FLOAT_EQ(m.clearcoat_normal_scale, 0.5f);
    EXPECT_EQ(m.sheen_color, vec3(1.0f, 0.5f, 0.0f));
    EXPECT_FLOAT_EQ(m.sheen_roughness, 0.4f);
    EXPECT_TRUE(m.sheen_color_texture.valid());
    EXPECT_TRUE(m.sheen_roughness_texture.valid());
}

TEST(MaterialExtensions, Iridescence) {
    std::vector<std::string> w;
    const Material m = load_material(triangle_with("film.gltf", R"({
        "KHR_materials_iridescence": {"iridescenceFactor": 0.8, "iridescenceTexture": {"index": 0}, "iridescenceIor": 1.6,
                                      "iridescenceThicknessMinimum": 200, "iridescenceThicknessMaximum": 700,
                                      "iridescenceThicknessTexture": {"index": 0}}})"), &w);
    EXPECT_FALSE(m.layered);  // a film on the base's Fresnel, not a lobe
    EXPECT_FLOAT_EQ(m.iridescence, 0.8f);
    EXPECT_FLOAT_EQ(m.iridescence_ior, 1.6f);
    EXPECT_FLOAT_EQ(m.iridescence_thickness_min, 200.0f);
    EXPECT_FLOAT_EQ(m.iridescence_thickness_max, 700.0f);
    EXPECT_TRUE(m.iridescence_texture.valid());
    EXPECT_TRUE(m.iridescence_thickness_texture.valid());
    for (const std::string& s : w) EXPECT_THAT(s, ::testing::Not(::testing::HasSubstr("not supported"))) << s;
    const Material d = load_material(triangle_with("film_defaults.gltf", R"({"KHR_materials_iridescence": {}})"));
    EXPECT_EQ(d.iridescence, 0.0f);  // the extension's defaults: no effect
    EXPECT_FLOAT_EQ(d.iridescence_ior, 1.3f);
    EXPECT_FLOAT_EQ(d.iridescence_thickness_min, 100.0f);
    EXPECT_FLOAT_EQ(d.iridescence_thickness_max, 400.0f);
}

TEST(MaterialExtensions, Anisotropy) {
    const Material m = load_material(triangle_with("aniso.gltf", R"({
        "KHR_materials_anisotropy": {"anisotropyStrength": 0.6, "anisotropyRotation": 1.57, "anisotropyTexture": {"index": 0}}})"));
    EXPECT_FLOAT_EQ(m.anisotropy, 0.6f);
    EXPECT_FLOAT_EQ(m.anisotropy_rotation, 1.57f);
    EXPECT_TRUE(m.anisotropy_texture.valid());
    EXPECT_EQ(load_material(triangle_with("aniso_defaults.gltf", R"({"KHR_materials_anisotropy": {}})")).anisotropy, 0.0f);
}

TEST(MaterialExtensions, ErrorsNameTheFileAndThePlace) {
    const auto message = [](const std::string& name, const std::string& ext) {
        try {
            load_material(triangle_with(name, ext));
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_THAT(message("bad_color.gltf", R"({"KHR_materials_sheen": {"sheenColorFactor": [1, 0]}})"),
                ::testing::HasSubstr("bad_color.gltf:/materials/0/extensions/KHR_materials_sheen/sheenColorFactor"));
    EXPECT_THAT(message("bad_factor.gltf", R"({"KHR_materials_transmission": {"transmissionFactor": "x"}})"),
                ::testing::HasSubstr("/materials/0/extensions/KHR_materials_transmission/transmissionFactor: wrong value"));
    EXPECT_THAT(message("bad_texture.gltf", R"({"KHR_materials_clearcoat": {"clearcoatFactor": 1, "clearcoatNormalTexture": {"index": 5}}})"),
                ::testing::HasSubstr("/materials/0/extensions/KHR_materials_clearcoat/clearcoatNormalTexture/index: texture index out of range"));
    EXPECT_THAT(message("bad_film.gltf", R"({"KHR_materials_iridescence": {"iridescenceFactor": 1, "iridescenceIor": 0.5}})"),
                ::testing::HasSubstr("bad_film.gltf:/materials/0/extensions/KHR_materials_iridescence/iridescenceIor: film index below 1"));
}

}  // namespace
}  // namespace orbitrace
