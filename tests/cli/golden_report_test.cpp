// `orbitrace golden check --junit/--json/--html`: a folder with one deliberately broken reference
// gives exit 1, a JUnit file (parsed by Python's XML parser, as a CI would) whose only <failure> is
// that case, JSON with the same content, and an HTML report whose images exist and which headless
// Chromium renders with the images showing. Also: stale failure artifacts go away once a case
// passes, and outliers without thresholds read "not checked".
#include "imageio/exr.h"
#include "imageio/image.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_util.h"

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <tuple>

namespace orbitrace {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::quoted;
using test::run_command;
using test::run_orbitrace;

std::string read_text(const fs::path& file) {
    std::ifstream in(file);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

class GoldenReport : public ::testing::Test {
protected:
    // Two cases rendering the same Cornell box: "box_ok" and "box_broken", whose reference is
    // then darkened to half. The same seed renders bit-identical frames, so only the half-float
    // rounding of the references separates a fresh render from box_ok's reference.
    void SetUp() override {
        m_dir = test::fresh_dir("golden-report");
        const std::string scene = (fs::path(test::kSourceDir) / "scenes" / "cornell_box.gltf").string();
        nlohmann::json cases = nlohmann::json::array();
        for (const char* name : {"box_ok", "box_broken"})
            cases.push_back({{"name", name},
                             {"description", "Cornell box <\"small\" & quick>"},
                             {"scene", scene},
                             {"width", 24},
                             {"height", 18},
                             {"spp", 8},
                             {"metric", "relmse"},
                             {"threshold", 0.001},
                             {"pixel_threshold", 0.2},
                             {"fail_percent", 1.0}});
        std::ofstream(m_dir / "golden.json") << nlohmann::json{{"cases", cases}}.dump(2);
        const test::ProcessResult u = run_orbitrace(m_dir, "golden update . -q");
        ASSERT_EQ(u.exit_code, 0) << u.out << u.err;
        ExrImage broken = read_exr(m_dir / "box_broken_0.exr");
        for (float& v : broken.layers[0].pixels) v *= 0.5f;
        write_exr(m_dir / "box_broken_0.exr", broken, ExrPixelType::float32, ExrCompression::zip);
    }

    fs::path m_dir;
};

TEST_F(GoldenReport, OneBrokenReferenceIsTheOnlyFailureInEveryReport) {
    const test::ProcessResult r =
        run_orbitrace(m_dir, "golden check . --junit junit.xml --json results.json --html report/index.html");
    ASSERT_EQ(r.exit_code, 1) << r.out << r.err;
    EXPECT_THAT(r.out, HasSubstr("PASS box_ok"));
    EXPECT_THAT(r.out, HasSubstr("FAIL box_broken"));

    // JUnit, through a real XML parser: one testcase per case, a failure only for box_broken.
    const std::string script =
        "import sys, xml.etree.ElementTree as ET\n"
        "root = ET.parse(sys.argv[1]).getroot()\n"
        "for tc in root.iter('testcase'):\n"
        "    f = tc.find('failure')\n"
        "    print(tc.get('name'), float(tc.get('time')) > 0, 'ok' if f is None else 'FAILURE ' + f.get('message'))\n"
        "print('suites', root.tag, root.get('tests'), root.get('failures'))\n";
    std::ofstream(m_dir / "parse.py") << script;
    const test::ProcessResult p = run_command("python3 parse.py junit.xml", m_dir);
    ASSERT_EQ(p.exit_code, 0) << p.err;
    EXPECT_THAT(p.out, HasSubstr("box_ok True ok\n"));
    EXPECT_THAT(p.out, ::testing::MatchesRegex(
        "box_ok True ok\nbox_broken True FAILURE frame 0: relmse [0-9.e+-]+ > threshold 0.001\nsuites testsuites 2 1\n"));

    // JSON: the same verdicts and numbers.
    const nlohmann::json j = nlohmann::json::parse(read_text(m_dir / "results.json"));
    EXPECT_EQ(j["cases_total"], 2);
    EXPECT_EQ(j["cases_failed"], 1);
    EXPECT_EQ(j["cases"][0]["name"], "box_ok");
    EXPECT_EQ(j["cases"][0]["pass"], true);
    EXPECT_EQ(j["cases"][1]["pass"], false);
    EXPECT_GT(j["cases"][1]["frames"][0]["value"].get<double>(), 0.001);
    EXPECT_EQ(j["cases"][1]["frames"][0]["threshold"], 0.001);
    EXPECT_LT(j["cases"][0]["frames"][0]["flip"].get<double>(), 0.01) << "half rounding only";
    EXPECT_GT(j["cases"][1]["frames"][0]["flip"].get<double>(), 0.05) << "a reference at half brightness";
    EXPECT_THAT(j["cases"][1]["command"].get<std::string>(), HasSubstr("golden check"));
    EXPECT_THAT(j["cases"][1]["command"].get<std::string>(), HasSubstr("--case box_broken"));

    // HTML: every image it shows exists, 3 per frame, and text is escaped.
    const std::string html = read_text(m_dir / "report" / "index.html");
    std::set<std::string> images;
    const std::regex img("<img src=\"([^\"]+)\"");
    for (auto it = std::sregex_iterator(html.begin(), html.end(), img); it != std::sregex_iterator(); ++it) {
        const std::string name = (*it)[1];
        images.insert(name);
        EXPECT_TRUE(fs::is_regular_file(m_dir / "report" / name)) << name;
        EXPECT_EQ(read_image(m_dir / "report" / name).width, 24) << name;
    }
    EXPECT_EQ(images.size(), 6u);
    EXPECT_THAT(html, HasSubstr("Cornell box &lt;&quot;small&quot; &amp; quick&gt;"));
    EXPECT_THAT(html, HasSubstr("--case box_broken"));
    EXPECT_THAT(html, HasSubstr("<section class=\"fail\">"));
}

// Distinct 8-bit colours of an image (channels 0-2).
size_t distinct_colours(const Image& image) {
    std::set<std::tuple<int, int, int>> colours;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            colours.insert({int(image.at(x, y, 0) * 255 + 0.5f), int(image.at(x, y, 1) * 255 + 0.5f),
                            int(image.at(x, y, 2) * 255 + 0.5f)});
    return colours.size();
}

TEST_F(GoldenReport, ChromiumRendersTheHtmlReportWithItsImages) {
    ASSERT_EQ(run_orbitrace(m_dir, "golden check . --html report/index.html").exit_code, 1);
    // tools/install_deps.sh installs chromium; a missing browser is a broken setup, not a skip.
    const fs::path profile = m_dir / "chromium-profile";
    const std::string cmd = "timeout 120 chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
                            "--disable-background-networking --disable-component-update --disable-sync "
                            "--user-data-dir=" + quoted(profile.string()) +
                            " --screenshot=shot.png --window-size=1200,900 " +
                            quoted("file://" + (m_dir / "report" / "index.html").string());
    const test::ProcessResult r = run_command(cmd, m_dir);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    ASSERT_TRUE(fs::is_regular_file(m_dir / "shot.png")) << r.err;
    const Image shot = read_image(m_dir / "shot.png");
    EXPECT_EQ(shot.width, 1200);
    EXPECT_EQ(shot.height, 900);
    // Text and page colours alone give a few dozen colours (anti-aliasing included); the
    // tone-mapped renders and the inferno diff give hundreds.
    EXPECT_GT(distinct_colours(shot), 300u);
    // A broken <img> shows as an empty frame: look for the renders' own colours, the red and
    // green walls of the box.
    bool red = false, green = false;
    for (int y = 0; y < shot.height; ++y)
        for (int x = 0; x < shot.width; ++x) {
            const float r0 = shot.at(x, y, 0), g0 = shot.at(x, y, 1), b0 = shot.at(x, y, 2);
            red = red || (r0 > 0.3f && r0 > 2 * g0 && r0 > 2 * b0);
            green = green || (g0 > 0.3f && g0 > 2 * r0 && g0 > 2 * b0);
        }
    EXPECT_TRUE(red) << "no red wall in the screenshot";
    EXPECT_TRUE(green) << "no green wall in the screenshot";
    if (::testing::Test::HasFailure()) fs::copy_file(m_dir / "shot.png", fs::temp_directory_path() / "orbitrace_report_shot.png",
                                                     fs::copy_options::overwrite_existing);
}

TEST_F(GoldenReport, StaleArtifactsGoOnceTheCasePasses) {
    ASSERT_EQ(run_orbitrace(m_dir, "golden check .").exit_code, 1);
    for (const char* suffix : {".actual.exr", ".expected.png", ".actual.png", ".diff.png"})
        EXPECT_TRUE(fs::is_regular_file(m_dir / "failures" / (std::string("box_broken_0") + suffix))) << suffix;
    std::ofstream(m_dir / "failures" / "notes.txt") << "mine";
    fs::copy_file(m_dir / "box_ok_0.exr", m_dir / "box_broken_0.exr", fs::copy_options::overwrite_existing);
    const test::ProcessResult r = run_orbitrace(m_dir, "golden check .");
    ASSERT_EQ(r.exit_code, 0) << r.out;
    for (const char* suffix : {".actual.exr", ".expected.png", ".actual.png", ".diff.png"})
        EXPECT_FALSE(fs::exists(m_dir / "failures" / (std::string("box_broken_0") + suffix))) << suffix;
    EXPECT_TRUE(fs::exists(m_dir / "failures" / "notes.txt")) << "only the case's own artifacts are removed";
}

TEST_F(GoldenReport, OutliersWithoutThresholdsReadNotChecked) {
    nlohmann::json m = nlohmann::json::parse(read_text(m_dir / "golden.json"));
    m["cases"][0].erase("pixel_threshold");
    m["cases"][0].erase("fail_percent");
    std::ofstream(m_dir / "golden.json") << m.dump(2);
    const test::ProcessResult r = run_orbitrace(m_dir, "golden check . --case box_ok");
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_THAT(r.out, HasSubstr("outliers not checked"));
    EXPECT_THAT(r.out, ::testing::Not(HasSubstr("outliers 100%")));
}

TEST_F(GoldenReport, MeasureWritesAManifestCheckAccepts) {
    // The case of issue 19: no pixel_threshold, where the old script wrote fail_percent 200.
    nlohmann::json m = nlohmann::json::parse(read_text(m_dir / "golden.json"));
    m["cases"][0].erase("pixel_threshold");
    m["cases"][0].erase("fail_percent");
    std::ofstream(m_dir / "golden.json") << m.dump(2);
    const test::ProcessResult r = run_orbitrace(m_dir, "golden measure . --case box_ok --seeds 3 4");
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    const nlohmann::json after = nlohmann::json::parse(read_text(m_dir / "golden.json"));
    EXPECT_FALSE(after["cases"][0].contains("fail_percent"));
    EXPECT_GT(after["cases"][0]["threshold"].get<double>(), 0.0);
    EXPECT_EQ(after["cases"][0]["noise"]["seeds"], nlohmann::json::array({3, 4}));
    EXPECT_EQ(after["cases"][1]["threshold"], 0.001) << "cases not selected stay as they were";
    const test::ProcessResult c = run_orbitrace(m_dir, "golden check . --case box_ok --seed 5");
    EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
    EXPECT_EQ(run_orbitrace(m_dir, "golden measure . --seeds 1 1").exit_code, 2);
}

TEST_F(GoldenReport, ReportFolderMustExist) {
    const test::ProcessResult r = run_orbitrace(m_dir, "golden check . --junit nowhere/junit.xml");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr("--junit nowhere/junit.xml: the folder does not exist"));
}

}  // namespace
}  // namespace orbitrace
