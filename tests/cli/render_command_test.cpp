// `orbitrace render` end to end: sequences, shards, resume after SIGKILL, SIGINT, EXR metadata
// and AOV layers, and input errors.
#include "cli_util.h"
#include "core/math.h"
#include "imageio/exr.h"

#include <ImfChannelList.h>
#include <nlohmann/json.hpp>
#include <ImfChromaticitiesAttribute.h>
#include <ImfFloatVectorAttribute.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfRationalAttribute.h>
#include <ImfStringAttribute.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <thread>

namespace orbitrace::test {
namespace {

namespace fs = std::filesystem;

const std::string kBlog = quoted(kSourceDir + "/scenes/blog_scene.gltf");
const std::string kOrbitY = quoted(kSourceDir + "/camera_paths/blog_orbit_y.json");

std::vector<std::string> files_in(const fs::path& dir) {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
}

// Same pixels and same header, except what records when and how it was made: the wall-clock
// render time, the capture date and the command line.
void expect_same_frame(const fs::path& a, const fs::path& b) {
    const ExrImage x = read_exr(a), y = read_exr(b);
    ASSERT_EQ(x.width, y.width);
    ASSERT_EQ(x.layers.size(), y.layers.size());
    for (size_t i = 0; i < x.layers.size(); ++i) {
        EXPECT_EQ(x.layers[i].channels, y.layers[i].channels);
        EXPECT_EQ(x.layers[i].pixels, y.layers[i].pixels) << a << " vs " << b << " layer " << x.layers[i].name;
    }
    for (const auto& [name, value] : x.attributes) {
        if (name == "orbitrace:renderSeconds" || name == "capDate" || name == "orbitrace:commandLine") continue;
        const ExrAttributeValue* other = y.find_attribute(name);
        ASSERT_NE(other, nullptr) << name;
        EXPECT_TRUE(*other == value) << name;
    }
}

TEST(RenderCommand, SequenceNamesAndFrameRanges) {
    const fs::path dir = fresh_dir("seq");
    const ProcessResult r = run_orbitrace("render " + kBlog + " --path " + kOrbitY + " --frames 2-8:3 --spp 1 --width 16 --height 12 --out " +
                                          quoted((dir / "frame_####.exr").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(files_in(dir), (std::vector<std::string>{"frame_0002.exr", "frame_0005.exr", "frame_0008.exr"}));
    const ProcessResult printf_style = run_orbitrace("render " + kBlog + " --path " + kOrbitY + " --frame 7 --spp 1 --width 16 --height 12 --out " +
                                                     quoted((dir / "f%03d.exr").string()));
    ASSERT_EQ(printf_style.exit_code, 0) << printf_style.err;
    EXPECT_TRUE(fs::exists(dir / "f007.exr"));
    EXPECT_EQ(std::get<int>(*read_exr(dir / "f007.exr").find_attribute("orbitrace:frame")), 7);
}

// --noise-threshold (issue 17): an spp layer and orbitrace:sppMean, a fingerprint that tells it
// from a uniform render, --dry-run that names what is in the way, and the flags' checks.
TEST(RenderCommand, AdaptiveSamplingWritesItsSamplesAndIsInTheFingerprint) {
    const fs::path dir = fresh_dir("adaptive");
    const std::string base = "render " + kBlog + " --spp 32 --width 32 --height 24 --quiet --out " + quoted((dir / "a.exr").string());
    const ProcessResult r = run_orbitrace(base + " --noise-threshold 0.02");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const ExrImage img = read_exr(dir / "a.exr");
    const ExrLayer* spp = img.find_layer("spp");
    ASSERT_TRUE(spp);
    const double mean = std::get<double>(*img.find_attribute("orbitrace:sppMean"));
    EXPECT_GT(mean, 0.0);
    EXPECT_LT(mean, 32.0);  // the black sky stops at the first pass
    const ProcessResult uniform = run_orbitrace(base + " --resume=strict --dry-run");
    EXPECT_EQ(uniform.exit_code, 2) << uniform.out;  // a uniform render's fingerprint differs
    EXPECT_NE(uniform.out.find("in the way"), std::string::npos) << uniform.out;
    EXPECT_EQ(run_orbitrace(base + " --noise-threshold 0.02 --resume --dry-run").out.find("keep (complete)") != std::string::npos, true);
    const ProcessResult bad = run_orbitrace(base + " --overwrite --min-spp 8");
    EXPECT_EQ(bad.exit_code, 2);
    EXPECT_NE(bad.err.find("--min-spp: given without --noise-threshold"), std::string::npos) << bad.err;
    const ProcessResult too_many = run_orbitrace(base + " --overwrite --noise-threshold 0.01 --min-spp 64");
    EXPECT_EQ(too_many.exit_code, 2);
    EXPECT_NE(too_many.err.find("--min-spp"), std::string::npos) << too_many.err;
}

TEST(RenderCommand, TwoShardsGiveTheSameFilesAsOneRun) {
    const fs::path one = fresh_dir("shard_one"), two = fresh_dir("shard_two");
    const std::string common = "render " + kBlog + " --path " + kOrbitY + " --frames 0-5 --spp 2 --width 24 --height 18 --quiet --out ";
    ASSERT_EQ(run_orbitrace(common + quoted((one / "f_####.exr").string())).exit_code, 0);
    ASSERT_EQ(run_orbitrace(common + quoted((two / "f_####.exr").string()) + " --shard 0/2").exit_code, 0);
    EXPECT_EQ(files_in(two), (std::vector<std::string>{"f_0000.exr", "f_0002.exr", "f_0004.exr"}));
    ASSERT_EQ(run_orbitrace(common + quoted((two / "f_####.exr").string()) + " --shard 1/2").exit_code, 0);
    ASSERT_EQ(files_in(one), files_in(two));
    for (const std::string& f : files_in(one)) expect_same_frame(one / f, two / f);
}

// Starts a render in the background and returns its pid.
pid_t spawn_render(const std::string& args) {
    const pid_t pid = ::fork();
    if (pid == 0) {
        ::setpgid(0, 0);
        const std::string cmd = "exec " + quoted(ORBITRACE_BINARY) + " " + args + " >/dev/null 2>&1";
        ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        ::_exit(127);
    }
    return pid;
}

bool wait_for_file(const fs::path& f, double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
        if (fs::exists(f)) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
}

TEST(RenderCommand, ResumeAfterSigkillCompletesIdentically) {
    const fs::path ref = fresh_dir("kill_ref"), run = fresh_dir("kill_run");
    const std::string common = "render " + kBlog + " --path " + kOrbitY + " --frames 0-3 --spp 24 --width 64 --height 48 --quiet --out ";
    ASSERT_EQ(run_orbitrace(common + quoted((ref / "f_####.exr").string())).exit_code, 0);

    const pid_t pid = spawn_render(common + quoted((run / "f_####.exr").string()));
    ASSERT_TRUE(wait_for_file(run / "f_0001.exr", 60.0));
    ::kill(pid, SIGKILL);  // mid-frame 2 (or later): no chance to clean up
    int status = 0;
    ::waitpid(pid, &status, 0);
    for (const std::string& f : files_in(run))
        if (f.rfind("f_", 0) == 0) {
            EXPECT_NO_THROW(read_exr(run / f)) << "a frame under its final name is not complete: " << f;
        }

    const ProcessResult resumed = run_orbitrace(common + quoted((run / "f_####.exr").string()) + " --resume");
    ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
    for (int f = 0; f < 4; ++f) {
        const std::string name = "f_000" + std::to_string(f) + ".exr";
        expect_same_frame(ref / name, run / name);
    }
    for (const std::string& f : files_in(run)) EXPECT_EQ(f.find(".tmp"), std::string::npos) << "stale temp file " << f;
}

// An over-eager scheduler starts the same task twice: both processes render the same frames into
// the same folder at once. Neither may corrupt the other's frames or delete its temporary files:
// both succeed, every frame equals a single run's, and no temporary file is left.
TEST(RenderCommand, TwoProcessesRenderingIntoOneFolderDoNotHarmEachOther) {
    const fs::path ref = fresh_dir("twice_ref"), run = fresh_dir("twice");
    const std::string common = "render " + kBlog + " --path " + kOrbitY + " --frames 0-11 --spp 4 --width 32 --height 24 -q --threads 1 --out ";
    ASSERT_EQ(run_orbitrace(common + quoted((ref / "f_####.exr").string())).exit_code, 0);
    ProcessResult a, b;
    std::thread first([&] { a = run_orbitrace(common + quoted((run / "f_####.exr").string()) + " --resume"); });
    std::thread second([&] { b = run_orbitrace(common + quoted((run / "f_####.exr").string()) + " --resume"); });
    first.join();
    second.join();
    EXPECT_EQ(a.exit_code, 0) << a.err;
    EXPECT_EQ(b.exit_code, 0) << b.err;
    const std::vector<std::string> names = files_in(run);
    EXPECT_EQ(names.size(), 12u);
    for (const std::string& name : names) {
        EXPECT_EQ(name.find(".tmp"), std::string::npos) << "temp file left: " << name;
        expect_same_frame(ref / name, run / name);
    }
}

TEST(RenderCommand, ResumeRemovesTempFilesOfDeadWriters) {
    const fs::path dir = fresh_dir("stale");
    std::ofstream(dir / ".f_0000.exr.tmp-999999999-0") << "half a frame";
    const ProcessResult r = run_orbitrace("render " + kBlog + " --path " + kOrbitY + " --frames 0-0 --spp 1 --width 8 --height 6 -q --resume --out " +
                                          quoted((dir / "f_####.exr").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(files_in(dir), (std::vector<std::string>{"f_0000.exr"}));
}

TEST(RenderCommand, SigintStopsCleanlyWithExitCode130) {
    const fs::path dir = fresh_dir("sigint");
    const pid_t pid = spawn_render("render " + kBlog + " --path " + kOrbitY + " --frames 0-40 --spp 32 --width 96 --height 72 --out " +
                                   quoted((dir / "f_####.exr").string()));
    ASSERT_TRUE(wait_for_file(dir / "f_0000.exr", 60.0));
    ::kill(pid, SIGINT);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 130);
    for (const std::string& f : files_in(dir)) {
        EXPECT_EQ(f.find(".tmp"), std::string::npos) << "partial file left: " << f;
        EXPECT_NO_THROW(read_exr(dir / f));
    }
}

TEST(RenderCommand, SigintMessageNamesTheLastFinishedFrame) {
    const fs::path dir = fresh_dir("sigint_msg");
    const fs::path log = dir / "log.txt";
    const pid_t pid = ::fork();
    if (pid == 0) {
        const std::string cmd = "exec " + quoted(ORBITRACE_BINARY) + " render " + kBlog + " --path " + kOrbitY +
                                " --frames 0-40 --spp 32 --width 96 --height 72 --out " + quoted((dir / "f_####.exr").string()) +
                                " 2>" + quoted(log.string());
        ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        ::_exit(127);
    }
    ASSERT_TRUE(wait_for_file(dir / "f_0000.exr", 60.0));
    ::kill(pid, SIGTERM);
    int status = 0;
    ::waitpid(pid, &status, 0);
    EXPECT_EQ(WEXITSTATUS(status), 130);
    std::ifstream in(log);
    std::stringstream ss;
    ss << in.rdbuf();
    EXPECT_THAT(ss.str(), ::testing::HasSubstr("interrupted by SIGTERM during frame"));
    EXPECT_THAT(ss.str(), ::testing::HasSubstr("last finished frame: "));
}

TEST(RenderCommand, WorldToNdcProjectsTheSeenPointOntoItsPixel) {
    const fs::path dir = fresh_dir("ndc");
    const fs::path f = dir / "f.exr";
    ASSERT_EQ(run_orbitrace("render " + kBlog + " --path " + kOrbitY + " --frame 10 --spp 4 --width 40 --height 30 --float --aov position,depth --out " +
                            quoted(f.string())).exit_code, 0);
    const ExrImage img = read_exr(f);
    const ExrLayer* pos = img.find_layer("position");
    const ExrLayer* depth = img.find_layer("depth");
    ASSERT_NE(pos, nullptr);
    ASSERT_NE(depth, nullptr);
    EXPECT_EQ(pos->channels, (std::vector<std::string>{"X", "Y", "Z"}));
    const mat4 ndc = std::get<glm::mat4>(*img.find_attribute("worldToNDC"));
    const mat4 cam = std::get<glm::mat4>(*img.find_attribute("worldToCamera"));
    int checked = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const size_t i = size_t(y) * img.width + x;
            if (!std::isfinite(depth->pixels[i])) continue;  // background
            const vec3 p(pos->pixels[3 * i], pos->pixels[3 * i + 1], pos->pixels[3 * i + 2]);
            const vec4 h = ndc * vec4(p, 1.0f);
            const float px = h.x / h.w * img.width, py = h.y / h.w * img.height;
            // The position AOV is the mean over the pixel's samples, so near edges it may sit
            // between two surfaces; inside surfaces it is within the pixel.
            if (std::abs(px - (x + 0.5f)) < 0.75f && std::abs(py - (y + 0.5f)) < 0.75f) ++checked;
            // OpenEXR camera space looks down +Z: depth is the camera-space z of the point.
            EXPECT_NEAR((cam * vec4(p, 1.0f)).z, depth->pixels[i], 1e-3f * depth->pixels[i]);
        }
    EXPECT_GT(checked, 0.9 * img.width * img.height * 0.5);
}

TEST(RenderCommand, AovLayersAreReadableWithTheirChannelNames) {
    const fs::path f = fresh_dir("aov") / "a.exr";
    ASSERT_EQ(run_orbitrace("render " + quoted(kSourceDir + "/scenes/cornell_box.gltf") + " --spp 2 --width 16 --height 16 --aov albedo,normal,depth --out " +
                            quoted(f.string())).exit_code, 0);
    const ExrImage img = read_exr(f);
    ASSERT_NE(img.find_layer("albedo"), nullptr);
    EXPECT_EQ(img.find_layer("albedo")->channels, (std::vector<std::string>{"R", "G", "B"}));
    EXPECT_EQ(img.find_layer("normal")->channels, (std::vector<std::string>{"X", "Y", "Z"}));
    EXPECT_EQ(img.find_layer("depth")->channels, (std::vector<std::string>{"Z"}));
    EXPECT_EQ(img.find_layer("position"), nullptr);
}

TEST(RenderCommand, ExistingFramesAreNeverOverwrittenWithoutBeingAsked) {
    const fs::path f = fresh_dir("exists") / "a.exr";
    const std::string cmd = "render " + quoted(kSourceDir + "/scenes/cornell_box.gltf") + " --spp 1 --width 8 --height 8 -q --out " + quoted(f.string());
    ASSERT_EQ(run_orbitrace(cmd).exit_code, 0);
    const ProcessResult again = run_orbitrace(cmd);
    EXPECT_EQ(again.exit_code, 2);
    EXPECT_THAT(again.err, ::testing::HasSubstr("frame already exists; expected --resume to skip finished frames or --overwrite"));
    EXPECT_EQ(run_orbitrace(cmd + " --overwrite").exit_code, 0);
    EXPECT_EQ(run_orbitrace(cmd + " --resume").exit_code, 0);
}

TEST(RenderCommand, CorruptFrameIsRerenderedOnResumeWithAWarning) {
    const fs::path dir = fresh_dir("corrupt");
    const std::string cmd = "render " + kBlog + " --path " + kOrbitY + " --frames 0-1 --spp 1 --width 8 --height 6 --out " +
                            quoted((dir / "f_####.exr").string());
    ASSERT_EQ(run_orbitrace(cmd + " -q").exit_code, 0);
    std::ofstream(dir / "f_0001.exr", std::ios::trunc) << "not an exr";
    const ProcessResult r = run_orbitrace(cmd + " --resume");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.err, ::testing::HasSubstr("f_0001.exr: it cannot be read"));
    EXPECT_THAT(r.err, ::testing::HasSubstr("re-rendering it"));
    EXPECT_NO_THROW(read_exr(dir / "f_0001.exr"));
}

// --resume keeps a frame only if its header's fingerprint is this render's: frames of another
// scene, seed, resolution or camera path are re-rendered with a warning naming what changed, or
// refused before any work under --resume=strict.
TEST(RenderCommand, ResumeOverFramesOfAnotherRenderReRendersThem) {
    const fs::path dir = fresh_dir("stale_render");
    const std::string out = " --out " + quoted((dir / "f_####.exr").string());
    const std::string base = " --path " + kOrbitY + " --frames 0-2 --spp 1 --width 8 --height 6";
    ASSERT_EQ(run_orbitrace("render " + kBlog + base + out + " -q").exit_code, 0);
    const ExrImage blog1 = read_exr(dir / "f_0001.exr");

    // The same render: everything kept.
    ProcessResult same = run_orbitrace("render " + kBlog + base + out + " --resume");
    ASSERT_EQ(same.exit_code, 0) << same.err;
    EXPECT_THAT(same.err, ::testing::HasSubstr("3 of 3 frames already complete"));

    // Another scene and another seed: strict refuses and leaves every frame as it was.
    const std::string cornell = quoted(kSourceDir + "/scenes/cornell_box.gltf");
    const ProcessResult strict = run_orbitrace("render " + cornell + base + " --seed 7" + out + " --resume=strict");
    EXPECT_EQ(strict.exit_code, 2) << strict.err;
    EXPECT_THAT(strict.err, ::testing::HasSubstr("--resume=strict: not a frame of this render"));
    EXPECT_THAT(strict.err, ::testing::HasSubstr("the scene's content, seed 0 -> 7"));
    EXPECT_EQ(read_exr(dir / "f_0001.exr").layers[0].pixels, blog1.layers[0].pixels);

    // Plain --resume re-renders them, naming what changed, and they then equal a fresh render.
    const ProcessResult other = run_orbitrace("render " + cornell + base + " --seed 7" + out + " --resume");
    ASSERT_EQ(other.exit_code, 0) << other.err;
    EXPECT_THAT(other.err, ::testing::HasSubstr("f_0001.exr: it was rendered with other inputs: the scene's content, seed 0 -> 7; re-rendering it"));
    EXPECT_THAT(other.err, ::testing::Not(::testing::HasSubstr("already complete")));
    const fs::path fresh = fresh_dir("stale_fresh");
    ASSERT_EQ(run_orbitrace("render " + cornell + base + " --seed 7 -q --out " + quoted((fresh / "f_####.exr").string())).exit_code, 0);
    EXPECT_EQ(read_exr(dir / "f_0001.exr").layers[0].pixels, read_exr(fresh / "f_0001.exr").layers[0].pixels);

    // Another resolution, another spp and another camera path are named too.
    const ProcessResult res = run_orbitrace("render " + cornell + " --path " + quoted(kSourceDir + "/camera_paths/blog_orbit_x.json") +
                                            " --frames 0-2 --spp 2 --width 10 --height 6 --seed 7" + out + " --resume=strict");
    EXPECT_EQ(res.exit_code, 2);
    EXPECT_THAT(res.err, ::testing::HasSubstr("the camera path's content, width 8 -> 10, spp 1 -> 2"));
}

// --texture-filter exact changes the pixels of textured scenes (bounce rays read level 0), so it
// is in the settings fingerprint; the default (mip) adds nothing, and frames of older releases,
// which read level 0 everywhere, are re-rendered by --resume.
TEST(RenderCommand, TextureFilterIsInTheFingerprint) {
    const fs::path dir = fresh_dir("texture_filter");
    const std::string cmd = "render " + kBlog + " --spp 1 --width 8 --height 6 -q --out " + quoted((dir / "a.exr").string());
    ASSERT_EQ(run_orbitrace(cmd + " --texture-filter exact").exit_code, 0);
    const std::string settings = std::get<std::string>(*read_exr(dir / "a.exr").find_attribute("orbitrace:settings"));
    EXPECT_THAT(settings, ::testing::EndsWith(";pixelType=half;textureFilter=exact"));
    EXPECT_EQ(run_orbitrace(cmd + " --texture-filter exact --resume=strict").exit_code, 0);
    const ProcessResult mip = run_orbitrace(cmd + " --resume=strict");
    EXPECT_EQ(mip.exit_code, 2) << mip.err;
    EXPECT_THAT(mip.err, ::testing::HasSubstr("textureFilter"));
}

// --light-sampler power changes the pixels of scenes with emitters (another light choice, the same
// mean), so it is in the settings fingerprint; the default (tree) adds nothing.
TEST(RenderCommand, LightSamplerIsInTheFingerprint) {
    const fs::path dir = fresh_dir("light_sampler");
    const std::string cmd = "render " + kBlog + " --spp 1 --width 8 --height 6 -q --out " + quoted((dir / "a.exr").string());
    ASSERT_EQ(run_orbitrace(cmd + " --light-sampler power").exit_code, 0);
    const std::string settings = std::get<std::string>(*read_exr(dir / "a.exr").find_attribute("orbitrace:settings"));
    EXPECT_THAT(settings, ::testing::EndsWith(";pixelType=half;lightSampler=power"));
    EXPECT_EQ(run_orbitrace(cmd + " --light-sampler power --resume=strict").exit_code, 0);
    const ProcessResult tree = run_orbitrace(cmd + " --light-sampler tree --resume=strict");
    EXPECT_EQ(tree.exit_code, 2) << tree.err;
    EXPECT_THAT(tree.err, ::testing::HasSubstr("lightSampler"));
}

TEST(RenderCommand, FingerprintIsInTheHeaderAndChangesWithTheSceneContent) {
    const fs::path dir = fresh_dir("fingerprint");
    // A copy of the Cornell box whose emission differs by one digit: same name, other content.
    const std::string original = kSourceDir + "/scenes/cornell_box.gltf";
    std::ifstream in(original);
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    const size_t at = text.find("\"emissiveStrength\"");
    ASSERT_NE(at, std::string::npos);
    const std::string cmd = "render " + quoted((dir / "box.gltf").string()) + " --spp 1 --width 8 --height 8 -q --out " +
                            quoted((dir / "a.exr").string());
    std::ofstream(dir / "box.gltf") << text;
    ASSERT_EQ(run_orbitrace(cmd).exit_code, 0);
    const ExrImage img = read_exr(dir / "a.exr");
    for (const char* key : {"orbitrace:fingerprint", "orbitrace:sceneHash", "orbitrace:camera", "orbitrace:environment", "orbitrace:settings"})
        EXPECT_NE(img.find_attribute(key), nullptr) << key;
    EXPECT_EQ(std::get<std::string>(*img.find_attribute("orbitrace:settings")),
              "width=8;height=8;spp=1;maxDepth=8;seed=0;shutter=0;yfovDeg=39.30764811610662;fps=24;aovs=;pixelType=half");
    EXPECT_EQ(run_orbitrace(cmd + " --resume=strict").exit_code, 0);
    text.insert(text.find_first_of("0123456789", at), "1");
    std::ofstream(dir / "box.gltf", std::ios::trunc) << text;
    const ProcessResult r = run_orbitrace(cmd + " --resume=strict");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, ::testing::HasSubstr("other inputs: the scene's content;"));
}

// What compositors and viewers read, checked with OpenEXR's own API: standard attributes, the
// camera quaternion as numbers, geometry AOVs in 32-bit float beside a half beauty.
TEST(RenderCommand, HeaderHasStandardAttributesAndGeometryStaysFloat) {
    const fs::path f = fresh_dir("header") / "f_0003.exr";
    const ProcessResult r = run_orbitrace("render " + kBlog + " --path " + kOrbitY + " --frame 3 --spp 1 --width 16 --height 12 -q " +
                                          "--aov albedo,normal,depth,position --out " + quoted(f.string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    Imf::InputFile in(f.c_str());
    const Imf::Header& h = in.header();
    for (const auto* name : {"R", "G", "B", "A", "albedo.R"})
        EXPECT_EQ(h.channels().findChannel(name)->type, Imf::HALF) << name;
    for (const auto* name : {"depth.Z", "normal.X", "normal.Z", "position.X", "position.Y"})
        EXPECT_EQ(h.channels().findChannel(name)->type, Imf::FLOAT) << name;
    const auto* chroma = h.findTypedAttribute<Imf::ChromaticitiesAttribute>("chromaticities");
    ASSERT_NE(chroma, nullptr);
    EXPECT_EQ(chroma->value().red, Imath::V2f(0.64f, 0.33f));
    EXPECT_EQ(chroma->value().white, Imath::V2f(0.3127f, 0.3290f));
    const auto* fps = h.findTypedAttribute<Imf::RationalAttribute>("framesPerSecond");
    ASSERT_NE(fps, nullptr);
    EXPECT_EQ(fps->value().n, 24);
    EXPECT_EQ(fps->value().d, 1u);
    const auto* date = h.findTypedAttribute<Imf::StringAttribute>("capDate");
    ASSERT_NE(date, nullptr);
    EXPECT_THAT(date->value(), ::testing::MatchesRegex("20[0-9][0-9]:[01][0-9]:[0-3][0-9] [0-2][0-9]:[0-5][0-9]:[0-5][0-9]"));
    EXPECT_THAT(h.findTypedAttribute<Imf::StringAttribute>("software")->value(), ::testing::StartsWith("orbitrace "));
    EXPECT_THAT(h.findTypedAttribute<Imf::StringAttribute>("orbitrace:commandLine")->value(),
                ::testing::HasSubstr("render " + kSourceDir + "/scenes/blog_scene.gltf --path"));
    const auto* quat = h.findTypedAttribute<Imf::FloatVectorAttribute>("orbitrace:cameraQuatWXYZ");
    ASSERT_NE(quat, nullptr);
    ASSERT_EQ(quat->value().size(), 4u);
    // blog_orbit_y frame 3: 9 degrees about +Y.
    EXPECT_NEAR(quat->value()[0], std::cos(radians(4.5)), 1e-6);
    EXPECT_NEAR(quat->value()[2], std::sin(radians(4.5)), 1e-6);
    // iinfo (OpenImageIO) reads it too.
    const ProcessResult iinfo = run_command("iinfo -v " + quoted(f.string()));
    EXPECT_EQ(iinfo.exit_code, 0);
    EXPECT_THAT(iinfo.out, ::testing::HasSubstr("framesPerSecond: 24/1"));
}

// --progress json: one JSON object a line on stdout, in order start, then per frame frame_start,
// progress (fraction rising to 1), frame_done; warnings as they happen; done last.
TEST(RenderCommand, ProgressJsonIsOneObjectALine) {
    const fs::path dir = fresh_dir("progress_json");
    const ProcessResult r = run_orbitrace("render " + kBlog + " --path " + kOrbitY + " --frames 0-2 --spp 8 --width 48 --height 36 " +
                                          "--progress json --out " + quoted((dir / "f_####.exr").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::vector<nlohmann::json> events;
    std::istringstream in(r.out);
    for (std::string line; std::getline(in, line);) {
        ASSERT_NO_THROW(events.push_back(nlohmann::json::parse(line))) << line;
        ASSERT_TRUE(events.back().contains("event")) << line;
    }
    ASSERT_GE(events.size(), 8u);
    EXPECT_EQ(events.front()["event"], "start");
    EXPECT_EQ(events.front()["frames"], 3);
    EXPECT_EQ(events.front()["spp"], 8);
    EXPECT_EQ(events.back()["event"], "done");
    EXPECT_EQ(events.back()["exit_code"], 0);
    EXPECT_EQ(events.back()["rendered"], 3);
    std::vector<int> done, started;
    double last_fraction = -1.0;
    for (const auto& e : events) {
        if (e["event"] == "frame_start") started.push_back(e["frame"].get<int>()), last_fraction = -1.0;
        if (e["event"] == "frame_done") {
            done.push_back(e["frame"].get<int>());
            EXPECT_TRUE(fs::exists(e["file"].get<std::string>()));
            EXPECT_EQ(e["spp"], 8);
            EXPECT_GT(e["seconds"].get<double>(), 0.0);
        }
        if (e["event"] == "progress") {
            const double f = e["fraction"].get<double>();
            EXPECT_GT(f, last_fraction);
            EXPECT_LE(f, 1.0);
            last_fraction = f;
            EXPECT_GE(e["eta_seconds"].get<double>(), 0.0);
        }
    }
    EXPECT_EQ(started, (std::vector<int>{0, 1, 2}));
    EXPECT_EQ(done, (std::vector<int>{0, 1, 2}));
    EXPECT_EQ(r.err.find('{'), std::string::npos) << "JSON on stderr";

    // A warning and a refused render: a warning event, and done with the exit code and the error.
    const ProcessResult bad = run_orbitrace("render " + kBlog + " --shutter 0.5 --spp 1 --width 8 --height 6 --progress json --out " +
                                            quoted((dir / "f_0000.exr").string()));
    EXPECT_EQ(bad.exit_code, 2);
    std::vector<nlohmann::json> ev;
    std::istringstream bin(bad.out);
    for (std::string line; std::getline(bin, line);) ev.push_back(nlohmann::json::parse(line));
    ASSERT_GE(ev.size(), 2u);
    EXPECT_EQ(ev.front()["event"], "warning");
    EXPECT_THAT(ev.front()["message"].get<std::string>(), ::testing::HasSubstr("--shutter without --path"));
    EXPECT_EQ(ev.back()["event"], "done");
    EXPECT_EQ(ev.back()["exit_code"], 2);
    EXPECT_THAT(ev.back()["error"].get<std::string>(), ::testing::HasSubstr("is in the way"));
}

// Without a terminal, text mode prints a percent line per 10 % of each frame for log parsers.
TEST(RenderCommand, NonTerminalProgressPrintsPercentLines) {
    const fs::path dir = fresh_dir("progress_lines");
    const ProcessResult r = run_orbitrace("render " + kBlog + " --path " + kOrbitY + " --frame 4 --spp 4 --width 64 --height 48 --out " +
                                          quoted((dir / "f_####.exr").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (int p = 10; p <= 100; p += 10)
        EXPECT_THAT(r.err, ::testing::HasSubstr("frame 4 (1/1): " + std::to_string(p) + "%")) << r.err;
    const ProcessResult quiet = run_orbitrace("render " + kBlog + " --path " + kOrbitY + " --frame 5 --spp 4 --width 64 --height 48 -q --out " +
                                              quoted((dir / "f_####.exr").string()));
    EXPECT_EQ(quiet.err, "");
}

// Output folders are created, as Blender does, but only once every check has passed.
TEST(RenderCommand, MissingOutputFoldersAreCreated) {
    const fs::path dir = fresh_dir("mkdir");
    const ProcessResult r = run_orbitrace("render " + kBlog + " --path " + kOrbitY + " --frames 0-1 --spp 1 --width 8 --height 6 -q --out " +
                                          quoted((dir / "a" / "b" / "f_####.exr").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(fs::exists(dir / "a" / "b" / "f_0001.exr"));
    const ProcessResult bad = run_orbitrace("render " + kBlog + " --spp 0 --out " + quoted((dir / "c" / "x.exr").string()));
    EXPECT_EQ(bad.exit_code, 2);
    EXPECT_FALSE(fs::exists(dir / "c")) << "a refused render created its folder";
}

struct BadFlag {
    std::string args;
    std::string message;
};

class RenderFlagErrors : public ::testing::TestWithParam<BadFlag> {};

TEST_P(RenderFlagErrors, ExitTwoWithAClearMessage) {
    const std::string out = quoted((fresh_dir("flags") / "x.exr").string());
    const ProcessResult r = run_orbitrace("render " + kBlog + " --out " + out + " " + GetParam().args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_THAT(r.err, ::testing::HasSubstr(GetParam().message));
}

INSTANTIATE_TEST_SUITE_P(
    Table, RenderFlagErrors,
    ::testing::Values(
        BadFlag{"--spp 0", "orbitrace: error: --spp: must be at least 1; expected an integer >= 1, found 0"},
        BadFlag{"--path " + kOrbitY + " --frames 9-x", "orbitrace: error: --frames: "},
        BadFlag{"--frames 1-2", "orbitrace: error: --frames: needs --path; expected a camera path to take frames from"},
        BadFlag{"--path " + kOrbitY + " --shard 2/2", "--shard: malformed shard; expected K/N with 0 <= K < N, found '2/2'"},
        BadFlag{"--width 2000000 --height 2000000", "--width/--height: the frame would exceed memory; expected a resolution that fits in memory, found about"},
        BadFlag{"--camera-pos 1,2", "--camera-pos: wrong number of values; expected 3 comma-separated numbers x,y,z, found 2 in '1,2'"},
        BadFlag{"--camera-pos 0,0,3 --camera-rotation 1,0,0,1", "--camera-rotation: quaternion is not unit length"},
        BadFlag{"--camera-pos 0,0,3 --camera-rotation 0,0,0,1 --camera-quat 1,0,0,0", "--camera-quat/--camera-rotation: both given"},
        BadFlag{"--aov albedo,fog", "--aov: unknown AOV; expected a comma-separated list of albedo, normal, depth, position, halves, found 'fog'"},
        BadFlag{"--compression lzw", "lzw"},
        BadFlag{"--texture-filter trilinear", "--texture-filter: unknown filter; expected mip or exact, found 'trilinear'"},
        BadFlag{"--light-sampler bvh", "--light-sampler: unknown sampler; expected tree or power, found 'bvh'"},
        BadFlag{"--env /nonexistent.hdr", "--env /nonexistent.hdr: file not found"},
        BadFlag{"--path " + kOrbitY, "several frames need a frame number in the file name"}));

TEST(RenderCommand, DiskFullMidSequenceKeepsFinishedFramesAndLeavesNoPartialFile) {
    const fs::path dir = fresh_dir("diskfull");
    // Frame 0 is written with room to spare; then a 40 KiB file-size limit (ulimit -f) makes the
    // second frame's write fail the way a full disk does (ulimit counts 512- or 1024-byte blocks).
    const std::string cmd = "render " + kBlog + " --path " + kOrbitY + " --spp 1 --width 160 --height 120 --float --compression none -q --out " +
                            quoted((dir / "f_####.exr").string());
    ASSERT_EQ(run_orbitrace(cmd + " --frames 0-0").exit_code, 0);
    const auto size0 = fs::file_size(dir / "f_0000.exr");
    ASSERT_GT(size0, 40u * 1024u);
    const std::string limited = "sh -c " + quoted("ulimit -f 40; exec " + quoted(ORBITRACE_BINARY) + " " + cmd + " --frames 0-1 --resume") ;
    const int status = std::system((limited + " 2>" + quoted((dir.parent_path() / "diskfull.err").string())).c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 3);
    std::ifstream in(dir.parent_path() / "diskfull.err");
    std::stringstream ss;
    ss << in.rdbuf();
    EXPECT_THAT(ss.str(), ::testing::HasSubstr("orbitrace: render failed: writing " + (dir / "f_0001.exr").string() + ": File too large"));
    EXPECT_EQ(files_in(dir), (std::vector<std::string>{"f_0000.exr"}));
    EXPECT_EQ(fs::file_size(dir / "f_0000.exr"), size0);
}

TEST(RenderCommand, UnwritableOutputFolderIsRefusedBeforeRendering) {
    const fs::path dir = fresh_dir("unwritable");
    std::ofstream(dir / "file.txt") << "a file where a folder should be";
    const ProcessResult r = run_orbitrace("render " + kBlog + " --out " + quoted((dir / "file.txt" / "sub" / "x.exr").string()));
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, ::testing::HasSubstr("cannot create the output folder; expected a folder path, found '" + (dir / "file.txt").string() + "' is a file"));
    const ProcessResult proc = run_orbitrace("render " + kBlog + " --out /proc/x.exr");
    EXPECT_EQ(proc.exit_code, 2);
    EXPECT_THAT(proc.err, ::testing::HasSubstr("output folder cannot be written"));
}

}  // namespace
}  // namespace orbitrace::test

namespace orbitrace::test {
namespace {

TEST(RenderCommand, GltfAnimationPathFollowsANodeAtTheRequestedFps) {
    const fs::path dir = fresh_dir("gltf_path");
    const std::string scene = quoted(std::string(ORBITRACE_TEST_MODELS_DIR) + "/InterpolationTest/InterpolationTest.gltf");
    // Cube.005's rotation keys run from t = 0 to t = 1.70833 s: floor(1.70833 * 24) + 1 = 42 frames.
    const ProcessResult r = run_orbitrace("render " + scene + " --path gltf:Cube.005 --frames 0-41:41 --spp 1 --width 8 --height 6 -q --out " +
                                          quoted((dir / "f_####.exr").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(files_in(dir), (std::vector<std::string>{"f_0000.exr", "f_0041.exr"}));
    const ExrImage last = read_exr(dir / "f_0041.exr");
    const vec3 p = std::get<glm::vec3>(*last.find_attribute("orbitrace:cameraPosition"));
    EXPECT_NEAR(glm::distance(p, vec3(-3.311399f, 3.356412f, 0.0f)), 0.0f, 1e-4f);
    // One frame past the animation is refused with the range.
    const ProcessResult past = run_orbitrace("render " + scene + " --path gltf:Cube.005 --frame 42 --spp 1 --width 8 --height 6 -q --out " +
                                             quoted((dir / "x.exr").string()));
    EXPECT_EQ(past.exit_code, 2);
    EXPECT_THAT(past.err, ::testing::HasSubstr("--frame: frame out of range; expected A-B, A-B:STEP or K with 0 <= A <= B <= 41"));
}

}  // namespace
}  // namespace orbitrace::test
