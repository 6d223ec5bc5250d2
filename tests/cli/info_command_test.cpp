// `orbitrace info --json` against hand-computed figures of the test scenes.
#include "cli_util.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace orbitrace::test {
namespace {

nlohmann::json info(const std::string& scene) {
    const ProcessResult r = run_orbitrace("info --json " + quoted(scene));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out);
}

TEST(InfoCommand, PlaneUnderAPointLight) {
    // tools/make_test_scenes.py: a 10 m x 10 m plane in y = 0 (two triangles), a 10 cd point light
    // 1 m above it, a camera 2 m above looking down with yfov 0.5 rad.
    const nlohmann::json j = info(kSourceDir + "/scenes/test/plane_point.gltf");
    EXPECT_EQ(j["bounds"]["min"], nlohmann::json({-5.0, 0.0, -5.0}));
    EXPECT_EQ(j["bounds"]["max"], nlohmann::json({5.0, 0.0, 5.0}));
    EXPECT_EQ(j["bounds"]["centre"], nlohmann::json({0.0, 0.0, 0.0}));
    EXPECT_NEAR(j["bounds"]["radius"].get<double>(), std::sqrt(200.0) / 2.0, 1e-5);
    EXPECT_EQ(j["triangles"]["rendered"], 2);
    EXPECT_EQ(j["triangles"]["stored"], 2);
    EXPECT_EQ(j["meshes"], 1);
    EXPECT_EQ(j["instances"], 1);
    ASSERT_EQ(j["lights"].size(), 1u);
    EXPECT_EQ(j["lights"][0]["type"], "point");
    EXPECT_EQ(j["lights"][0]["position"], nlohmann::json({0.0, 1.0, 0.0}));
    EXPECT_EQ(j["lights"][0]["intensity"], nlohmann::json({10.0, 10.0, 10.0}));
    EXPECT_EQ(j["emissive_triangles"], 0);
    ASSERT_EQ(j["cameras"].size(), 1u);
    EXPECT_EQ(j["cameras"][0]["position"], nlohmann::json({0.0, 2.0, 0.0}));
    EXPECT_NEAR(j["cameras"][0]["yfov_deg"].get<double>(), 0.5 * 180.0 / M_PI, 1e-9);
    // -90 degrees about X (q and -q are the same rotation): x * w = -1/2.
    const auto& q = j["cameras"][0]["orientation_xyzw"];
    EXPECT_NEAR(q[0].get<double>() * q[3].get<double>(), -0.5, 1e-6);
    ASSERT_EQ(j["extensions"].size(), 2u);
    for (const auto& e : j["extensions"]) EXPECT_EQ(e["handling"], "supported");
    EXPECT_TRUE(j["animations"].empty());
    EXPECT_GT(j["memory"]["total_bytes"].get<double>(), 640.0 * 480 * 32);
}

TEST(InfoCommand, InstancingAnimationsAndEmitters) {
    // MetalRoughSpheresNoTextures: 12,207 stored triangles (2 degenerate dropped) placed 98 times.
    const nlohmann::json spheres = info(std::string(ORBITRACE_TEST_MODELS_DIR) + "/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf");
    EXPECT_EQ(spheres["triangles"]["stored"], 12207);
    EXPECT_EQ(spheres["triangles"]["rendered"], 1040213);
    EXPECT_GT(spheres["instances"].get<int>(), 1);
    // The Cornell box: 38 triangles, its light two emissive triangles.
    const nlohmann::json cornell = info(kSourceDir + "/scenes/cornell_box.gltf");
    EXPECT_EQ(cornell["triangles"]["rendered"], 38);
    EXPECT_EQ(cornell["emissive_triangles"], 2);
    // InterpolationTest animates nodes: each is listed with its channels and time span.
    const nlohmann::json interp = info(std::string(ORBITRACE_TEST_MODELS_DIR) + "/InterpolationTest/InterpolationTest.gltf");
    ASSERT_FALSE(interp["animations"].empty());
    for (const auto& a : interp["animations"]) {
        EXPECT_FALSE(a["channels"].empty());
        EXPECT_GT(a["end_s"].get<double>(), a["start_s"].get<double>());
    }
    // Text mode says the same in lines.
    const ProcessResult text = run_orbitrace("info " + quoted(kSourceDir + "/scenes/cornell_box.gltf"));
    EXPECT_EQ(text.exit_code, 0);
    EXPECT_THAT(text.out, ::testing::HasSubstr("triangles:   38 rendered, 38 stored"));
    EXPECT_EQ(run_orbitrace("info /nonexistent.gltf").exit_code, 2);
}

// KHR_materials_variants: info lists the names (text and JSON); render --variant refuses a name the
// file does not have, listing the ones it has, before rendering anything.
TEST(InfoCommand, MaterialVariantsAreListedAndAnUnknownOneIsRefused) {
    const std::filesystem::path dir = scratch_dir("info_variants");
    const std::filesystem::path file = dir / "variants.gltf";
    std::ofstream(file) << R"({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_materials_variants"],
      "extensions": {"KHR_materials_variants": {"variants": [{"name": "red"}, {"name": "blue"}]}},
      "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}], "materials": [{"name": "a"}, {"name": "b"}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0,
        "extensions": {"KHR_materials_variants": {"mappings": [{"material": 1, "variants": [1]}]}}}]}],
      "buffers": [{"byteLength": 44, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA="}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]})";
    EXPECT_EQ(info(file.string())["variants"], nlohmann::json({"red", "blue"}));
    const ProcessResult text = run_orbitrace("info " + quoted(file.string()));
    EXPECT_THAT(text.out, ::testing::HasSubstr("variant:     'blue'"));
    const ProcessResult r = run_orbitrace("render " + quoted(file.string()) + " --variant green --out " +
                                          quoted((dir / "f.exr").string()));
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, ::testing::HasSubstr("no material variant named 'green'; expected one of 'red', 'blue'"));
    EXPECT_FALSE(std::filesystem::exists(dir / "f.exr"));
    EXPECT_EQ(run_orbitrace("render " + quoted(file.string()) + " --variant blue --spp 1 --width 8 --height 6 --env 1,1,1 --quiet --out " +
                            quoted((dir / "f.exr").string())).exit_code, 0);
}

}  // namespace
}  // namespace orbitrace::test
