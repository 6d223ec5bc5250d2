// The README's "Keeping goldens of your own scenes in your CI" steps, run as written: the shell
// block between <!-- golden-steps --> and <!-- /golden-steps --> becomes a script, run with
// bash -e in a fresh folder holding a copy of scenes/ and build/orbitrace (this build's binary),
// as a new user would from the top of a checkout. A step the README promises and orbitrace no
// longer does fails here.
#include "golden/golden.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_util.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace orbitrace {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string read_text(const fs::path& file) {
    std::ifstream in(file);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// The commands inside the ```sh fence between the markers.
std::string golden_steps() {
    const std::string readme = read_text(fs::path(test::kSourceDir) / "README.md");
    const size_t begin = readme.find("<!-- golden-steps -->");
    const size_t end = readme.find("<!-- /golden-steps -->");
    if (begin == std::string::npos || end == std::string::npos || end < begin) return "";
    const std::string section = readme.substr(begin, end - begin);
    const size_t open = section.find("```sh\n");
    const size_t close = section.rfind("```");
    if (open == std::string::npos || close <= open) return "";
    return section.substr(open + 6, close - open - 6);
}

TEST(ReadmeGoldenSteps, RunVerbatimOnAFreshCopy) {
    const std::string steps = golden_steps();
    ASSERT_FALSE(steps.empty()) << "README.md lost its golden-steps markers or their ```sh block";
    const fs::path dir = test::fresh_dir("readme-golden-steps");
    fs::copy(fs::path(test::kSourceDir) / "scenes", dir / "scenes", fs::copy_options::recursive);
    fs::create_directories(dir / "build");
    fs::create_symlink(ORBITRACE_BINARY, dir / "build" / "orbitrace");
    std::ofstream(dir / "steps.sh") << steps;

    const test::ProcessResult r = test::run_command("bash -e steps.sh", dir);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;

    // What the steps promise: references, a manifest with measured thresholds that check
    // accepts (it just passed), a preview, a JUnit file and an HTML report.
    EXPECT_TRUE(fs::is_regular_file(dir / "goldens" / "cornell_0.exr"));
    EXPECT_TRUE(fs::is_regular_file(dir / "cornell_0.png"));
    const GoldenManifest m = load_golden_manifest(dir / "goldens");
    ASSERT_EQ(m.cases.size(), 1u);
    EXPECT_GT(m.cases[0].thresholds.threshold, 0.0) << "measure wrote no threshold";
    EXPECT_LE(m.cases[0].thresholds.fail_percent, 100.0);
    ASSERT_TRUE(m.cases[0].noise.has_value());
    EXPECT_THAT(r.out, HasSubstr("PASS cornell"));
    EXPECT_THAT(r.out, HasSubstr("golden check: all 1 frames passed"));
    EXPECT_THAT(read_text(dir / "goldens" / "junit.xml"), HasSubstr("<testcase name=\"cornell\""));
    EXPECT_TRUE(fs::is_regular_file(dir / "goldens" / "report" / "index.html"));
    EXPECT_TRUE(fs::is_regular_file(dir / "goldens" / "report" / "cornell_0.diff.png"));
}

}  // namespace
}  // namespace orbitrace
