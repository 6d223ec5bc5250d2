// Odd limits on the command line (issue 21): refused before work with a clear message, never a
// crash, a silent overwrite or a flag that does nothing.
#include "cli_util.h"
#include "imageio/exr.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

namespace orbitrace::test {
namespace hostile_flags_tests {  // named: the test files of a module are compiled in batches

namespace fs = std::filesystem;

const std::string kBlog = quoted(kSourceDir + "/scenes/blog_scene.gltf");
const std::string kOrbitY = quoted(kSourceDir + "/camera_paths/blog_orbit_y.json");

void expect_refused(const std::string& args, const std::string& message) {
    const ProcessResult r = run_orbitrace(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_THAT(r.err, ::testing::HasSubstr(message)) << args;
}

TEST(HostileFlags, RangesAreCheckedBeforeWork) {
    const fs::path dir = fresh_dir("hostile_flags");
    const std::string out = " --out " + quoted((dir / "f_####.exr").string());
    expect_refused("render " + kBlog + " --threads 70000" + out, "--threads: out of range");
    expect_refused("render " + kBlog + " --path " + kOrbitY + " --frame -5" + out, "--frame");
    expect_refused("render " + kBlog + " --path " + kOrbitY + " --out " + quoted((dir / ("f_" + std::string(48, '#') + ".exr")).string()),
                   "frame field too wide; expected at most 10 digits");
    // A frame buffer that the process may not allocate under `ulimit -v` is refused up front.
    const ProcessResult limited = run_command("sh -c " + quoted("ulimit -v 3000000; exec " + quoted(ORBITRACE_BINARY) + " render " + kBlog +
                                                                " --width 8000 --height 8000 --out " + quoted((dir / "big.exr").string())));
    EXPECT_EQ(limited.exit_code, 2) << limited.err;
    EXPECT_THAT(limited.err, ::testing::HasSubstr("the frame would exceed memory"));
    EXPECT_THAT(limited.err, ::testing::HasSubstr("ulimit -v"));
}

TEST(HostileFlags, PreviewLimitsAndNeverOverwritesAFrame) {
    const fs::path dir = fresh_dir("hostile_preview");
    ASSERT_EQ(run_orbitrace("render " + kBlog + " --path " + kOrbitY + " --frames 0-1 --spp 1 --width 8 --height 6 -q --out " +
                            quoted((dir / "f_####.exr").string())).exit_code, 0);
    const std::string pattern = quoted((dir / "f_####.exr").string());
    expect_refused("preview " + pattern + " --contact-sheet " + quoted((dir / "s.png").string()) + " --thumb-width 100000",
                   "--thumb-width: too wide");
    expect_refused("preview " + pattern + " --gif " + quoted((dir / "a.gif").string()) + " --gif-width 50000", "--gif-width: too wide");
    const auto before = fs::file_size(dir / "f_0001.exr");
    expect_refused("preview " + pattern + " --contact-sheet " + quoted((dir / "f_0001.exr").string()), "is one of the input frames");
    EXPECT_EQ(fs::file_size(dir / "f_0001.exr"), before);
    EXPECT_NO_THROW(read_exr(dir / "f_0001.exr"));
}

TEST(HostileFlags, CameraPathsThatCannotBeRendered) {
    const fs::path dir = fresh_dir("hostile_paths");
    std::ofstream(dir / "huge.json") << R"({"frames": 1073741824, "fps": 24, "camera": {"position": [0,0,3], "look_at": [0,0,0]}})";
    expect_refused("render " + kBlog + " --path " + quoted((dir / "huge.json").string()) + " --out " + quoted((dir / "f_####.exr").string()),
                   "frame count too large; expected at most 2^24");
    std::ofstream(dir / "far.json") << R"({"frames": 10, "fps": 24, "keyframes": [{"frame": 0, "position": [1e+308, 0, 0], "look_at": [0, 0, 0]},)"
                                        R"( {"frame": 5, "position": [-1e+308, 0, 0], "look_at": [0, 0, 0]}]})";
    expect_refused("render " + kBlog + " --path " + quoted((dir / "far.json").string()) + " --out " + quoted((dir / "f_####.exr").string()),
                   "camera position beyond the scene extent limit");
    // A 100 MB path file is refused before it is parsed; a FIFO is not read (it would hang).
    {
        std::ofstream big(dir / "big.json");
        big << R"({"frames": 1, "fps": 24, "description": ")" << std::string(17u << 20, 'x') << R"(", "camera": {"position": [0,0,3], "look_at": [0,0,0]}})";
    }
    expect_refused("path " + quoted((dir / "big.json").string()), "camera path file too large; expected at most 16 MiB");
    ASSERT_EQ(run_command("mkfifo " + quoted((dir / "fifo.json").string())).exit_code, 0);
    expect_refused("path " + quoted((dir / "fifo.json").string()), "not a regular file");
}

// The warning for non-finite samples tells users to run --pixel x,y --sample s: it traces that
// one sample and prints its radiance, writing nothing.
TEST(HostileFlags, PixelAndSampleTraceOneSample) {
    const fs::path dir = fresh_dir("debug_pixel");
    const std::string cmd = "render " + kBlog + " --path " + kOrbitY + " --frame 3 --spp 4 --width 16 --height 12 --out " +
                            quoted((dir / "f_####.exr").string());
    const ProcessResult r = run_orbitrace(cmd + " --pixel 8,6 --sample 2");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.out, ::testing::MatchesRegex("frame 3 pixel 8,6 sample 2: radiance [-0-9.e+]+ [-0-9.e+]+ [-0-9.e+]+\n"));
    EXPECT_TRUE(fs::is_empty(dir));
    expect_refused(cmd + " --pixel 16,0", "--pixel: not a pixel of the frame");
    expect_refused(cmd + " --pixel 1,1 --sample 4", "--sample: out of range");
}

}  // namespace hostile_flags_tests
}  // namespace orbitrace::test
