// Frame lists (`--frames 1-3,5,7-20:4`), `--frame-offset` and `orbitrace frames`, which prints
// the frames a render with the same flags writes.
#include "cli_util.h"
#include "imageio/exr.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>

namespace orbitrace::test {
namespace {

namespace fs = std::filesystem;

const std::string kBlog = quoted(kSourceDir + "/scenes/blog_scene.gltf");
const std::string kOrbitY = quoted(kSourceDir + "/camera_paths/blog_orbit_y.json");

std::set<std::string> exr_files(const fs::path& dir) {
    std::set<std::string> out;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().extension() == ".exr") out.insert(e.path().filename().string());
    return out;
}

TEST(FramesCommand, ListsTheFramesOfAListAndAShard) {
    ProcessResult r = run_orbitrace("frames " + kOrbitY + " --frames 1-3,5,7-20:4");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.out, "1\n2\n3\n5\n7\n11\n15\n19\n");
    r = run_orbitrace("frames " + kOrbitY + " --frames 5,1-3,2 --shard 1/2 --out 'o/f_####.exr'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.out, "1\to/f_0001.exr\n3\to/f_0003.exr\n5\to/f_0005.exr\n");
    r = run_orbitrace("frames " + kOrbitY + " --frame-offset 1001 --frames 1118-1119");
    EXPECT_EQ(r.out, "1118\n1119\n");
    r = run_orbitrace("frames " + kOrbitY);
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 120);
}

TEST(FramesCommand, BadListsAreInputErrors) {
    for (const char* bad : {"1-3,", ",1", "1-3,x", "1-3,,5", "0-120", "3-1"}) {
        const ProcessResult r = run_orbitrace("frames " + kOrbitY + " --frames '" + std::string(bad) + "'");
        EXPECT_EQ(r.exit_code, 2) << bad;
        EXPECT_THAT(r.err, ::testing::HasSubstr("--frames: ")) << bad;
    }
    // With an offset the numbers are output numbers: path frame 0 is 1001, so 5 is out of range.
    const ProcessResult r = run_orbitrace("frames " + kOrbitY + " --frame-offset 1001 --frames 5");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, ::testing::HasSubstr("1001 <= A <= B <= 1120"));
    EXPECT_EQ(run_orbitrace("frames gltf").exit_code, 2);  // needs --scene
}

TEST(RenderCommand, FrameListWritesExactlyItsFrames) {
    const fs::path dir = fresh_dir("frame_list");
    const ProcessResult r = run_orbitrace("render " + kBlog + " --path " + kOrbitY +
                                          " --frames 1-3,5,7-20:4 --spp 1 --width 8 --height 6 -q --out " +
                                          quoted((dir / "f_####.exr").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(exr_files(dir), (std::set<std::string>{"f_0001.exr", "f_0002.exr", "f_0003.exr", "f_0005.exr", "f_0007.exr",
                                                     "f_0011.exr", "f_0015.exr", "f_0019.exr"}));
}

TEST(RenderCommand, FrameOffsetRenumbersButKeepsThePixels) {
    const fs::path plain = fresh_dir("offset_plain"), shot = fresh_dir("offset_shot");
    const std::string common = "render " + kBlog + " --path " + kOrbitY + " --spp 2 --width 12 --height 9 -q";
    ASSERT_EQ(run_orbitrace(common + " --frames 0-2 --out " + quoted((plain / "f_####.exr").string())).exit_code, 0);
    const ProcessResult r = run_orbitrace(common + " --frame-offset 1001 --frames 1001-1003 --out " + quoted((shot / "f_####.exr").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(exr_files(shot), (std::set<std::string>{"f_1001.exr", "f_1002.exr", "f_1003.exr"}));
    for (int f = 0; f < 3; ++f) {
        const ExrImage a = read_exr(plain / ("f_000" + std::to_string(f) + ".exr"));
        const ExrImage b = read_exr(shot / ("f_100" + std::to_string(f + 1) + ".exr"));
        EXPECT_EQ(a.layers[0].pixels, b.layers[0].pixels) << f;
        EXPECT_EQ(std::get<int>(*b.find_attribute("orbitrace:frame")), 1001 + f);
    }
    // --resume understands the offset: every frame is found complete.
    const ProcessResult again = run_orbitrace(common + " --frame-offset 1001 --resume --out " + quoted((shot / "f_####.exr").string()) +
                                              " --frames 1001-1003");
    EXPECT_EQ(again.exit_code, 0) << again.err;
}

}  // namespace
}  // namespace orbitrace::test
