// Golden-image regression checks: a manifest (DIR/golden.json, format in the README, "Golden-frame tests") lists
// render cases with tolerances measured from seed-to-seed noise; each frame's reference is
// DIR/<name>_<frame>.exr. Rendering is the caller's (`orbitrace golden` reuses the render
// command's setup); this module parses the manifest, judges a frame and writes failure artifacts.
#pragma once

#include "core/math.h"
#include "imageio/diff.h"
#include "imageio/exr.h"
#include "imageio/image.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace orbitrace {

enum class GoldenMetric { rmse, relmse, mae, max };
const char* to_string(GoldenMetric metric);
double metric_value(const DiffStats& stats, GoldenMetric metric);

// A frame passes when metric <= threshold and at most fail_percent of its pixels have a channel
// differing by more than pixel_threshold (the second test catches small, local changes that a
// whole-image mean dilutes). The metric is taken after averaging blocks of downsample x
// downsample pixels: that divides the Monte Carlo noise by about downsample while a changed
// colour or a moved object keeps its error, so the threshold can be tighter. Outliers are counted
// at full resolution.
struct GoldenThresholds {
    GoldenMetric metric = GoldenMetric::rmse;
    int downsample = 1;
    double threshold = 0.0;
    double pixel_threshold = 0.0;
    double fail_percent = 100.0;
    bool check_outliers = false;   // pixel_threshold and fail_percent were given
};

// What tools/measure_golden_noise.sh measured between two renders with different seeds, one
// value per frame of the case; thresholds are `margin` times the largest. Documentation only:
// the check prints it next to each result.
struct GoldenNoise {
    std::vector<uint32_t> seeds;          // the two seeds compared
    double margin = 0.0;                  // threshold / largest noise value
    std::vector<double> value;            // the case's metric, per frame
    std::vector<double> percent_over;     // % of pixels over pixel_threshold, per frame
};

struct GoldenCase {
    std::string name;                     // [A-Za-z0-9_-]+, unique; references <name>_<frame>.exr
    std::string description;              // why the case exists, what it covers
    std::filesystem::path scene;          // resolved against the manifest's folder
    std::filesystem::path path;           // camera-path JSON, resolved; empty: fixed camera
    std::vector<int> frames{0};           // frames of the path (just {0} without one)
    std::optional<dvec3> camera_pos;      // fixed camera; neither it nor path: the glTF camera
    std::optional<dquat> camera_quat;     // camera-to-world (camera_rotation); default looks at the scene centre
    double yfov_deg = 0.0;                // 0 = from the path / glTF camera / 40 deg
    int width = 0;
    int height = 0;
    int spp = 0;
    uint32_t seed = 0;
    int max_depth = 8;
    std::string env;                      // "R,G,B", or an image file resolved against the manifest
    GoldenThresholds thresholds;
    std::optional<GoldenNoise> noise;
};

struct GoldenManifest {
    std::filesystem::path file;           // DIR/golden.json
    std::filesystem::path dir;            // where the references are
    std::string description;
    std::vector<GoldenCase> cases;
    std::vector<std::string> warnings;    // deprecated keys, each naming its place
};

// `location` is a manifest file or a folder holding golden.json. Throws InputError naming the
// file and JSON pointer of the first problem: unknown keys, wrong types, missing keys, bad values.
GoldenManifest load_golden_manifest(const std::filesystem::path& location);
GoldenManifest parse_golden_manifest(const std::string& json_text, const std::filesystem::path& file);

// "<name>_<frame>", the stem of the reference and of the failure artifacts.
std::string golden_stem(const GoldenCase& c, int frame);
std::filesystem::path golden_reference(const std::filesystem::path& dir, const GoldenCase& c, int frame);

// The R, G, B channels of an EXR's main layer (read_exr orders them first).
Image rgb_of(const ExrImage& exr);

// Means of factor x factor blocks (partial blocks at the right and bottom edges included).
Image box_downsample(const Image& image, int factor);

struct GoldenVerdict {
    DiffStats stats;                      // at full resolution
    double value = 0.0;                   // the case's metric, after downsampling
    double percent_over = 0.0;            // % of pixels over pixel_threshold
    bool pass = false;
    std::string failure;                  // why not, e.g. "rmse 0.031 > threshold 0.012"
};

// Throws std::invalid_argument if the images differ in size or channels.
GoldenVerdict judge_golden_frame(const Image& actual, const Image& expected, const GoldenThresholds& t);

struct GoldenArtifacts {
    std::filesystem::path actual_exr, expected_png, actual_png, diff_png;
};

// The files write_golden_failure writes for `stem` (whether they exist or not), so a check can
// remove what an earlier failure left: a case that passes has no artifacts.
std::vector<std::filesystem::path> golden_failure_files(const std::filesystem::path& out_dir, const std::string& stem);

// <stem>.expected.png, <stem>.actual.png and <stem>.diff.png into out_dir (which must exist),
// tone-mapped and coloured as write_golden_failure does; actual_exr stays empty.
GoldenArtifacts write_golden_previews(const std::filesystem::path& out_dir, const std::string& stem,
                                      const Image& actual_rgb, const Image& expected, const GoldenThresholds& t);

// Writes <stem>.actual.exr (the full frame, float), <stem>.expected.png and <stem>.actual.png
// (tonemap_srgb previews, exposure 0) and <stem>.diff.png (false colour, brightest at
// 4x pixel_threshold, or at the largest error without one) into out_dir, creating it.
// InputError if it cannot be written.
GoldenArtifacts write_golden_failure(const std::filesystem::path& out_dir, const std::string& stem,
                                     const ExrImage& actual, const Image& expected, const GoldenThresholds& t);

}  // namespace orbitrace
