// `orbitrace preview`: runs the real executable on a small EXR sequence and checks the contact
// sheet and GIF it writes, its messages and exit codes.
#include "imageio/exr.h"
#include "imageio/image.h"

#include <OpenImageIO/imageio.h>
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

class PreviewCommand : public ::testing::Test {
protected:
    void SetUp() override {
        m_dir = test::fresh_dir("preview-cli");
        fs::create_directories(m_dir / "out");
        for (int f = 1; f <= 3; ++f) write_frame("out/f_000" + std::to_string(f) + ".exr", 8, 4, 0.18f);
    }
    void TearDown() override { fs::remove_all(m_dir); }

    void write_frame(const std::string& name, int w, int h, float grey) {
        ExrImage image;
        image.width = w;
        image.height = h;
        std::vector<float> px;
        for (int i = 0; i < w * h; ++i) px.insert(px.end(), {grey, grey, grey, 1.0f});
        image.layers.push_back({"", {"R", "G", "B", "A"}, px});
        image.layers.push_back({"albedo", {"R", "G", "B"}, std::vector<float>(size_t(w) * h * 3, 1.0f)});
        write_exr(m_dir / name, image, ExrPixelType::half, ExrCompression::zip);
    }
    RunResult preview(const std::string& args) { return run_orbitrace(m_dir, "preview " + args); }

    fs::path m_dir;
};

TEST_F(PreviewCommand, WritesContactSheetAndGif) {
    const RunResult r = preview("'out/f_####.exr' --contact-sheet sheet.png --gif anim.gif --fps 5");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.out,
              "frames         3 (1 to 3) from out/f_####.exr\n"
              "contact sheet  sheet.png (28x48)\n"
              "gif            anim.gif (3 frames at 5 fps)\n");
    // 3 thumbnails of 8x4 in 2 columns and 2 rows, 4 px padding, 14 px label strips.
    const Image sheet = read_image(m_dir / "sheet.png");
    EXPECT_EQ(sheet.width, 28);
    EXPECT_EQ(sheet.height, 48);
    EXPECT_NEAR(sheet.at(4, 4, 0), 118.0f / 255.0f, 1.5f / 255.0f);  // sRGB(0.18) = 0.461

    auto gif = OIIO::ImageInput::open((m_dir / "anim.gif").string());
    ASSERT_TRUE(gif) << OIIO::geterror();
    EXPECT_EQ(gif->spec().width, 8);
    EXPECT_TRUE(gif->seek_subimage(2, 0));
    EXPECT_FALSE(gif->seek_subimage(3, 0));
}

TEST_F(PreviewCommand, PrintfPatternExposureAndColumns) {
    const RunResult r =
        preview("'out/f_%04d.exr' --contact-sheet s.png --columns 3 --exposure 1 --no-labels");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Image sheet = read_image(m_dir / "s.png");
    EXPECT_EQ(sheet.width, 3 * 8 + 4 * 4);
    EXPECT_EQ(sheet.height, 4 + 2 * 4);
    EXPECT_NEAR(sheet.at(4, 4, 1), 161.0f / 255.0f, 1.5f / 255.0f);  // sRGB(0.36) = 0.632
}

TEST_F(PreviewCommand, NoFramesFoundIsAnInputError) {
    const RunResult r = preview("'out/g_####.exr' --contact-sheet s.png");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err, "orbitrace: error: out/g_####.exr: no frames found; expected files named "
                     "like out/g_0001.exr\n");
    EXPECT_FALSE(fs::exists(m_dir / "s.png"));
}

TEST_F(PreviewCommand, PatternWithoutFrameFieldIsAnInputError) {
    const RunResult r = preview("out/f_0001.exr --gif a.gif");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr("out/f_0001.exr: the frame pattern has no frame field"));
}

TEST_F(PreviewCommand, NothingToWriteIsAnInputError) {
    const RunResult r = preview("'out/f_####.exr'");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err, "orbitrace: error: preview: nothing to write; expected --contact-sheet "
                     "FILE.png and/or --gif FILE.gif\n");
}

TEST_F(PreviewCommand, FrameOfAnotherSizeIsNamed) {
    write_frame("out/f_0004.exr", 4, 4, 0.5f);
    const RunResult r = preview("'out/f_####.exr' --contact-sheet s.png");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err, "orbitrace: error: out/f_0004.exr: frame size differs from the first frame; "
                     "expected 8x4, found 4x4\n");
}

TEST_F(PreviewCommand, UnwritableOutputIsAnInputError) {
    const RunResult r = preview("'out/f_####.exr' --contact-sheet missing/s.png");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr("missing/s.png: cannot write PNG"));
}

}  // namespace
}  // namespace orbitrace
