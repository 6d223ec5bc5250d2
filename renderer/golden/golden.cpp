#include "golden/golden.h"

#include "camera/camera.h"
#include "core/json_input.h"
#include "core/error.h"
#include "core/numbers.h"
#include "imageio/preview.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>

namespace orbitrace {

namespace fs = std::filesystem;
using namespace json_input;  // strict JSON with JSON-pointer errors, shared with camera paths

namespace {

double read_non_negative(const Node& n) {
    const double x = read_number(n, "a number >= 0");
    if (x < 0.0) throw n.error("negative value", "a number >= 0");
    return x;
}

int read_int(const Node& n, int lo, int hi, const std::string& expected) {
    if (!n.value.is_number_integer()) throw n.error("wrong type", expected);
    const int64_t v = n.value.get<int64_t>();
    if (v < lo || v > hi) throw n.error("out of range", expected);
    return int(v);
}

std::string read_string(const Node& n, const std::string& expected) {
    if (!n.value.is_string()) throw n.error("wrong type", expected);
    return n.value.get<std::string>();
}

std::vector<double> read_numbers(const Node& n, size_t count, const std::string& expected) {
    if (!n.value.is_array() || n.value.size() != count) throw n.error("wrong type", expected);
    std::vector<double> out;
    for (size_t i = 0; i < count; ++i) out.push_back(read_number(n.element(i)));
    return out;
}

// Relative file names are relative to the manifest's folder; the file must exist.
fs::path read_file_name(const Node& n, const fs::path& base, const std::string& expected) {
    const std::string s = read_string(n, expected);
    if (s.empty()) throw n.error("empty file name", expected);
    const fs::path p = fs::path(s).is_absolute() ? fs::path(s) : (base / s).lexically_normal();
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) throw input_error(n.where(), "file not found", expected, "'" + p.string() + "'");
    return p;
}

GoldenNoise read_noise(const Node& n, size_t frames) {
    if (!n.value.is_object()) throw n.error("wrong type", "an object with seeds, margin, value and percent_over");
    check_keys(n, {"seeds", "margin", "value", "percent_over"});
    GoldenNoise noise;
    const Node seeds = required(n, "seeds", "an array of the 2 seeds compared");
    if (!seeds.value.is_array() || seeds.value.size() != 2) throw seeds.error("wrong type", "an array of the 2 seeds compared");
    for (size_t i = 0; i < 2; ++i)
        noise.seeds.push_back(uint32_t(read_int(seeds.element(i), 0, INT32_MAX, "a seed (integer >= 0)")));
    noise.margin = read_non_negative(required(n, "margin", "threshold / measured noise, e.g. 1.5"));
    const std::string per_frame = "an array of " + std::to_string(frames) + " numbers, one per frame";
    noise.value = read_numbers(required(n, "value", per_frame), frames, per_frame);
    if (n.has("percent_over")) noise.percent_over = read_numbers(n.child("percent_over"), frames, per_frame);
    return noise;
}

GoldenCase read_case(const Node& n, const fs::path& base, std::vector<std::string>& warnings) {
    if (!n.value.is_object()) throw n.error("wrong type", "an object describing one golden case");
    check_keys(n, {"name", "description", "scene", "path", "frames", "camera_pos", "camera_rotation", "camera_quat_wxyz", "yfov_deg",
                   "width", "height", "spp", "seed", "max_depth", "env", "metric", "downsample", "threshold",
                   "pixel_threshold", "fail_percent", "noise"});
    GoldenCase c;
    const Node name = required(n, "name", "a name of letters, digits, '_' and '-'");
    c.name = read_string(name, "a name of letters, digits, '_' and '-'");
    if (c.name.empty() || c.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") !=
                              std::string::npos)
        throw name.error("invalid case name", "letters, digits, '_' and '-' only (it names files)");
    if (n.has("description")) c.description = read_string(n.child("description"), "a string");
    c.scene = read_file_name(required(n, "scene", "a glTF file relative to the manifest"), base,
                             "a glTF file relative to the manifest");
    if (n.has("path")) c.path = read_file_name(n.child("path"), base, "a camera-path JSON file relative to the manifest");
    if (n.has("frames")) {
        const Node f = n.child("frames");
        const std::string expected = "a non-empty array of distinct frame numbers >= 0";
        if (!f.value.is_array() || f.value.empty()) throw f.error("wrong type", expected);
        c.frames.clear();
        for (size_t i = 0; i < f.value.size(); ++i) {
            const int frame = read_int(f.element(i), 0, 1'000'000, expected);
            if (std::find(c.frames.begin(), c.frames.end(), frame) != c.frames.end())
                throw f.element(i).error("duplicate frame", expected);
            c.frames.push_back(frame);
        }
        if (c.path.empty() && c.frames != std::vector<int>{0})
            throw f.error("frames without a camera path", "\"path\" to take the frames from, or no \"frames\"");
    } else if (!c.path.empty()) {
        throw input_error(n.where(), "missing key \"frames\"", "the frames of the path to check, e.g. [0, 51, 102]");
    }
    if (n.has("camera_pos")) {
        if (!c.path.empty())
            throw input_error(n.where("camera_pos"), "given together with \"path\"", "either a path or a fixed camera");
        const auto p = read_numbers(n.child("camera_pos"), 3, "an array of 3 numbers [x, y, z]");
        c.camera_pos = dvec3(p[0], p[1], p[2]);
    }
    // camera_rotation is [x, y, z, w], the order of glTF, path files and --camera-rotation.
    // camera_quat_wxyz, the older [w, x, y, z] key, is read for one more release with a warning.
    if (n.has("camera_rotation") && n.has("camera_quat_wxyz"))
        throw input_error(n.where("camera_quat_wxyz"), "given together with \"camera_rotation\"", "\"camera_rotation\" alone");
    if (n.has("camera_rotation") || n.has("camera_quat_wxyz")) {
        const bool old_key = n.has("camera_quat_wxyz");
        const Node q = n.child(old_key ? "camera_quat_wxyz" : "camera_rotation");
        if (!c.camera_pos) throw input_error(q.where(), "given without \"camera_pos\"", "\"camera_pos\" as well");
        const auto v = read_numbers(q, 4, old_key ? "an array of 4 numbers [w, x, y, z]" : "an array of 4 numbers [x, y, z, w]");
        const dquat quat = old_key ? dquat(v[0], v[1], v[2], v[3]) : quat_from_xyzw({v[0], v[1], v[2], v[3]});
        c.camera_quat = checked_unit_quaternion(quat, q.where());
        if (old_key)
            warnings.push_back(q.where() + ": \"camera_quat_wxyz\" [w, x, y, z] is deprecated; write \"camera_rotation\": [" +
                               format_number(v[1], 9) + ", " + format_number(v[2], 9) + ", " + format_number(v[3], 9) + ", " +
                               format_number(v[0], 9) + "] ([x, y, z, w], as path files and --camera-rotation)");
    }
    if (n.has("yfov_deg")) {
        const Node y = n.child("yfov_deg");
        c.yfov_deg = read_number(y, "degrees in (0, 180)");
        if (!(c.yfov_deg > 0.0 && c.yfov_deg < 180.0)) throw y.error("field of view out of range", "degrees in (0, 180)");
    }
    // Golden renders are tiny by design (README, "Golden-frame tests"); the limits catch typos like 9600.
    c.width = read_int(required(n, "width", "pixels, 1 to 1024"), 1, 1024, "pixels, 1 to 1024");
    c.height = read_int(required(n, "height", "pixels, 1 to 1024"), 1, 1024, "pixels, 1 to 1024");
    c.spp = read_int(required(n, "spp", "samples per pixel, 1 to 4096"), 1, 4096, "samples per pixel, 1 to 4096");
    if (n.has("seed")) c.seed = uint32_t(read_int(n.child("seed"), 0, INT32_MAX, "an integer >= 0"));
    if (n.has("max_depth")) c.max_depth = read_int(n.child("max_depth"), 0, 1000, "an integer in [0, 1000]");
    if (n.has("env")) {
        const Node e = n.child("env");
        const std::string expected = "[R, G, B] radiance, one grey value, or an image file relative to the manifest";
        if (e.value.is_string()) {
            c.env = read_file_name(e, base, expected).string();
        } else {
            const std::vector<double> v = e.value.is_number() ? std::vector<double>{read_number(e, expected)}
                                                              : read_numbers(e, 3, expected);
            for (size_t i = 0; i < v.size(); ++i) {
                if (v[i] < 0.0) throw e.error("negative radiance", expected);
                c.env += (i ? "," : "") + format_number(v[i], 9);
            }
        }
    }
    const Node metric = required(n, "metric", "one of rmse, relmse, mae, max");
    const std::string m = read_string(metric, "one of rmse, relmse, mae, max");
    if (m == "rmse") c.thresholds.metric = GoldenMetric::rmse;
    else if (m == "relmse") c.thresholds.metric = GoldenMetric::relmse;
    else if (m == "mae") c.thresholds.metric = GoldenMetric::mae;
    else if (m == "max") c.thresholds.metric = GoldenMetric::max;
    else throw metric.error("unknown metric", "one of rmse, relmse, mae, max");
    if (n.has("downsample"))
        c.thresholds.downsample = read_int(n.child("downsample"), 1, 64, "a block size in pixels, 1 to 64");
    c.thresholds.threshold = read_non_negative(required(n, "threshold", "a number >= 0 (pass if metric <= threshold)"));
    if (n.has("pixel_threshold")) c.thresholds.pixel_threshold = read_non_negative(n.child("pixel_threshold"));
    if (n.has("fail_percent")) {
        const Node f = n.child("fail_percent");
        c.thresholds.fail_percent = read_number(f, "a percentage in [0, 100]");
        if (!(c.thresholds.fail_percent >= 0.0 && c.thresholds.fail_percent <= 100.0))
            throw f.error("out of range", "a percentage in [0, 100]");
    }
    c.thresholds.check_outliers = n.has("fail_percent") && n.has("pixel_threshold");
    if (n.has("fail_percent") != n.has("pixel_threshold"))
        throw input_error(n.where(), std::string("\"") + (n.has("fail_percent") ? "fail_percent" : "pixel_threshold") +
                                         "\" given alone", "pixel_threshold and fail_percent together");
    if (n.has("noise")) c.noise = read_noise(n.child("noise"), c.frames.size());
    return c;
}

}  // namespace

const char* to_string(GoldenMetric metric) {
    switch (metric) {
    case GoldenMetric::rmse: return "rmse";
    case GoldenMetric::relmse: return "relmse";
    case GoldenMetric::mae: return "mae";
    case GoldenMetric::max: return "max";
    }
    return "?";
}

double metric_value(const DiffStats& s, GoldenMetric metric) {
    switch (metric) {
    case GoldenMetric::rmse: return s.rmse;
    case GoldenMetric::relmse: return s.relmse;
    case GoldenMetric::mae: return s.mae;
    case GoldenMetric::max: return s.max_error;
    }
    return s.rmse;
}

GoldenManifest parse_golden_manifest(const std::string& text, const fs::path& file) {
    const std::string name = file.string();
    const json root = parse_json(text, name);
    const Node n{root, "", name};
    if (!root.is_object()) throw n.error("wrong type", "an object with \"cases\"");
    check_keys(n, {"description", "cases"});
    GoldenManifest m;
    m.file = file;
    m.dir = file.parent_path();
    if (n.has("description")) m.description = read_string(n.child("description"), "a string");
    const Node cases = required(n, "cases", "an array of golden cases");
    if (!cases.value.is_array() || cases.value.empty()) throw cases.error("wrong type", "a non-empty array of golden cases");
    std::set<std::string> names;
    for (size_t i = 0; i < cases.value.size(); ++i) {
        m.cases.push_back(read_case(cases.element(i), m.dir, m.warnings));
        if (!names.insert(m.cases.back().name).second)
            throw cases.element(i).child("name").error("duplicate case name", "a name used by one case only");
    }
    return m;
}

GoldenManifest load_golden_manifest(const fs::path& location) {
    std::error_code ec;
    const fs::path file = fs::is_directory(location, ec) ? location / "golden.json" : location;
    if (!fs::is_regular_file(file, ec))
        throw input_error(file.string(), "golden manifest not found",
                          "a folder with golden.json or a manifest file (README: Golden-frame tests)");
    std::ifstream in(file);
    std::stringstream ss;
    ss << in.rdbuf();
    if (!in) throw input_error(file.string(), "cannot read the golden manifest");
    return parse_golden_manifest(ss.str(), file);
}

std::string golden_stem(const GoldenCase& c, int frame) { return c.name + "_" + std::to_string(frame); }

fs::path golden_reference(const fs::path& dir, const GoldenCase& c, int frame) {
    return dir / (golden_stem(c, frame) + ".exr");
}

Image rgb_of(const ExrImage& exr) {
    Image img;
    img.width = exr.width;
    img.height = exr.height;
    img.channels = 3;
    const ExrLayer* main = exr.find_layer("");
    if (!main || main->channels.size() < 3 || main->channels[0] != "R" || main->channels[1] != "G" ||
        main->channels[2] != "B")
        throw std::invalid_argument("rgb_of: the image has no R, G, B main layer");
    const size_t stride = main->channels.size();
    img.pixels.resize(size_t(img.width) * img.height * 3);
    for (size_t p = 0; p < size_t(img.width) * img.height; ++p)
        for (size_t c = 0; c < 3; ++c) img.pixels[p * 3 + c] = main->pixels[p * stride + c];
    return img;
}

Image box_downsample(const Image& image, int factor) {
    if (factor <= 1) return image;
    Image out;
    out.width = (image.width + factor - 1) / factor;
    out.height = (image.height + factor - 1) / factor;
    out.channels = image.channels;
    out.pixels.assign(size_t(out.width) * out.height * out.channels, 0.0f);
    for (int by = 0; by < out.height; ++by)
        for (int bx = 0; bx < out.width; ++bx) {
            const int x1 = std::min(image.width, (bx + 1) * factor), y1 = std::min(image.height, (by + 1) * factor);
            const int count = (x1 - bx * factor) * (y1 - by * factor);
            for (int c = 0; c < image.channels; ++c) {
                double sum = 0.0;  // double: a NaN still propagates, and rounding stays out of the noise
                for (int y = by * factor; y < y1; ++y)
                    for (int x = bx * factor; x < x1; ++x) sum += image.at(x, y, c);
                out.pixels[(size_t(by) * out.width + bx) * out.channels + c] = float(sum / count);
            }
        }
    return out;
}

GoldenVerdict judge_golden_frame(const Image& actual, const Image& expected, const GoldenThresholds& t) {
    GoldenVerdict v;
    v.stats = compare_images(actual, expected, t.pixel_threshold);
    v.value = t.downsample > 1 ? metric_value(compare_images(box_downsample(actual, t.downsample),
                                                             box_downsample(expected, t.downsample), 0.0),
                                              t.metric)
                               : metric_value(v.stats, t.metric);
    v.percent_over = 100.0 * v.stats.fraction_over;
    char buf[160];
    if (!(v.value <= t.threshold)) {  // NaN fails too
        std::snprintf(buf, sizeof buf, "%s %.4g > threshold %.4g", to_string(t.metric), v.value, t.threshold);
        v.failure = buf;
    } else if (v.percent_over > t.fail_percent) {
        std::snprintf(buf, sizeof buf, "%.3g%% of pixels differ by more than %.4g (allowed %.3g%%)", v.percent_over,
                      t.pixel_threshold, t.fail_percent);
        v.failure = buf;
    }
    v.pass = v.failure.empty();
    return v;
}

std::vector<fs::path> golden_failure_files(const fs::path& out_dir, const std::string& stem) {
    std::vector<fs::path> out;
    for (const char* suffix : {".actual.exr", ".expected.png", ".actual.png", ".diff.png"})
        out.push_back(out_dir / (stem + suffix));
    return out;
}

GoldenArtifacts write_golden_previews(const fs::path& out_dir, const std::string& stem, const Image& actual_rgb,
                                      const Image& expected, const GoldenThresholds& t) {
    GoldenArtifacts a;
    a.expected_png = out_dir / (stem + ".expected.png");
    a.actual_png = out_dir / (stem + ".actual.png");
    a.diff_png = out_dir / (stem + ".diff.png");
    write_png(a.expected_png, tonemap_srgb(expected, 0.0));
    write_png(a.actual_png, tonemap_srgb(actual_rgb, 0.0));
    write_diff_png(a.diff_png, actual_rgb, expected, 4.0 * t.pixel_threshold);
    return a;
}

GoldenArtifacts write_golden_failure(const fs::path& out_dir, const std::string& stem, const ExrImage& actual,
                                     const Image& expected, const GoldenThresholds& t) {
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (!fs::is_directory(out_dir, ec))
        throw input_error(out_dir.string(), "cannot create the failure folder", "a folder you may write to");
    const Image actual_rgb = rgb_of(actual);
    GoldenArtifacts a = write_golden_previews(out_dir, stem, actual_rgb, expected, t);
    a.actual_exr = out_dir / (stem + ".actual.exr");
    write_exr(a.actual_exr, actual, ExrPixelType::float32, ExrCompression::zip);
    return a;
}

}  // namespace orbitrace
