// glTF loading: instancing, generated normals and tangents, GLB, lights, and malformed files.
#include "core/error.h"
#include "scene/gltf_loader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include "scratch.h"

#include <cstring>
#include <filesystem>
#include <fstream>

#include <unistd.h>

namespace orbitrace {
namespace loader_tests {  // named: the test files of a module are compiled in batches

namespace fs = std::filesystem;

std::string model(const std::string& rel) { return std::string(ORBITRACE_TEST_MODELS_DIR) + "/" + rel; }
std::string source(const std::string& rel) { return std::string(ORBITRACE_SOURCE_DIR) + "/" + rel; }

Scene load_collecting(const std::string& file, std::vector<std::string>* warnings) {
    LoadOptions opt;
    opt.warn = [warnings](const std::string& w) { warnings->push_back(w); };
    return load_gltf(file, opt);
}

fs::path temp_dir() {
    static const fs::path d = test::scratch_dir("loader_test", /*whole_program=*/true);
    return d;
}

// A one-triangle glTF with the buffer as a data URI; `patch` edits the JSON text.
// The default buffer: positions (0,0,0) (1,0,0) (0,1,0); indices 0 1 2.
const std::string kTriangle = "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA=";

std::string write_triangle_gltf(const std::string& name, const std::string& extra_top = "",
                                const std::string& node = R"({"mesh": 0})", const std::string& indices_count = "3",
                                const std::string& buffer_uri = kTriangle, const std::string& primitive_extra = "") {
    // 3 float3 positions (36 bytes) + 3 uint16 indices (6 bytes, padded to 8).
    std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
      "nodes": [)" + node + R"(],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1)" + primitive_extra + R"(}]}],
      "buffers": [{"byteLength": 44, "uri": ")" + buffer_uri + R"("}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                    {"bufferView": 1, "componentType": 5123, "count": )" + indices_count + R"(, "type": "SCALAR"}])" +
                       extra_top + "}";
    const fs::path p = temp_dir() / name;
    std::ofstream(p) << json;
    return p.string();
}

TEST(Loader, SharedMeshesBecomeInstancesNotCopies) {
    std::vector<std::string> w;
    const Scene s = load_collecting(model("MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf"), &w);
    EXPECT_GT(s.rendered_triangle_count(), 1'000'000u);
    EXPECT_LT(s.stored_triangle_count(), 20'000u);
    int instanced = 0;
    for (const Instance& i : s.instances) instanced += !i.identity;
    EXPECT_GT(instanced, 90);
}

TEST(Loader, CornellBoxMaterialsAndCamera) {
    std::vector<std::string> w;
    const Scene s = load_collecting(source("scenes/cornell_box.gltf"), &w);
    EXPECT_TRUE(w.empty()) << w.front();
    EXPECT_EQ(s.stored_triangle_count(), 38u);
    ASSERT_EQ(s.cameras.size(), 1u);
    EXPECT_NEAR(s.cameras[0].yfov_rad, 0.686048, 1e-6);
    EXPECT_NEAR(glm::distance(s.cameras[0].pose.position, dvec3(0.278, 0.273, -0.8)), 0.0, 1e-9);
    EXPECT_NEAR(glm::dot(s.cameras[0].pose.forward(), dvec3(0, 0, 1)), 1.0, 1e-9);  // rotation [0,1,0,0] looks to +Z
    const Material* light = nullptr;
    for (const Material& m : s.materials)
        if (m.name == "light") light = &m;
    ASSERT_NE(light, nullptr);
    EXPECT_NEAR(light->emissive.x, 17.0f, 1e-4f);
    EXPECT_NEAR(light->emissive.y, 12.0f, 1e-4f);
    EXPECT_NEAR(light->emissive.z, 4.0f, 1e-4f);
    EXPECT_EQ(s.materials[0].specular, 0.0f);  // KHR_materials_specular: pure Lambert walls
}

TEST(Loader, GlbLoadsLikeTheSameSceneAsGltf) {
    tinygltf::Model model;
    tinygltf::TinyGLTF io;
    std::string err, warn;
    ASSERT_TRUE(io.LoadASCIIFromFile(&model, &err, &warn, source("scenes/cornell_box.gltf"))) << err;
    const fs::path glb = temp_dir() / "cornell.glb";
    ASSERT_TRUE(io.WriteGltfSceneToFile(&model, glb.string(), true, true, false, true));
    std::vector<std::string> w;
    const Scene a = load_collecting(source("scenes/cornell_box.gltf"), &w);
    const Scene b = load_collecting(glb.string(), &w);
    EXPECT_EQ(a.stored_triangle_count(), b.stored_triangle_count());
    EXPECT_EQ(a.materials.size(), b.materials.size());
    ASSERT_EQ(a.meshes.size(), b.meshes.size());
    EXPECT_EQ(a.meshes[0].positions, b.meshes[0].positions);
}

TEST(Loader, MissingNormalsAreGeneratedFlat) {
    std::vector<std::string> w;
    const Scene s = load_collecting(write_triangle_gltf("flat.gltf"), &w);
    ASSERT_EQ(s.meshes.size(), 1u);
    for (const vec3& n : s.meshes[0].normals) EXPECT_EQ(n, vec3(0, 0, 1));
}

TEST(Loader, NormalMapWithoutTangentsGetsTangents) {
    std::vector<std::string> w;
    const Scene s = load_collecting(model("NormalTangentTest/NormalTangentTest.gltf"), &w);
    bool any = false;
    for (const Mesh& m : s.meshes) {
        if (m.tangents.empty()) continue;
        any = true;
        for (size_t i = 0; i < m.tangents.size(); ++i) {
            EXPECT_NEAR(glm::length(vec3(m.tangents[i])), 1.0f, 1e-4f);
            EXPECT_NEAR(glm::dot(vec3(m.tangents[i]), m.normals[i]), 0.0f, 1e-4f);
        }
    }
    EXPECT_TRUE(any);
}

TEST(Loader, TangentsAreGeneratedFromTheNormalTexturesUvSet) {
    // A quad facing +Z whose TEXCOORD_0 runs U up the quad and TEXCOORD_1 runs U to the right;
    // the normal texture reads TEXCOORD_1, so the tangent must be +X (from TEXCOORD_0 it is +Y).
    const float f[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0,  // POSITION
                       0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1,  // NORMAL
                       0, 0, 0, 1, 1, 1, 1, 0,              // TEXCOORD_0
                       0, 1, 1, 1, 1, 0, 0, 0};             // TEXCOORD_1
    const uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
    std::string bin(sizeof f + sizeof idx, '\0');
    std::memcpy(bin.data(), f, sizeof f);
    std::memcpy(bin.data() + sizeof f, idx, sizeof idx);
    std::ofstream(temp_dir() / "uvset.bin", std::ios::binary) << bin;
    const fs::path p = temp_dir() / "uvset.gltf";
    std::ofstream(p) << R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2, "TEXCOORD_1": 3}, "indices": 4, "material": 0}]}],
      "materials": [{"normalTexture": {"index": 0, "texCoord": 1}}],
      "textures": [{"source": 0}],
      "images": [{"uri": "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAIAAAACCAIAAAD91JpzAAAAEElEQVR4nGPYvOwdEDFAKAA+5gkdIZyTIAAAAABJRU5ErkJggg=="}],
      "buffers": [{"byteLength": 172, "uri": "uvset.bin"}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 48},
                      {"buffer": 0, "byteOffset": 96, "byteLength": 64}, {"buffer": 0, "byteOffset": 160, "byteLength": 12}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                    {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
                    {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
                    {"bufferView": 2, "byteOffset": 32, "componentType": 5126, "count": 4, "type": "VEC2"},
                    {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}]})";
    std::vector<std::string> w;
    const Scene s = load_collecting(p.string(), &w);
    ASSERT_EQ(s.meshes.size(), 1u);
    ASSERT_EQ(s.meshes[0].tangents.size(), 4u);
    for (const vec4& t : s.meshes[0].tangents) {
        EXPECT_NEAR(glm::distance(vec3(t), vec3(1, 0, 0)), 0.0f, 1e-5f);
        EXPECT_EQ(t.w, 1.0f);
    }
}

TEST(Loader, PunctualLightsAreRead) {
    std::vector<std::string> w;
    const Scene s = load_collecting(model("DracoSphereLights/sphere_lights.gltf"), &w);
    int point = 0, spot = 0, directional = 0;
    for (const PunctualLight& l : s.lights) {
        point += l.type == PunctualLight::Type::point;
        spot += l.type == PunctualLight::Type::spot;
        directional += l.type == PunctualLight::Type::directional;
    }
    EXPECT_GT(point + spot + directional, 0);
}

TEST(LoaderErrors, MissingFileNamesIt) {
    try {
        load_gltf("/nonexistent/scene.gltf");
        FAIL();
    } catch (const InputError& e) {
        EXPECT_STREQ(e.what(), "/nonexistent/scene.gltf: scene file not found");
    }
}

std::string error_of(const std::string& file) {
    try {
        load_gltf(file);
    } catch (const InputError& e) {
        return e.what();
    }
    return "(no error)";
}

// The one-triangle file with COLOR_0 as a third accessor over the positions' bytes.
std::string write_colored_triangle(const std::string& name, const std::string& color_accessor, bool with_material) {
    const std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "COLOR_0": 2}, "indices": 1)" +
                             std::string(with_material ? R"(, "material": 0)" : "") + R"(}]}],
      "materials": [{"name": "m"}],
      "buffers": [{"byteLength": 44, "uri": ")" + kTriangle + R"("}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}, )" + color_accessor + "]}";
    const fs::path p = temp_dir() / name;
    std::ofstream(p) << json;
    return p.string();
}

TEST(Loader, VertexColorsGetTheirOwnMaterialCopy) {
    std::vector<std::string> w;
    for (bool with_material : {true, false}) {
        const Scene s = load_collecting(
            write_colored_triangle("color_ok.gltf", R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"})", with_material), &w);
        ASSERT_EQ(s.meshes.size(), 1u);
        ASSERT_EQ(s.meshes[0].colors.size(), 3u);
        EXPECT_EQ(s.meshes[0].colors[1], vec4(1, 0, 0, 1));  // VEC3: alpha 1
        const Material& m = s.materials[s.meshes[0].triangle_material[0]];
        EXPECT_TRUE(m.vertex_color);
        EXPECT_EQ(m.name, with_material ? "m" : "default");
        for (const Material& other : s.materials)
            if (&other != &m) {
                EXPECT_FALSE(other.vertex_color);
            }
    }
    EXPECT_TRUE(w.empty()) << w.front();
    // Normalized unsigned bytes, VEC4, over the second position: 1.0f is the bytes 00 00 80 3f.
    const Scene s = load_collecting(write_colored_triangle("color_u8.gltf",
        R"({"bufferView": 0, "byteOffset": 12, "componentType": 5121, "normalized": true, "count": 3, "type": "VEC4"})", true), &w);
    EXPECT_EQ(s.meshes[0].colors[0], vec4(0.0f, 0.0f, 128.0f / 255.0f, 63.0f / 255.0f));
}

TEST(LoaderErrors, VertexColorsOfAnUnsupportedTypeAreNamed) {
    EXPECT_EQ(error_of(write_colored_triangle("color_u8_raw.gltf",
                  R"({"bufferView": 0, "componentType": 5121, "count": 3, "type": "VEC4"})", true)),
              temp_dir().string() + "/color_u8_raw.gltf:/accessors/2/componentType: wrong component type for "
              "/meshes/0/primitives/0/attributes/COLOR_0; expected 5126 (float), or 5121 / 5123 with normalized: true, found 5121");
    EXPECT_THAT(error_of(write_colored_triangle("color_vec2.gltf",
                    R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC2"})", true)),
                ::testing::HasSubstr("/accessors/2/type: wrong accessor type for /meshes/0/primitives/0/attributes/COLOR_0; expected VEC3 or VEC4"));
}

TEST(LoaderErrors, TruncatedGlb) {
    const fs::path p = temp_dir() / "truncated.glb";
    std::ofstream(p, std::ios::binary) << "glTF\x02";
    EXPECT_EQ(error_of(p), p.string() + ": truncated GLB file; expected a 12-byte header, found 5 bytes");
}

TEST(LoaderErrors, MissingBinNamesIt) {
    const std::string f = write_triangle_gltf("nobin.gltf", "", R"({"mesh": 0})", "3", "missing.bin");
    EXPECT_EQ(error_of(f), f + ":/buffers/0/uri: buffer file not found; expected 'missing.bin' in the scene's folder " +
                               fs::weakly_canonical(fs::path(f).parent_path()).string());
}

TEST(LoaderErrors, VertexIndexOutOfRange) {
    // Indices 0 1 5 on three vertices.
    const std::string f = write_triangle_gltf("index5.gltf", "", R"({"mesh": 0})", "3",
                                              "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAUAAAA=");
    EXPECT_EQ(error_of(f), f + ":/accessors/1: vertex index out of range in /meshes/0/primitives/0; expected < 3, found 5");
}

TEST(LoaderWarnings, MissingTextureWarnsOnceAndKeepsTheFactor) {
    const std::string f = write_triangle_gltf(
        "notex.gltf",
        R"(, "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1], "baseColorTexture": {"index": 0}}}],
           "textures": [{"source": 0}], "images": [{"uri": "nowhere.png"}])",
        R"({"mesh": 0})", "3", kTriangle, R"(, "material": 0)");
    std::vector<std::string> w;
    const Scene s = load_collecting(f, &w);
    ASSERT_EQ(w.size(), 1u) << w[0];
    EXPECT_EQ(w[0], f + ": cannot load texture 'nowhere.png' (file missing or unreadable); using the material's factor alone "
                        "(/materials/0/pbrMetallicRoughness/baseColorTexture)");
    EXPECT_FALSE(s.materials[0].base_color_texture.valid());
    EXPECT_EQ(s.materials[0].base_color, vec4(0.2f, 0.4f, 0.6f, 1.0f));
}

TEST(LoaderWarnings, DegenerateAndZeroAreaEmittersAreDropped) {
    // One triangle whose three corners coincide, with an emissive material.
    const std::string f = write_triangle_gltf(
        "zero.gltf", R"(, "materials": [{"emissiveFactor": [1, 1, 1]}])", R"({"mesh": 0})", "3",
        "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAABAAIAAAA=", R"(, "material": 0)");
    std::vector<std::string> w;
    const Scene s = load_collecting(f, &w);
    ASSERT_EQ(w.size(), 1u);
    EXPECT_EQ(w[0], f + ": 1 degenerate (zero-area) triangles dropped from mesh 0");
    EXPECT_EQ(s.rendered_triangle_count(), 0u);
}

TEST(LoaderErrors, IndexOutOfRangeIsNamed) {
    // Index buffer says 3 indices, but the accessor is then asked for 4: past its bufferView.
    const std::string f = write_triangle_gltf("past.gltf", "", R"({"mesh": 0})", "4");
    try {
        load_gltf(f);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_THAT(e.what(), ::testing::HasSubstr("/accessors/1: accessor reads past the end of its bufferView"));
    }
}

TEST(LoaderErrors, NanInANodeTransform) {
    // JSON has no NaN literal; an overflowing number is how one reaches a file.
    const std::string f = write_triangle_gltf("nan.gltf", "", R"({"mesh": 0, "translation": [0, 1e999, 0]})");
    EXPECT_EQ(error_of(f), f + ": [json.exception.out_of_range.406] number overflow parsing '1e999'");
}

TEST(LoaderErrors, UnknownRequiredExtension) {
    const std::string f = write_triangle_gltf("ext.gltf", R"(, "extensionsUsed": ["EXT_mesh_gpu_instancing"], "extensionsRequired": ["EXT_mesh_gpu_instancing"])");
    try {
        load_gltf(f);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_THAT(e.what(), ::testing::HasSubstr("/extensionsRequired: requires extension EXT_mesh_gpu_instancing, which orbitrace does not support"));
    }
}

TEST(LoaderErrors, UnsupportedUsedExtensionWarnsOnce) {
    std::vector<std::string> w;
    load_collecting(write_triangle_gltf("used.gltf", R"(, "extensionsUsed": ["EXT_fancy"])"), &w);
    ASSERT_EQ(w.size(), 1u);
    EXPECT_THAT(w[0], ::testing::HasSubstr("extension EXT_fancy is not supported; it is ignored"));
}

}  // namespace loader_tests
}  // namespace orbitrace

namespace orbitrace {
namespace loader_tests {

TEST(LoaderRegressions, EveryReproducerGivesAnInputErrorOrAValidScene) {
    int files = 0;
    for (const auto& e : fs::directory_iterator(source("tests/fuzz_regressions"))) {
        if (e.path().extension() != ".gltf" && e.path().extension() != ".glb") continue;
        ++files;
        SCOPED_TRACE(e.path().string());
        try {
            std::vector<std::string> w;
            const Scene s = load_collecting(e.path().string(), &w);
            for (const Instance& inst : s.instances)
                for (uint32_t i : s.meshes[inst.mesh].indices) ASSERT_LT(i, s.meshes[inst.mesh].positions.size());
        } catch (const InputError&) {
        }
    }
    EXPECT_GE(files, 3);
}

TEST(LoaderRegressions, ForgedCountsAndSparseIndicesAreNamed) {
    EXPECT_THAT(error_of(source("tests/fuzz_regressions/huge_count.gltf")),
                ::testing::HasSubstr("/accessors/0: accessor reads past the end of its bufferView"));
    EXPECT_THAT(error_of(source("tests/fuzz_regressions/sparse_out_of_range.gltf")),
                ::testing::HasSubstr("/accessors/0/sparse/indices: sparse index out of range; expected < 3, found 16256"));
    EXPECT_THAT(error_of(source("tests/fuzz_regressions/node_cycle.gltf")),
                ::testing::HasSubstr("/nodes/0: the node hierarchy has a cycle"));
}

// A file tinygltf cannot parse because an extension it requires (one orbitrace does not support)
// left an accessor without data: the message names the extension (issue 15), not that symptom.
TEST(LoaderErrors, UnparsableFileNamesTheRequiredExtension) {
    std::string json = R"({"asset": {"version": "2.0"}, "extensionsUsed": ["EXT_made_up_compression"],
      "extensionsRequired": ["EXT_made_up_compression"], "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "extensions": {"EXT_made_up_compression": {}}}]}],
      "accessors": [{"componentType": 5126, "count": 3, "type": "VEC3"}, {"componentType": 5123, "count": 3, "type": "SCALAR"}]})";
    const fs::path file = temp_dir() / "made_up_compression.gltf";
    std::ofstream(file) << json;
    try {
        LoadOptions quiet;
        quiet.warn = [](const std::string&) {};
        load_gltf(file, quiet);
        FAIL() << "loaded a file whose indices have no data";
    } catch (const InputError& e) {
        EXPECT_THAT(e.what(), ::testing::HasSubstr(file.string() + ":/extensionsRequired: requires extension EXT_made_up_compression, "
                                                   "which orbitrace does not support; expected only extensions orbitrace supports ("));
    }
}

}  // namespace loader_tests
}  // namespace orbitrace

namespace orbitrace {
namespace loader_tests {

// Issue 23: 8-bit images stay 8 bits a channel, held once however many textures use them (here
// as sRGB base colour and as linear metallic-roughness), and decode at lookup to what the
// per-texel float conversion gave before; 16-bit images become floats (sRGB ones linearised at
// load, in their own copy). 2 x 1 PNGs: RGB8 (128, 64, 255) (0, 255, 51); grey16 19661, 58982.
TEST(Loader, TexturesKeepTheirSourcePrecisionAndShareOneCopy) {
    const std::string p8 = "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAIAAAABCAIAAAB7QOjdAAAAD0lEQVR4nGNo"
                           "cPjP8N8YAAp0AvIvCqkLAAAAAElFTkSuQmCC";
    const std::string p16 = "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAIAAAABEAAAAACB2fwVAAAADUlEQVR4nGPw"
                            "OfssDQAFzgJmvLeBGgAAAABJRU5ErkJggg==";
    const std::string extra = R"(, "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
        "metallicRoughnessTexture": {"index": 0}}, "emissiveFactor": [1, 1, 1], "emissiveTexture": {"index": 1},
        "normalTexture": {"index": 1}}],
      "textures": [{"source": 0}, {"source": 1}],
      "images": [{"uri": ")" + p8 + R"("}, {"uri": ")" + p16 + R"("}])";
    std::vector<std::string> w;
    const Scene s = load_collecting(write_triangle_gltf("texture_precision.gltf", extra, R"({"mesh": 0})", "3", kTriangle,
                                                        R"(, "material": 0)"), &w);
    ASSERT_GE(s.materials.size(), 1u);  // the file's, then the loader's default
    const Material& m = s.materials[0];
    const Texture& base = s.textures.at(size_t(m.base_color_texture.texture));
    const Texture& mr = s.textures.at(size_t(m.metallic_roughness_texture.texture));
    const Texture& emissive = s.textures.at(size_t(m.emissive_texture.texture));
    const Texture& normal = s.textures.at(size_t(m.normal_texture.texture));
    ASSERT_TRUE(base.rgba8 && mr.rgba8);
    EXPECT_EQ(base.rgba8.get(), mr.rgba8.get());  // one copy of the image
    EXPECT_TRUE(base.srgb);
    EXPECT_FALSE(mr.srgb);
    EXPECT_EQ(base.texel_bytes(), 64u);  // one 4 x 4 block of RGBA8
    auto srgb = [](float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); };
    EXPECT_EQ(base.texel(0, 0), vec4(srgb(128 * (1.0f / 255)), srgb(64 * (1.0f / 255)), srgb(1.0f), 1.0f));
    EXPECT_EQ(mr.texel(1, 0), vec4(0.0f, 255 * (1.0f / 255), 51 * (1.0f / 255), 1.0f));
    // Bilinear halfway between the two texel centres: the mean of the linear values.
    EXPECT_NEAR(base.sample(vec2(0.5f, 0.5f)).g, 0.5f * (srgb(64 / 255.0f) + 1.0f), 1e-6f);
    ASSERT_TRUE(emissive.rgba32f && normal.rgba32f);
    EXPECT_FALSE(emissive.rgba8 || normal.rgba8);
    EXPECT_NE(emissive.rgba32f.get(), normal.rgba32f.get());  // the linearised copy
    EXPECT_NEAR(normal.texel(0, 0).r, 19661.0f / 65535.0f, 1e-7f);
    EXPECT_EQ(normal.texel(0, 0).g, normal.texel(0, 0).r);  // grey replicated
    EXPECT_EQ(normal.texel(1, 0).a, 1.0f);
    EXPECT_NEAR(emissive.texel(1, 0).b, srgb(58982.0f / 65535.0f), 1e-6f);
}

}  // namespace loader_tests
}  // namespace orbitrace
