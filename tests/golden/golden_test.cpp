// The golden suite and the test of the test: the shipped references pass (also with another
// seed, so thresholds sit above the noise), while a camera turned by 1 degree or one changed
// material colour fails. Runs the real `orbitrace golden` and checks exit codes and artifacts;
// the manifest parser and the verdict are tested in-process.
#include "camera/camera.h"
#include "core/error.h"
#include "golden/golden.h"
#include "scene/gltf_loader.h"
#include "cli/cli_util.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>
#include <string>

namespace orbitrace {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

const fs::path kSource = ORBITRACE_SOURCE_DIR;
const fs::path kGolden = kSource / "tests" / "golden";

using test::ProcessResult;
using test::quoted;
using test::run_orbitrace;

fs::path fresh_dir(const std::string& name) { return test::fresh_dir("golden_" + name); }

json read_json(const fs::path& file) {
    std::ifstream in(file);
    return json::parse(in);
}

void write_text(const fs::path& file, const std::string& text) {
    std::ofstream out(file);
    out << text;
}

int count_lines_starting(const std::string& text, const std::string& prefix) {
    std::istringstream in(text);
    int n = 0;
    for (std::string line; std::getline(in, line);) n += line.rfind(prefix, 0) == 0;
    return n;
}

// One shipped case, copied into `dir` with absolute file names and its references, after
// `modify` has changed it (and possibly written a modified scene or path beside it).
fs::path make_single_case(const std::string& name, const fs::path& dir, const std::function<void(json&)>& modify) {
    const json shipped = read_json(kGolden / "golden.json");
    json c;
    for (const json& k : shipped["cases"])
        if (k["name"] == name) c = k;
    EXPECT_FALSE(c.is_null()) << name;
    c["scene"] = (kGolden / c["scene"].get<std::string>()).lexically_normal().string();
    if (c.contains("path")) c["path"] = (kGolden / c["path"].get<std::string>()).lexically_normal().string();
    const std::vector<int> frames = c.contains("frames") ? c["frames"].get<std::vector<int>>() : std::vector<int>{0};
    for (int f : frames) {
        const std::string ref = name + "_" + std::to_string(f) + ".exr";
        fs::copy_file(kGolden / ref, dir / ref, fs::copy_options::overwrite_existing);
    }
    modify(c);
    write_text(dir / "golden.json", json{{"cases", json::array({c})}}.dump(2));
    return dir;
}

// ---- Manifest parsing (in-process) ----

GoldenManifest parse(const std::string& text) { return parse_golden_manifest(text, kGolden / "test.json"); }

std::string error_of(const std::string& text) {
    try {
        parse(text);
    } catch (const InputError& e) {
        return e.what();
    }
    return "(no error)";
}

const std::string kCornell = R"("name": "c", "scene": "../../scenes/cornell_box.gltf", "width": 8, "height": 6, "spp": 1, "metric": "rmse", "threshold": 0.1)";
const std::string kFile = (kGolden / "test.json").string();

TEST(GoldenManifest, ShippedManifestCoversTheBlogPathsCornellAndAModel) {
    const GoldenManifest m = load_golden_manifest(kGolden);
    ASSERT_EQ(m.cases.size(), 8u);
    size_t frames = 0;
    for (const GoldenCase& c : m.cases) {
        frames += c.frames.size();
        EXPECT_EQ(c.width, 96) << c.name;
        EXPECT_EQ(c.height, 72) << c.name;
        EXPECT_EQ(c.spp, 64) << c.name;
        // Every threshold is the stated margin over the measured noise (rounded up to 2 digits).
        ASSERT_TRUE(c.noise) << c.name;
        const double noise = *std::max_element(c.noise->value.begin(), c.noise->value.end());
        EXPECT_GE(c.thresholds.threshold, c.noise->margin * noise * 0.9999) << c.name;
        EXPECT_LE(c.thresholds.threshold, c.noise->margin * noise * 1.1) << c.name;
        EXPECT_EQ(c.noise->margin, 2.0) << c.name;
        for (int f : c.frames) EXPECT_TRUE(fs::is_regular_file(golden_reference(m.dir, c, f))) << golden_stem(c, f);
    }
    EXPECT_EQ(frames, 6u * 3u + 2u);
    EXPECT_TRUE(fs::is_regular_file(kGolden / "models" / "TextureTransformTest" / "LICENSE.md"));
    uintmax_t bytes = 0;
    for (const auto& e : fs::directory_iterator(kGolden))
        if (e.path().extension() == ".exr") bytes += e.file_size();
    EXPECT_LT(bytes, 1'000'000u) << "references should stay small (half, zip, 96x72)";
}

TEST(GoldenManifest, ResolvesFilesAgainstTheManifestFolder) {
    const GoldenManifest m = parse("{\"cases\": [{" + kCornell + ", \"env\": [1, 0.5, 0]}]}");
    ASSERT_EQ(m.cases.size(), 1u);
    EXPECT_EQ(m.cases[0].scene, (kSource / "scenes" / "cornell_box.gltf").lexically_normal());
    EXPECT_EQ(m.cases[0].frames, std::vector<int>{0});
    EXPECT_EQ(m.cases[0].env, "1,0.5,0");
    EXPECT_EQ(m.cases[0].thresholds.fail_percent, 100.0);
}

TEST(GoldenManifest, CameraRotationIsXyzwAsEverywhereAndTheOldWxyzKeyWarns) {
    // A 90-degree turn about +Y: (x, y, z, w) = (0, s, 0, s).
    const double s = std::sqrt(0.5);
    const std::string pos = ", \"camera_pos\": [0, 1, 3]";
    const GoldenManifest now = parse("{\"cases\": [{" + kCornell + pos + ", \"camera_rotation\": [0, 0.70710678, 0, 0.70710678]}]}");
    ASSERT_TRUE(now.cases[0].camera_quat);
    EXPECT_NEAR(now.cases[0].camera_quat->w, s, 1e-12);
    EXPECT_NEAR(now.cases[0].camera_quat->y, s, 1e-12);
    EXPECT_TRUE(now.warnings.empty());
    const GoldenManifest old = parse("{\"cases\": [{" + kCornell + pos + ", \"camera_quat_wxyz\": [0.70710678, 0, 0.70710678, 0]}]}");
    ASSERT_TRUE(old.cases[0].camera_quat);
    EXPECT_NEAR(glm::dot(*old.cases[0].camera_quat, *now.cases[0].camera_quat), 1.0, 1e-12);
    ASSERT_EQ(old.warnings.size(), 1u);
    EXPECT_THAT(old.warnings[0], HasSubstr(kFile + ":/cases/0/camera_quat_wxyz: \"camera_quat_wxyz\" [w, x, y, z] is deprecated; "
                                           "write \"camera_rotation\": [0, 0.70710678, 0, 0.70710678]"));
    EXPECT_THAT(error_of("{\"cases\": [{" + kCornell + pos + ", \"camera_rotation\": [0, 0, 0, 1], \"camera_quat_wxyz\": [1, 0, 0, 0]}]}"),
                HasSubstr(kFile + ":/cases/0/camera_quat_wxyz: given together with \"camera_rotation\""));
    EXPECT_THAT(error_of("{\"cases\": [{" + kCornell + pos + ", \"camera_rotation\": [1, 0, 0, 1]}]}"),
                HasSubstr(kFile + ":/cases/0/camera_rotation: quaternion is not unit length; expected a norm within 0.001 of 1, found norm 1.41421"));
}

TEST(GoldenManifest, UnknownKeysAreErrorsNamingTheJsonPointer) {
    EXPECT_THAT(error_of("{\"cases\": [{" + kCornell + ", \"treshold\": 1}]}"),
                HasSubstr(kFile + ":/cases/0/treshold: unknown key; expected one of name, description, scene"));
    EXPECT_EQ(error_of("{\"cases\": [{" + kCornell + "}], \"extra\": 1}"),
              kFile + ":/extra: unknown key; expected one of description, cases, found \"extra\"");
    EXPECT_THAT(error_of("{\"cases\": [{" + kCornell + ", \"noise\": {\"seeds\": [1, 2], \"margin\": 1.5, \"value\": [0.1], \"x\": 0}}]}"),
                HasSubstr(kFile + ":/cases/0/noise/x: unknown key"));
}

TEST(GoldenManifest, DeepNestingIsRefusedBeforeParsing) {
    // make_nested_json.py golden 100000 (issue 21): a SIGSEGV in `golden check|update`.
    const size_t depth = 100000;
    EXPECT_EQ(error_of("{\"cases\": [{\"name\": \"x\", \"scene\": " + std::string(depth, '[') + std::string(depth, ']') + "}]}"),
              kFile + ":1:544: JSON nested deeper than 512 levels; expected at most 512 nested arrays and objects, "
                      "found more at byte 543");
}

TEST(GoldenManifest, BadValuesNameTheirPointer) {
    EXPECT_EQ(error_of("{\"cases\": [{\"name\": \"c\"}]}"),
              kFile + ":/cases/0: missing key \"scene\"; expected a glTF file relative to the manifest");
    EXPECT_EQ(error_of("{\"cases\": [{" + std::string(kCornell).replace(kCornell.find("\"rmse\""), 6, "\"psnr\"") + "}]}"),
              kFile + ":/cases/0/metric: unknown metric; expected one of rmse, relmse, mae, max, found \"psnr\"");
    EXPECT_EQ(error_of("{\"cases\": [{" + kCornell + ", \"frames\": [0, 3]}]}"),
              kFile + ":/cases/0/frames: frames without a camera path; expected \"path\" to take the frames from, or no \"frames\", found [0,3]");
    EXPECT_EQ(error_of("{\"cases\": [{" + kCornell + ", \"pixel_threshold\": 0.2}]}"),
              kFile + ":/cases/0: \"pixel_threshold\" given alone; expected pixel_threshold and fail_percent together");
    EXPECT_EQ(error_of("{\"cases\": [{" + kCornell + "}, {" + kCornell + "}]}"),
              kFile + ":/cases/1/name: duplicate case name; expected a name used by one case only, found \"c\"");
    EXPECT_THAT(error_of("{\"cases\": [{" + std::string(kCornell).replace(kCornell.find("cornell_box"), 11, "missing") + "}]}"),
                HasSubstr(kFile + ":/cases/0/scene: file not found"));
    EXPECT_THAT(error_of("{\"cases\": [{" + kCornell + ", \"camera_pos\": [0, 0, 1], \"camera_quat_wxyz\": [1, 1, 0, 0]}]}"),
                HasSubstr(kFile + ":/cases/0/camera_quat_wxyz: quaternion is not unit length"));
    EXPECT_THAT(error_of("{\"cases\": [{" + std::string(kCornell).replace(kCornell.find("\"c\""), 3, "\"a/b\"") + "}]}"),
                HasSubstr(kFile + ":/cases/0/name: invalid case name"));
}

// ---- The verdict (in-process) ----

Image flat(float v) {
    Image img;
    img.width = 10;
    img.height = 10;
    img.channels = 3;
    img.pixels.assign(300, v);
    return img;
}

TEST(GoldenVerdict, MetricThresholdAndOutlierShare) {
    GoldenThresholds t;
    t.threshold = 0.05;
    t.pixel_threshold = 0.2;
    t.fail_percent = 1.0;
    EXPECT_TRUE(judge_golden_frame(flat(0.5f), flat(0.5f), t).pass);
    const GoldenVerdict off = judge_golden_frame(flat(0.6f), flat(0.5f), t);
    EXPECT_FALSE(off.pass);
    EXPECT_THAT(off.failure, HasSubstr("rmse 0.1 > threshold 0.05"));
    Image spots = flat(0.5f);
    spots.pixels[0] = spots.pixels[3] = 1.0f;  // 2 of 100 pixels off by 0.5: rmse 0.041, 2% outliers
    const GoldenVerdict local = judge_golden_frame(spots, flat(0.5f), t);
    EXPECT_FALSE(local.pass);
    EXPECT_THAT(local.failure, HasSubstr("2% of pixels differ by more than 0.2 (allowed 1%)"));
}

// ---- The command ----

TEST(GoldenCommand, MissingManifestIsAnInputError) {
    const fs::path dir = fresh_dir("no_manifest");
    const ProcessResult r = run_orbitrace("golden check " + quoted(dir.string()));
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr((dir / "golden.json").string() + ": golden manifest not found"));
}

TEST(GoldenCommand, MissingReferenceSaysRunUpdate) {
    const fs::path dir = fresh_dir("no_reference");
    make_single_case("cornell_box", dir, [](json&) {});
    fs::remove(dir / "cornell_box_0.exr");
    const ProcessResult r = run_orbitrace("golden check " + quoted(dir.string()));
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr((dir / "cornell_box_0.exr").string() + ": reference image missing"));
    EXPECT_THAT(r.err, HasSubstr("run `orbitrace golden update"));
}

TEST(GoldenCommand, UnknownCaseIsAnInputError) {
    const ProcessResult r = run_orbitrace("golden check " + quoted(kGolden.string()) + " --case nope");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr("--case nope: no such case"));
}

TEST(GoldenCommand, UpdateWritesReferencesThatThenPass) {
    const fs::path dir = fresh_dir("update");
    make_single_case("texture_transform", dir, [](json&) {});
    fs::remove(dir / "texture_transform_0.exr");
    const ProcessResult u = run_orbitrace("golden update " + quoted(dir.string()) + " -q");
    ASSERT_EQ(u.exit_code, 0) << u.err;
    EXPECT_THAT(u.out, HasSubstr("texture_transform_0.exr (new)"));
    const ExrImage ref = read_exr(dir / "texture_transform_0.exr");
    EXPECT_EQ(ref.width, 96);
    const ProcessResult c = run_orbitrace("golden check " + quoted(dir.string()));
    EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
}

// ---- The suite, and the test of the test ----

TEST(GoldenSuite, ShippedReferencesPass) {
    const fs::path out = fresh_dir("suite");
    const ProcessResult r = run_orbitrace("golden check " + quoted(kGolden.string()) + " --out-dir " + quoted(out.string()));
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_EQ(count_lines_starting(r.out, "PASS "), 20) << r.out;
    EXPECT_FALSE(fs::exists(out / "blog_spin_y_0.actual.exr"));
}

// The thresholds sit above the seed-to-seed noise: a render with another seed still passes.
TEST(GoldenSuite, AnotherSeedPasses) {
    const fs::path out = fresh_dir("seed");
    const ProcessResult r =
        run_orbitrace("golden check " + quoted(kGolden.string()) + " --seed 4242 --out-dir " + quoted(out.string()));
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_EQ(count_lines_starting(r.out, "PASS "), 20) << r.out;
}

CameraPose path_start_pose(const json& path_file) {
    const json& cam = path_file["camera"];
    const auto p = cam["position"].get<std::array<double, 3>>();
    const auto t = cam["look_at"].get<std::array<double, 3>>();
    const auto u = cam["up"].get<std::array<double, 3>>();
    const dvec3 eye(p[0], p[1], p[2]);
    return {eye, look_at(eye, dvec3(t[0], t[1], t[2]), dvec3(u[0], u[1], u[2]))};
}

// The blog paths are orbits and world spins applied to the start pose, so turning the start
// pose by 1 degree turns the camera by 1 degree at every frame.
struct OneDegree {
    std::string name;
    dvec3 axis;  // camera-local rotation axis: X pitches, Y yaws
};

void PrintTo(const OneDegree& p, std::ostream* os) { *os << p.name; }

class CameraOffByOneDegree : public ::testing::TestWithParam<OneDegree> {};

TEST_P(CameraOffByOneDegree, EveryFrameFails) {
    const OneDegree& p = GetParam();
    const fs::path dir = fresh_dir("one_degree_" + p.name);
    int frames = 0;
    make_single_case(p.name, dir, [&](json& c) {
        json path = read_json(c["path"].get<std::string>());
        CameraPose pose = path_start_pose(path);
        pose = rotate_on_self(pose, p.axis, radians(1.0), SpinFrame::local);
        const auto xyzw = xyzw_from_quat(pose.orientation);
        path["camera"] = {{"position", {pose.position.x, pose.position.y, pose.position.z}},
                          {"orientation_xyzw", {xyzw[0], xyzw[1], xyzw[2], xyzw[3]}},
                          {"yfov_deg", path["camera"]["yfov_deg"]}};
        write_text(dir / "turned_path.json", path.dump(2));
        c["path"] = (dir / "turned_path.json").string();
        frames = int(c["frames"].size());
    });
    const ProcessResult r = run_orbitrace("golden check " + quoted(dir.string()));
    EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
    EXPECT_EQ(count_lines_starting(r.out, "FAIL "), frames) << r.out;
}

INSTANTIATE_TEST_SUITE_P(BlogPaths, CameraOffByOneDegree,
                         ::testing::Values(OneDegree{"blog_spin_y", {0, 1, 0}}, OneDegree{"blog_orbit_x", {1, 0, 0}},
                                           OneDegree{"blog_orbit_y", {0, 1, 0}}, OneDegree{"blog_orbit_z", {1, 0, 0}},
                                           OneDegree{"blog_orbit_xy", {0, 1, 0}},
                                           OneDegree{"blog_orbit_offset_pivot", {1, 0, 0}}),
                         [](const auto& param_info) { return param_info.param.name; });

// The Cornell box uses its glTF camera; the same camera given as a fixed pose passes, turned by
// 1 degree (yaw) it fails and leaves the four artifacts behind.
TEST(CameraOffByOneDegree, CornellBoxFailsAndWritesArtifacts) {
    const Scene scene = load_gltf(kSource / "scenes" / "cornell_box.gltf");
    ASSERT_FALSE(scene.cameras.empty());
    for (double deg : {0.0, 1.0}) {
        const fs::path dir = fresh_dir("cornell_turned_" + std::to_string(int(deg)));
        const fs::path out = dir / "artifacts";
        make_single_case("cornell_box", dir, [&](json& c) {
            const CameraPose pose = rotate_on_self(scene.cameras.front().pose, dvec3(0, 1, 0), radians(deg), SpinFrame::local);
            c["camera_pos"] = {pose.position.x, pose.position.y, pose.position.z};
            c["camera_rotation"] = {pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w};
            c["yfov_deg"] = scene.cameras.front().yfov_rad * 180.0 / 3.14159265358979323846;
        });
        const ProcessResult r = run_orbitrace("golden check " + quoted(dir.string()) + " --out-dir " + quoted(out.string()));
        if (deg == 0.0) {
            EXPECT_EQ(r.exit_code, 0) << "control: the unturned fixed camera must pass\n" << r.out << r.err;
            continue;
        }
        EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
        for (const char* suffix : {".actual.exr", ".expected.png", ".actual.png", ".diff.png"}) {
            const fs::path file = out / (std::string("cornell_box_0") + suffix);
            EXPECT_TRUE(fs::is_regular_file(file)) << file;
            EXPECT_THAT(r.out, HasSubstr("wrote " + file.string()));
        }
        EXPECT_EQ(read_image(out / "cornell_box_0.diff.png").width, 96);
        EXPECT_EQ(read_exr(out / "cornell_box_0.actual.exr").width, 96);
    }
}

// One material's base colour changed by a modest amount, in a copy of the scene.
struct ColourChange {
    std::string case_name;
    std::string scene;     // under scenes/
    std::string material;  // glTF material name
    std::array<double, 3> colour;
};

void PrintTo(const ColourChange& p, std::ostream* os) { *os << p.case_name << " " << p.material; }

class MaterialColourChange : public ::testing::TestWithParam<ColourChange> {};

TEST_P(MaterialColourChange, Fails) {
    const ColourChange& p = GetParam();
    const fs::path dir = fresh_dir("colour_" + p.case_name);
    int frames = 0;
    make_single_case(p.case_name, dir, [&](json& c) {
        json gltf = read_json(kSource / "scenes" / p.scene);
        bool found = false;
        for (json& m : gltf["materials"])
            if (m["name"] == p.material) {
                m["pbrMetallicRoughness"]["baseColorFactor"] = {p.colour[0], p.colour[1], p.colour[2], 1.0};
                found = true;
            }
        ASSERT_TRUE(found) << p.material;
        write_text(dir / p.scene, gltf.dump());
        c["scene"] = (dir / p.scene).string();
        frames = c.contains("frames") ? int(c["frames"].size()) : 1;
    });
    const ProcessResult r = run_orbitrace("golden check " + quoted(dir.string()));
    EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
    EXPECT_EQ(count_lines_starting(r.out, "FAIL "), frames) << r.out;
    EXPECT_TRUE(fs::is_regular_file(dir / "failures" / (p.case_name + "_0.diff.png")));
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, MaterialColourChange,
    ::testing::Values(
        // The red wall [0.63, 0.065, 0.05] turned orange-red.
        ColourChange{"cornell_box", "cornell_box.gltf", "red", {0.63, 0.2, 0.05}},
        // The light checker squares [0.6, 0.6, 0.6], on the ground in all three frames, a little green.
        ColourChange{"blog_orbit_y", "blog_scene.gltf", "ground_light", {0.6, 0.5, 0.6}}),
    [](const auto& param_info) { return param_info.param.case_name; });

}  // namespace
}  // namespace orbitrace
