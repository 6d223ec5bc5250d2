// Reports of a `golden check` run for CI systems and people: JUnit XML (GitLab, Jenkins and
// GitHub test reporters read it), JSON with the same content for scripts, and an HTML folder with
// expected, actual and false-colour diff images side by side.
#pragma once

#include "golden/golden.h"

#include <filesystem>
#include <string>
#include <vector>

namespace orbitrace {

struct GoldenFrameResult {
    int frame = 0;
    GoldenVerdict verdict;
    double seconds = 0.0;             // render and comparison
    std::filesystem::path reference;  // the reference EXR
    double flip = 0.0;                // mean LDR-FLIP of actual against expected (reports only)
    GoldenArtifacts images;           // previews for the HTML report (empty without one)
};

struct GoldenCaseResult {
    const GoldenCase* c = nullptr;
    std::vector<GoldenFrameResult> frames;
    double seconds = 0.0;
    bool pass = true;
    std::string command;              // reproduces this case alone
};

struct GoldenRun {
    std::filesystem::path manifest;
    std::vector<GoldenCaseResult> cases;
    double seconds = 0.0;
};

// "rmse/4 0.0031 <= 0.007" style summaries; "not checked" for outliers without thresholds.
std::string describe_metric(const GoldenCase& c, const GoldenVerdict& v);
std::string describe_outliers(const GoldenCase& c, const GoldenVerdict& v);

// Each writes `file` (its folder must exist; InputError naming the file otherwise).
void write_golden_junit(const std::filesystem::path& file, const GoldenRun& run);
void write_golden_json(const std::filesystem::path& file, const GoldenRun& run);
// index.html refers to the images by their names relative to its folder, where they must be.
void write_golden_html(const std::filesystem::path& file, const GoldenRun& run);

// &, <, >, " and ' as entities; other control characters, which XML 1.0 forbids even escaped,
// become '?'. In attribute values newlines and tabs are escaped too (else they read as spaces).
std::string xml_escape(const std::string& s, bool attribute = true);

}  // namespace orbitrace
