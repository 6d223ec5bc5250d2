// `--orbit`: a turntable of any model, framed from the scene's world bounds. Checked on models of
// very different scale and placement, from each frame's own worldToNDC: the eight corners of the
// bounds project inside the frame, the bounds' centre onto the frame's centre, and the model
// covers a good part of the frame.
#include "cli_util.h"
#include "camera/camera.h"
#include "imageio/exr.h"
#include "scene/gltf_loader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

namespace orbitrace::test {
namespace {

namespace fs = std::filesystem;

const std::string kModels = ORBITRACE_TEST_MODELS_DIR;

Bounds bounds_of(const std::string& file) {
    LoadOptions quiet;
    quiet.warn = [](const std::string&) {};
    return load_gltf(file, quiet).bounds;
}

// p_ndc = p_world * worldToNDC (row vectors, OpenEXR's convention), then the divide by w.
vec2 project(const glm::mat4& world_to_ndc_glm, const vec3& p) {
    const vec4 h = world_to_ndc_glm * vec4(p, 1.0f);  // read_exr returns the glm (column) form
    return vec2(h.x, h.y) / h.w;
}

// The Cornell box (0.55 m, with its own camera), moved off the origin and scaled, so neither its
// position nor its size nor its camera helps.
std::string off_centre_cornell(const fs::path& dir, double scale, dvec3 offset) {
    std::ifstream in(kSourceDir + "/scenes/cornell_box.gltf");
    nlohmann::json g = nlohmann::json::parse(in);
    const nlohmann::json roots = g["scenes"][0]["nodes"];
    g["nodes"].push_back({{"name", "moved"}, {"children", roots}, {"translation", {offset.x, offset.y, offset.z}},
                          {"scale", {scale, scale, scale}}});
    g["scenes"][0]["nodes"] = {g["nodes"].size() - 1};
    const fs::path file = dir / "moved_box.gltf";
    std::ofstream(file) << g.dump();
    return file.string();
}

void expect_framed(const std::string& scene, const fs::path& dir, const std::string& orbit) {
    SCOPED_TRACE(scene + " --orbit " + orbit);
    const ProcessResult r = run_orbitrace("render " + quoted(scene) + " --orbit " + orbit + " --frames 0-119:30 --spp 2 " +
                                          "--width 64 --height 48 --env 0.5,0.5,0.5 -q --out " + quoted((dir / "f_####.exr").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Bounds b = bounds_of(scene);
    for (int f = 0; f < 120; f += 30) {
        char name[32];
        std::snprintf(name, sizeof name, "f_%04d.exr", f);
        const ExrImage img = read_exr(dir / name);
        const glm::mat4 ndc = std::get<glm::mat4>(*img.find_attribute("worldToNDC"));
        for (int c = 0; c < 8; ++c) {
            const vec3 corner((c & 1) ? b.hi.x : b.lo.x, (c & 2) ? b.hi.y : b.lo.y, (c & 4) ? b.hi.z : b.lo.z);
            const vec2 p = project(ndc, corner);
            EXPECT_TRUE(p.x > 0.0f && p.x < 1.0f && p.y > 0.0f && p.y < 1.0f) << name << " corner " << c << " at " << p.x << "," << p.y;
        }
        const vec2 centre = project(ndc, b.centre());
        EXPECT_NEAR(centre.x, 0.5f, 1e-4f) << name;
        EXPECT_NEAR(centre.y, 0.5f, 1e-4f) << name;
        double coverage = 0.0;
        const ExrLayer& rgba = img.layers[0];
        for (size_t i = 3; i < rgba.pixels.size(); i += 4) coverage += rgba.pixels[i];
        coverage /= double(img.width * img.height);
        // A bounding sphere framed: a flat model seen edge-on (frame 30 of a grid) covers less.
        EXPECT_GT(coverage, f == 0 ? 0.1 : 0.03) << name << ": the model covers too little of the frame";
        EXPECT_EQ(std::get<int>(*img.find_attribute("orbitrace:frame")), f);
        EXPECT_NE(img.find_attribute("worldToCamera"), nullptr);
    }
}

TEST(Orbit, FramesModelsOfAnyScaleAndPlacement) {
    const fs::path dir = fresh_dir("orbit");
    // 7 mm wide, at the origin; instanced spheres.
    fs::create_directories(dir / "small");
    expect_framed(kModels + "/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf", dir / "small", "y");
    // 0.55 m with its own camera, 40 m off the origin at 1.5x scale: the file's camera is ignored.
    fs::create_directories(dir / "moved");
    expect_framed(off_centre_cornell(dir, 1.5, dvec3(40.0, -12.0, 25.0)), dir / "moved", "y");
    // A tiny box far away, orbited about x (over the poles) and an arbitrary axis.
    fs::create_directories(dir / "tiny_x");
    expect_framed(off_centre_cornell(dir, 0.01, dvec3(-3.0, 2.0, 1.0)), dir / "tiny_x", "x:3");
    fs::create_directories(dir / "axis");
    expect_framed(off_centre_cornell(dir, 2.0, dvec3(0.0, 5.0, 0.0)), dir / "axis", "1,1,0");
}

TEST(Orbit, DefaultIs120FramesOfThreeDegreesAndALoop) {
    const fs::path dir = fresh_dir("orbit_loop");
    const std::string scene = quoted(kSourceDir + "/scenes/cornell_box.gltf");
    const ProcessResult r = run_orbitrace("render " + scene + " --orbit y --frames 0,60,119 --spp 1 --width 16 --height 12 -q --out " +
                                          quoted((dir / "f_####.exr").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const ExrImage f0 = read_exr(dir / "f_0000.exr"), f60 = read_exr(dir / "f_0060.exr");
    const vec3 p0 = std::get<vec3>(*f0.find_attribute("orbitrace:cameraPosition"));
    const vec3 p60 = std::get<vec3>(*f60.find_attribute("orbitrace:cameraPosition"));
    const Bounds b = bounds_of(kSourceDir + "/scenes/cornell_box.gltf");
    // Half-way round: mirrored through the vertical axis of the pivot, same height and distance.
    EXPECT_NEAR(p60.x - b.centre().x, -(p0.x - b.centre().x), 1e-4f);
    EXPECT_NEAR(p60.z - b.centre().z, -(p0.z - b.centre().z), 1e-4f);
    EXPECT_NEAR(p60.y, p0.y, 1e-4f);
    // 20 degrees above the pivot.
    const vec3 d = p0 - b.centre();
    EXPECT_NEAR(std::asin(d.y / glm::length(d)), radians(20.0), 1e-4);
    // Frame 120 would be frame 0: the path has 120 frames.
    const ProcessResult past = run_orbitrace("render " + scene + " --orbit y --frame 120 --spp 1 --width 16 --height 12 -q --out " +
                                             quoted((dir / "g_####.exr").string()));
    EXPECT_EQ(past.exit_code, 2);
    EXPECT_THAT(past.err, ::testing::HasSubstr("0 <= A <= B <= 119"));
}

TEST(Orbit, BadSpecsAreInputErrors) {
    const std::string scene = quoted(kSourceDir + "/scenes/cornell_box.gltf");
    const std::string out = " --out " + quoted((fresh_dir("orbit_bad") / "x.exr").string());
    for (const auto& [flags, message] : std::vector<std::pair<std::string, std::string>>{
             {"--orbit w", "--orbit: unknown axis"},
             {"--orbit y:0", "--orbit: bad degrees per frame"},
             {"--orbit y:abc", "--orbit: bad degrees per frame"},
             {"--orbit 0,0,0", "--orbit: zero-length axis"},
             {"--orbit y --orbit-elevation 95", "--orbit-elevation: out of range"},
             {"--orbit-elevation 10", "--orbit-elevation: given without --orbit"},
             {"--orbit y --path " + quoted(kSourceDir + "/camera_paths/blog_orbit_y.json"), "more than one camera source"},
             {"--camera fixed", "--camera: unknown camera"}}) {
        const ProcessResult r = run_orbitrace("render " + scene + " " + flags + out);
        EXPECT_EQ(r.exit_code, 2) << flags;
        EXPECT_THAT(r.err, ::testing::HasSubstr(message)) << flags;
    }
}

// The blog paths placed on any model (camera_paths/any_model/: "pivot": "bounds_center",
// "distance": "fit"): blog_orbit_y frames a moved, scaled model like --orbit does, and the offset
// pivot of blog_orbit_offset_pivot stays relative to the bounds' centre, scaled with the fit, and
// on one pixel through the orbit.
TEST(Orbit, BlogPathsPlayOnAnyModel) {
    const fs::path dir = fresh_dir("any_model");
    const std::string scene = off_centre_cornell(dir, 3.0, dvec3(-20.0, 7.0, 4.0));
    fs::create_directories(dir / "y");
    const ProcessResult r = run_orbitrace("render " + quoted(scene) + " --path " + quoted(kSourceDir + "/camera_paths/any_model/blog_orbit_y.json") +
                                          " --frames 0-119:30 --spp 1 --width 64 --height 48 -q --out " + quoted((dir / "y" / "f_####.exr").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Bounds b = bounds_of(scene);
    for (int f = 0; f < 120; f += 30) {
        char name[32];
        std::snprintf(name, sizeof name, "f_%04d.exr", f);
        const ExrImage img = read_exr(dir / "y" / name);
        const glm::mat4 ndc = std::get<glm::mat4>(*img.find_attribute("worldToNDC"));
        const vec2 c = project(ndc, b.centre());
        EXPECT_NEAR(c.x, 0.5f, 1e-4f) << name;
        EXPECT_NEAR(c.y, 0.5f, 1e-4f) << name;
        for (int k = 0; k < 8; ++k) {
            const vec3 corner((k & 1) ? b.hi.x : b.lo.x, (k & 2) ? b.hi.y : b.lo.y, (k & 4) ? b.hi.z : b.lo.z);
            const vec2 p = project(ndc, corner);
            EXPECT_TRUE(p.x > 0.0f && p.x < 1.0f && p.y > 0.0f && p.y < 1.0f) << name << " corner " << k;
        }
    }
    // The offset pivot: (-0.5, 0, 0) in the file's units, i.e. centre + (-0.5 s, 0, 0) with s the
    // fit scale (the file's camera starts 3 units out); it stays on one pixel.
    fs::create_directories(dir / "offset");
    ASSERT_EQ(run_orbitrace("render " + quoted(scene) + " --path " + quoted(kSourceDir + "/camera_paths/any_model/blog_orbit_offset_pivot.json") +
                            " --frames 0,40,80 --spp 1 --width 64 --height 48 -q --out " + quoted((dir / "offset" / "f_####.exr").string())).exit_code, 0);
    const double s = fit_distance(b.radius(), radians(40.0), 4.0 / 3.0) / 3.0;
    const vec3 pivot = b.centre() + vec3(float(-0.5 * s), 0.0f, 0.0f);
    const ExrImage f0 = read_exr(dir / "offset" / "f_0000.exr");
    const vec2 p0 = project(std::get<glm::mat4>(*f0.find_attribute("worldToNDC")), pivot);
    EXPECT_NEAR(glm::distance(vec3(std::get<vec3>(*f0.find_attribute("orbitrace:cameraPosition"))), b.centre()), float(3.0 * s), 1e-3f * float(s));
    for (const char* name : {"f_0040.exr", "f_0080.exr"}) {
        const ExrImage img = read_exr(dir / "offset" / name);
        const vec2 p = project(std::get<glm::mat4>(*img.find_attribute("worldToNDC")), pivot);
        EXPECT_NEAR(p.x, p0.x, 1e-4f) << name;
        EXPECT_NEAR(p.y, p0.y, 1e-4f) << name;
    }
    // Read without a scene (orbitrace path), the file's numbers are taken as they stand.
    const ProcessResult csv = run_orbitrace("path " + quoted(kSourceDir + "/camera_paths/any_model/blog_orbit_y.json") + " --frames 0");
    EXPECT_THAT(csv.out, ::testing::HasSubstr("0,0,0,0,3,1,0,0,0"));
}

// --camera auto frames the bounds for a still even when the file has a camera.
TEST(Orbit, CameraAutoIgnoresTheFilesCamera) {
    const fs::path dir = fresh_dir("camera_auto");
    const std::string scene = off_centre_cornell(dir, 1.0, dvec3(10.0, 0.0, 0.0));
    ASSERT_EQ(run_orbitrace("render " + quoted(scene) + " --camera auto --spp 1 --width 32 --height 24 -q --out " +
                            quoted((dir / "auto.exr").string())).exit_code, 0);
    const ExrImage img = read_exr(dir / "auto.exr");
    const Bounds b = bounds_of(scene);
    const vec2 c = project(std::get<glm::mat4>(*img.find_attribute("worldToNDC")), b.centre());
    EXPECT_NEAR(c.x, 0.5f, 1e-4f);
    EXPECT_NEAR(c.y, 0.5f, 1e-4f);
}

}  // namespace
}  // namespace orbitrace::test

namespace orbitrace::test {
namespace {

// --film-transparent: the environment lights the scene but is not seen. Background pixels are
// RGBA 0, object pixels are bit-identical to the opaque render, RGB is premultiplied by A, so
// `oiiotool --over` onto a plate shows the plate behind the model.
TEST(FilmTransparent, BackgroundIsZeroObjectsUnchangedAndItComposites) {
    const fs::path dir = fresh_dir("transparent");
    const std::string common = "render " + quoted(kModels + "/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf") +
                               " --orbit y --frame 10 --env studio --spp 4 --width 48 --height 36 -q --float --out ";
    ASSERT_EQ(run_orbitrace(common + quoted((dir / "opaque_####.exr").string())).exit_code, 0);
    ASSERT_EQ(run_orbitrace(common + quoted((dir / "clear_####.exr").string()) + " --film-transparent").exit_code, 0);
    const ExrImage opaque = read_exr(dir / "opaque_0010.exr"), clear = read_exr(dir / "clear_0010.exr");
    const std::vector<float>& o = opaque.layers[0].pixels;
    const std::vector<float>& c = clear.layers[0].pixels;
    int background = 0, object = 0;
    for (size_t i = 0; i < o.size(); i += 4) {
        EXPECT_EQ(o[i + 3], c[i + 3]);  // the same coverage
        if (c[i + 3] == 0.0f) {
            ++background;
            EXPECT_EQ(c[i], 0.0f);
            EXPECT_EQ(c[i + 1], 0.0f);
            EXPECT_EQ(c[i + 2], 0.0f);
            EXPECT_GT(o[i], 0.1f);  // the opaque render sees the studio there
        } else if (c[i + 3] == 1.0f) {
            ++object;
            for (int k = 0; k < 3; ++k) EXPECT_EQ(c[i + k], o[i + k]) << "pixel " << i / 4;
        } else {
            for (int k = 0; k < 3; ++k) EXPECT_LE(c[i + k], o[i + k] + 1e-6f);  // only the part that hit
        }
    }
    EXPECT_GT(background, 200);
    EXPECT_GT(object, 50);
    // Over a red plate: red where nothing was hit.
    const fs::path plate = dir / "plate.exr", comp = dir / "comp.exr";
    ASSERT_EQ(run_command("oiiotool --pattern constant:color=1,0,0,1 48x36 4 -d float -o " + quoted(plate.string())).exit_code, 0);
    ASSERT_EQ(run_command("oiiotool " + quoted((dir / "clear_0010.exr").string()) + " " + quoted(plate.string()) + " --over -o " +
                          quoted(comp.string())).exit_code, 0);
    const ExrImage over = read_exr(comp);
    for (size_t i = 0; i < c.size(); i += 4)
        if (c[i + 3] == 0.0f) {
            EXPECT_EQ(over.layers[0].pixels[i], 1.0f);
            EXPECT_EQ(over.layers[0].pixels[i + 1], 0.0f);
        }
}

// A scene that nothing lights renders black: say so before rendering.
TEST(Lighting, AnUnlitSceneGetsAWarningThatSaysWhy) {
    const fs::path dir = fresh_dir("unlit");
    const std::string scene = quoted(kModels + "/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf");
    const ProcessResult dark = run_orbitrace("render " + scene + " --spp 1 --width 8 --height 6 -q --out " + quoted((dir / "a.exr").string()));
    ASSERT_EQ(dark.exit_code, 0);
    EXPECT_THAT(dark.err, ::testing::HasSubstr("the scene has no light (no punctual light, no emissive surface) and the environment is black"));
    const ProcessResult lit = run_orbitrace("render " + scene + " --env studio --spp 1 --width 8 --height 6 -q --out " +
                                            quoted((dir / "b.exr").string()));
    EXPECT_THAT(lit.err, ::testing::Not(::testing::HasSubstr("no light")));
    const ProcessResult cornell = run_orbitrace("render " + quoted(kSourceDir + "/scenes/cornell_box.gltf") +
                                                " --spp 1 --width 8 --height 6 -q --out " + quoted((dir / "c.exr").string()));
    EXPECT_THAT(cornell.err, ::testing::Not(::testing::HasSubstr("no light")));
}

}  // namespace
}  // namespace orbitrace::test
