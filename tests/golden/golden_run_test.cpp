// The golden library in-process, as a user's own C++ CI calls it: update_goldens writes references
// that check_goldens then passes; a changed reference fails with its artifacts; measure writes
// thresholds the manifest parser accepts.
#include "golden/golden.h"
#include "golden/golden_run.h"
#include "imageio/exr.h"
#include "core/error.h"
#include "scratch.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace orbitrace {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const fs::path kScenes = fs::path(ORBITRACE_SOURCE_DIR) / "scenes";

// A manifest of one tiny Cornell-box case (16x12, 4 spp) in a fresh folder.
GoldenManifest tiny_manifest(const fs::path& dir) {
    std::ofstream(dir / "golden.json") << R"({"cases": [{"name": "box", "scene": ")" << (kScenes / "cornell_box.gltf").string()
                                       << R"(", "width": 16, "height": 12, "spp": 4, "seed": 3, "metric": "rmse", "threshold": 0.05}]})";
    return load_golden_manifest(dir);
}

TEST(GoldenRun, UpdateThenCheckPasses) {
    const fs::path dir = test::scratch_dir("golden_run_update");
    const GoldenManifest m = tiny_manifest(dir);
    EXPECT_THROW(check_goldens(m, {}), InputError);  // no reference yet

    int rendered = 0;
    GoldenUpdateCallbacks updates;
    updates.rendered = [&](const GoldenCase& c, int frame, double) {
        EXPECT_EQ(c.name, "box");
        EXPECT_EQ(frame, 0);
        ++rendered;
    };
    const std::vector<GoldenReferenceWrite> written = update_goldens(m, {}, updates);
    EXPECT_EQ(rendered, 1);
    ASSERT_EQ(written.size(), 1u);
    EXPECT_EQ(written[0].file, dir / "box_0.exr");
    EXPECT_EQ(written[0].change, "new");
    EXPECT_FALSE(written[0].float32);
    EXPECT_EQ(read_exr(dir / "box_0.exr").width, 16);

    int frames = 0;
    GoldenCheckCallbacks checks;
    checks.frame_done = [&](const GoldenCase&, const GoldenFrameResult& fr, const GoldenArtifacts* failure) {
        EXPECT_TRUE(fr.verdict.pass) << fr.verdict.failure;
        EXPECT_EQ(failure, nullptr);
        ++frames;
    };
    const GoldenRun run = check_goldens(m, {}, checks);
    EXPECT_EQ(frames, 1);
    ASSERT_EQ(run.cases.size(), 1u);
    EXPECT_TRUE(run.cases[0].pass);
    // The same seed renders the same bits; what is left is the reference's half-float rounding
    // (relative 2^-11 of values around 0.1-1).
    EXPECT_LT(run.cases[0].frames[0].verdict.value, 5e-4);
    EXPECT_THAT(run.cases[0].command, HasSubstr("--case box"));
}

TEST(GoldenRun, AChangedReferenceFailsAndWritesArtifacts) {
    const fs::path dir = test::scratch_dir("golden_run_fail");
    const GoldenManifest m = tiny_manifest(dir);
    update_goldens(m, {});
    ExrImage ref = read_exr(dir / "box_0.exr");
    for (float& v : ref.layers[0].pixels) v *= 1.5f;  // brighter: far beyond rmse 0.05
    write_exr(dir / "box_0.exr", ref, ExrPixelType::half, ExrCompression::zip);

    GoldenCheckOptions options;
    options.failures = dir / "failures";
    bool failed = false;
    GoldenCheckCallbacks checks;
    checks.frame_done = [&](const GoldenCase&, const GoldenFrameResult& fr, const GoldenArtifacts* failure) {
        failed = !fr.verdict.pass;
        ASSERT_NE(failure, nullptr);
        EXPECT_TRUE(fs::exists(failure->actual_exr));
        EXPECT_TRUE(fs::exists(failure->diff_png));
    };
    const GoldenRun run = check_goldens(m, options, checks);
    EXPECT_TRUE(failed);
    EXPECT_FALSE(run.cases[0].pass);
    EXPECT_TRUE(fs::exists(dir / "failures" / "box_0.actual.exr"));

    // Restored, the next check passes and removes the old artifacts.
    update_goldens(m, {});
    EXPECT_TRUE(check_goldens(m, options).cases[0].pass);
    EXPECT_FALSE(fs::exists(dir / "failures" / "box_0.actual.exr"));
}

TEST(GoldenRun, MeasureWritesThresholdsTheParserAccepts) {
    const fs::path dir = test::scratch_dir("golden_run_measure");
    const GoldenManifest m = tiny_manifest(dir);
    GoldenMeasureOptions options;
    options.seeds = {5, 6};
    const std::vector<GoldenMeasured> measured = measure_golden_noise(m, options);
    ASSERT_EQ(measured.size(), 1u);
    ASSERT_EQ(measured[0].noise.value.size(), 1u);
    EXPECT_GT(measured[0].noise.value[0], 0.0);  // two seeds at 4 spp differ
    EXPECT_GE(measured[0].threshold, 2.0 * measured[0].noise.value[0]);
    const GoldenManifest after = load_golden_manifest(dir);
    EXPECT_EQ(after.cases[0].thresholds.threshold, measured[0].threshold);
    ASSERT_TRUE(after.cases[0].noise);
    EXPECT_EQ(after.cases[0].noise->seeds, (std::vector<uint32_t>{5, 6}));

    options.seeds = {7, 7};
    EXPECT_THROW(measure_golden_noise(m, options), InputError);
}

TEST(GoldenRun, UnknownCaseNamesTheCasesThereAre) {
    const fs::path dir = test::scratch_dir("golden_run_cases");
    const GoldenManifest m = tiny_manifest(dir);
    try {
        select_golden_cases(m, {"nope"});
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_THAT(e.what(), HasSubstr("--case nope: no such case"));
        EXPECT_THAT(e.what(), HasSubstr("one of: box"));
    }
}

}  // namespace
}  // namespace orbitrace
