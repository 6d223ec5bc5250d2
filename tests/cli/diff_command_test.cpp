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

TEST_F(DiffCommand, SizeOrChannelMismatchNamesBothFiles) {
    write("small.exr", 2, 4, {"R", "G", "B"}, {});
    write("rgba.exr", 4, 4, {"R", "G", "B", "A"}, {});
    RunResult r = diff("small.exr ref.exr");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err,
              "orbitrace: error: diff small.exr ref.exr: the images differ in size or channels; "
              "expected 4x4 with 3 channels as in ref.exr, found 2x4 with 3 channels in small.exr\n");
    r = diff("rgba.exr ref.exr");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr("found 4x4 with 4 channels in rgba.exr"));
}

TEST_F(DiffCommand, BadFlagsAreInputErrors) {
    EXPECT_EQ(diff("ref.exr ref.exr --metric flip").exit_code, 2);
    EXPECT_EQ(diff("ref.exr ref.exr --fail-percent 120").exit_code, 2);
    EXPECT_EQ(diff("ref.exr ref.exr --threshold -1").exit_code, 2);
    EXPECT_EQ(diff("ref.exr").exit_code, 2);
}

}  // namespace
}  // namespace orbitrace
