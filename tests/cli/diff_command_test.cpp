// `orbitrace diff`: runs the real executable on small EXRs and checks output, files, exit codes.
#include "imageio/exr.h"
#include "imageio/image.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

namespace orbitrace {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

using RunResult = test::ProcessResult;
using test::run_orbitrace;

class DiffCommand : public ::testing::Test {
protected:
    void SetUp() override {
        m_dir = test::fresh_dir("diff-cli");
        write("ref.exr", 4, 4, {"R", "G", "B"}, {});
    }
    void TearDown() override { fs::remove_all(m_dir); }

    // A 4x4 grey frame, with `changes` = {pixel index, value added to channel 0}.
    void write(const std::string& name, int w, int h, std::vector<std::string> channels,
               std::vector<std::pair<int, float>> changes) {
        ExrImage image;
        image.width = w;
        image.height = h;
        std::vector<float> px(size_t(w) * h * channels.size(), 0.5f);
        for (auto [pixel, delta] : changes) px[size_t(pixel) * channels.size()] += delta;
        image.layers.push_back({"", std::move(channels), std::move(px)});
        write_exr(m_dir / name, image, ExrPixelType::float32, ExrCompression::zip);
    }
    RunResult diff(const std::string& args) { return run_orbitrace(m_dir, "diff " + args); }

    fs::path m_dir;
};

TEST_F(DiffCommand, IdenticalImagesPassByDefault) {
    const RunResult r = diff("ref.exr ref.exr");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("A           ref.exr (4x4 with 3 channels)\n"));
    EXPECT_THAT(r.out, HasSubstr("RMSE        0\n"));
    EXPECT_THAT(r.out, HasSubstr("result      PASS\n"));
    EXPECT_EQ(r.err, "");
}

TEST_F(DiffCommand, AnyDifferenceFailsByDefault) {
    write("a.exr", 4, 4, {"R", "G", "B"}, {{6, 0.25f}});  // pixel (2, 1)
    const RunResult r = diff("a.exr ref.exr");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.out, HasSubstr("max error   0.25 at pixel (2, 1), channel 0\n"));
    EXPECT_THAT(r.out, HasSubstr("MAE         0.00520833\n"));  // 0.25 / 48 values
    EXPECT_THAT(r.out, HasSubstr("outliers    6.25% of pixels (1 of 16) differ by more than 0\n"));
    EXPECT_THAT(r.out, HasSubstr("result      FAIL: rmse 0.0360844 > threshold 0\n"));
}

TEST_F(DiffCommand, MetricAndThresholdDecide) {
    write("a.exr", 4, 4, {"R", "G", "B"}, {{6, 0.25f}});
    EXPECT_EQ(diff("a.exr ref.exr --threshold 0.05").exit_code, 0);
    EXPECT_EQ(diff("a.exr ref.exr --metric max --threshold 0.2").exit_code, 1);
    EXPECT_EQ(diff("a.exr ref.exr --metric max --threshold 0.25").exit_code, 0);
    EXPECT_EQ(diff("a.exr ref.exr --metric mae --threshold 0.006").exit_code, 0);
    // relMSE = 0.25^2 / (0.25 + 0.01) / 48 = 0.005008
    const RunResult r = diff("a.exr ref.exr --metric relmse --threshold 0.005");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.out, HasSubstr("FAIL: relmse 0.00500801 > threshold 0.005"));
    EXPECT_EQ(diff("a.exr ref.exr --metric relmse --threshold 0.0051").exit_code, 0);
}

TEST_F(DiffCommand, FailPercentCapsOutlierPixels) {
    write("a.exr", 4, 4, {"R", "G", "B"}, {{6, 1.0f}, {7, 0.1f}});
    const std::string loose = "a.exr ref.exr --threshold 1 --pixel-threshold 0.5 ";
    const RunResult r = diff(loose + "--fail-percent 5");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.out, HasSubstr("FAIL: 6.25% of pixels differ by more than 0.5 (allowed 5%)"));
    EXPECT_EQ(diff(loose + "--fail-percent 6.25").exit_code, 0);
    EXPECT_EQ(diff("a.exr ref.exr --threshold 1 --pixel-threshold 0.05 --fail-percent 10").exit_code, 1);
}

TEST_F(DiffCommand, OutWritesAFalseColourPngEvenOnFailure) {
    write("a.exr", 4, 4, {"R", "G", "B"}, {{6, 0.25f}});
    const RunResult r = diff("a.exr ref.exr --out diff.png");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.out, HasSubstr("diff image  diff.png\n"));
    const Image png = read_image(m_dir / "diff.png");
    EXPECT_EQ(png.width, 4);
    EXPECT_EQ(png.height, 4);
    EXPECT_EQ(png.channels, 3);
    EXPECT_GT(png.at(2, 1, 0), 0.9f);  // the changed pixel is the brightest
    EXPECT_LT(png.at(0, 0, 0), 0.02f);
}

TEST_F(DiffCommand, MissingFileIsAnInputError) {
    const RunResult r = diff("missing.exr ref.exr");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err, "orbitrace: error: missing.exr: image file does not exist\n");
    EXPECT_EQ(r.out, "");
}

TEST_F(DiffCommand, SizeMismatchNamesBothFiles) {
    write("small.exr", 2, 4, {"R", "G", "B"}, {});
    const RunResult r = diff("small.exr ref.exr");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err,
              "orbitrace: error: diff small.exr ref.exr: the images differ in size; "
              "expected 4x4 with 3 channels as in ref.exr, found 2x4 with 3 channels in small.exr\n");
}

TEST_F(DiffCommand, DifferentChannelSetsCompareTheChannelsBothHave) {
    write("rgba.exr", 4, 4, {"R", "G", "B", "A"}, {});
    RunResult r = diff("rgba.exr ref.exr");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("channels    R,G,B\n"));
    // Named channels must be in both.
    r = diff("rgba.exr ref.exr --channels R,G,B,A");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err, "orbitrace: error: ref.exr: no channel A; expected a channel of the image, found channels R,G,B\n");
    EXPECT_EQ(diff("rgba.exr ref.exr --channels G").exit_code, 0);
}

// A frame as orbitrace writes it with --aov: RGBA, albedo, normal and depth, +inf depth where
// nothing was hit (the left column).
void write_aov_frame(const fs::path& file, float grey) {
    ExrImage image;
    image.width = 4;
    image.height = 4;
    const size_t n = 16;
    image.layers.push_back({"", {"R", "G", "B", "A"}, std::vector<float>(n * 4, grey)});
    image.layers.push_back({"albedo", {"R", "G", "B"}, std::vector<float>(n * 3, 0.8f)});
    std::vector<float> normal(n * 3, 0.0f), depth(n, 2.0f);
    for (size_t p = 0; p < n; ++p) normal[p * 3 + 1] = 1.0f;
    for (size_t p = 0; p < n; p += 4) depth[p] = std::numeric_limits<float>::infinity();
    image.layers.push_back({"depth", {"Z"}, depth, true});
    image.layers.push_back({"normal", {"X", "Y", "Z"}, normal, true});
    write_exr(file, image, ExrPixelType::half, ExrCompression::zip);
}

TEST_F(DiffCommand, AnAovFrameWithItselfIsZeroWithFiniteFigures) {
    write_aov_frame(m_dir / "aov.exr", 0.5f);
    for (const std::string layer : {"", " --layer depth", " --layer normal", " --layer albedo"}) {
        const RunResult r = diff("aov.exr aov.exr" + layer);
        EXPECT_EQ(r.exit_code, 0) << layer << r.err;
        EXPECT_THAT(r.out, HasSubstr("RMSE        0\n")) << layer;
        EXPECT_THAT(r.out, HasSubstr("relMSE      0\n")) << layer;
        EXPECT_THAT(r.out, HasSubstr("MAE         0\n")) << layer;
        EXPECT_THAT(r.out, HasSubstr("max error   0 at pixel")) << layer;
        EXPECT_THAT(r.out, HasSubstr("PSNR        inf dB (identical)\n")) << layer;
        EXPECT_THAT(r.out, HasSubstr("result      PASS\n")) << layer;
    }
    EXPECT_THAT(diff("aov.exr aov.exr").out, HasSubstr("channels    R,G,B,A\n"));
    EXPECT_THAT(diff("aov.exr aov.exr").out, HasSubstr("FLIP        0 mean, 0 max"));
    EXPECT_THAT(diff("aov.exr aov.exr --layer depth").out, HasSubstr("channels    depth.Z\n"));
    EXPECT_THAT(diff("aov.exr aov.exr --layer depth").out, HasSubstr("non-finite  4 values in A, 4 in B; 0 differ"));
    EXPECT_THAT(diff("aov.exr aov.exr --layer depth").out, HasSubstr("FLIP        not computed"));
    EXPECT_EQ(diff("aov.exr aov.exr --layer depth --flip-max 0.1").exit_code, 2);
}

TEST_F(DiffCommand, AFrameWithAovsAgainstOneWithoutComparesTheBeauty) {
    write_aov_frame(m_dir / "aov.exr", 0.5f);
    write("rgba.exr", 4, 4, {"R", "G", "B", "A"}, {});  // 0.5 everywhere, as aov.exr's beauty
    RunResult r = diff("aov.exr rgba.exr");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("channels    R,G,B,A\n"));
    r = diff("rgba.exr aov.exr --layer albedo");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr("no layer 'albedo'"));
    write_aov_frame(m_dir / "brighter.exr", 0.75f);
    EXPECT_EQ(diff("brighter.exr rgba.exr").exit_code, 1);
    EXPECT_EQ(diff("brighter.exr aov.exr --layer albedo").exit_code, 0);
}

TEST_F(DiffCommand, ANanOrInfinityInOneImageFailsEveryMetric) {
    // As issue 21's reproducers diff_one_nan.exr and diff_one_inf.exr, generated here: one bad value.
    write("nan.exr", 4, 4, {"R", "G", "B"}, {{5, std::numeric_limits<float>::quiet_NaN()}});
    write("inf.exr", 4, 4, {"R", "G", "B"}, {{5, std::numeric_limits<float>::infinity()}});
    for (const std::string file : {"nan.exr", "inf.exr"})
        for (const std::string metric : {"rmse", "mae", "relmse", "max"}) {
            const RunResult r = diff(file + " ref.exr --metric " + metric + " --threshold 1000");
            EXPECT_EQ(r.exit_code, 1) << file << " " << metric << "\n" << r.out;
            EXPECT_THAT(r.out, HasSubstr("non-finite  1 values in A, 0 in B; 1 differ")) << file;
            EXPECT_EQ(diff("ref.exr " + file + " --metric " + metric + " --threshold 1000").exit_code, 1);
        }
    // NaN equals nothing, itself included; the same infinity equals itself.
    EXPECT_EQ(diff("nan.exr nan.exr").exit_code, 1);
    EXPECT_EQ(diff("inf.exr inf.exr").exit_code, 0);
    EXPECT_EQ(diff("nan.exr ref.exr --threshold 1000 --flip-max 1").exit_code, 1);
}

TEST_F(DiffCommand, PsnrAndFlipArePrintedAndCanDecide) {
    write("a.exr", 4, 4, {"R", "G", "B"}, {{6, 0.25f}});
    RunResult r = diff("a.exr ref.exr --threshold 1");
    EXPECT_EQ(r.exit_code, 0);
    // MSE = 0.25^2 / 48, PSNR = 10 log10(48 / 0.0625) = 28.8536 dB
    EXPECT_THAT(r.out, HasSubstr("PSNR        28.8536 dB\n"));
    EXPECT_THAT(r.out, HasSubstr("FLIP        0."));
    EXPECT_EQ(diff("a.exr ref.exr --threshold 1 --psnr-min 28.8").exit_code, 0);
    r = diff("a.exr ref.exr --threshold 1 --psnr-min 29");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.out, HasSubstr("FAIL: PSNR 28.8536 dB < minimum 29 dB"));
    EXPECT_EQ(diff("a.exr ref.exr --threshold 1 --flip-max 1").exit_code, 0);
    r = diff("a.exr ref.exr --threshold 1 --flip-max 0.0001");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.out, HasSubstr("FAIL: FLIP "));
    EXPECT_EQ(diff("ref.exr ref.exr --flip-max 0").exit_code, 0);
}

TEST_F(DiffCommand, BadFlagsAreInputErrors) {
    EXPECT_EQ(diff("ref.exr ref.exr --metric ssim").exit_code, 2);
    EXPECT_EQ(diff("ref.exr ref.exr --layer beauty").exit_code, 2);
    EXPECT_EQ(diff("ref.exr ref.exr --flip-max 2").exit_code, 2);
    EXPECT_EQ(diff("ref.exr ref.exr --channels R,,B").exit_code, 2);
    EXPECT_EQ(diff("ref.exr ref.exr --fail-percent 120").exit_code, 2);
    EXPECT_EQ(diff("ref.exr ref.exr --threshold -1").exit_code, 2);
    EXPECT_EQ(diff("ref.exr").exit_code, 2);
}

}  // namespace
}  // namespace orbitrace
