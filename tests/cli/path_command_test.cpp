// `orbitrace path`: runs the real executable and checks its CSV, --frames and exit codes.
#include <gtest/gtest.h>

#include "cli_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

using orbitrace::test::ProcessResult;
using orbitrace::test::run_orbitrace;

std::vector<std::string> lines(const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) out.push_back(line);
    return out;
}

std::vector<double> fields(const std::string& line) {
    std::vector<double> out;
    std::istringstream in(line);
    for (std::string f; std::getline(in, f, ',');) out.push_back(std::stod(f));
    return out;
}

const std::string kSource = ORBITRACE_SOURCE_DIR;

TEST(PathCommand, PrintsEveryFrameAsCsv) {
    const ProcessResult r = run_orbitrace("path '" + kSource + "/camera_paths/blog_orbit_y.json'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    const std::vector<std::string> rows = lines(r.out);
    ASSERT_EQ(rows.size(), 121u);
    EXPECT_EQ(rows[0], "frame,time,px,py,pz,qw,qx,qy,qz");
    EXPECT_EQ(rows[1], "0,0,0,0,3,1,0,0,0");
    for (size_t i = 1; i < rows.size(); ++i) {
        const std::vector<double> f = fields(rows[i]);
        ASSERT_EQ(f.size(), 9u) << rows[i];
        EXPECT_EQ(f[0], double(i - 1));
        EXPECT_DOUBLE_EQ(f[1], (i - 1) / 24.0);
        // The orbit keeps the radius; enough digits are printed to see it to 1e-12.
        EXPECT_NEAR(std::hypot(f[2], f[3], f[4]), 3.0, 1e-12);
        EXPECT_NEAR(f[5] * f[5] + f[6] * f[6] + f[7] * f[7] + f[8] * f[8], 1.0, 1e-12);
    }
    // Frame 30 is a quarter turn about +Y: at (3, 0, 0), half-angle 45° about Y.
    const std::vector<double> f30 = fields(rows[31]);
    EXPECT_NEAR(f30[2], 3.0, 1e-12);
    EXPECT_NEAR(f30[4], 0.0, 1e-12);
    EXPECT_NEAR(f30[5], std::sqrt(0.5), 1e-12);
    EXPECT_NEAR(f30[7], std::sqrt(0.5), 1e-12);
}

TEST(PathCommand, FramesOptionSelectsRows) {
    const std::string file = "'" + kSource + "/camera_paths/blog_orbit_y.json'";
    ProcessResult r = run_orbitrace("path " + file + " --frames 3-5");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::vector<std::string> rows = lines(r.out);
    ASSERT_EQ(rows.size(), 4u);
    EXPECT_EQ(rows[1].substr(0, 2), "3,");
    EXPECT_EQ(rows[3].substr(0, 2), "5,");

    r = run_orbitrace("path " + file + " --frames 0-119:40");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    rows = lines(r.out);
    ASSERT_EQ(rows.size(), 4u);
    EXPECT_EQ(rows[3].substr(0, 3), "80,");

    r = run_orbitrace("path " + file + " --frames 7");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(lines(r.out).size(), 2u);
}

TEST(PathCommand, BadFramesExitTwo) {
    const ProcessResult r =
        run_orbitrace("path '" + kSource + "/camera_paths/blog_orbit_y.json' --frames 5-3");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(r.err,
              "orbitrace: error: --frames: range runs backwards; expected A-B, A-B:STEP or K with "
              "0 <= A <= B <= 119 and STEP >= 1, found \"5-3\"\n");
}

TEST(PathCommand, BadFileExitsTwoWithTheMessage) {
    const std::filesystem::path bad = std::filesystem::temp_directory_path() /
                                      ("bad_path_" + std::to_string(::getpid()) + ".json");
    {
        std::ofstream out(bad);
        out << R"({"frames": 10, "fps": 24, "camera": {"position": [0,0,3], "look_at": [0,0,0]},)"
            << R"( "moves": [{"type": "spin", "axis": [0,0,0], "deg_per_frame": 1, "frame": "world"}]})";
    }
    const ProcessResult r = run_orbitrace("path '" + bad.string() + "'");
    std::filesystem::remove(bad);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(
        r.err,
        "orbitrace: error: " + bad.string() +
            ":/moves/0/axis: zero-length vector; expected a non-zero direction, found [0,0,0]\n");

    const ProcessResult missing = run_orbitrace("path /nonexistent/path.json");
    EXPECT_EQ(missing.exit_code, 2);
    EXPECT_EQ(missing.err,
              "orbitrace: error: /nonexistent/path.json: cannot open camera path file; "
              "expected a readable JSON file\n");
}

}  // namespace
