// `orbitrace golden check DIR` / `update DIR` / `measure DIR`: render every case of DIR's
// golden.json in-process (the render command's validation via prepare_render, one scene load and
// BVH per case) and compare each frame with DIR/<name>_<frame>.exr, rewrite those references, or
// measure seed-to-seed noise and write the thresholds into the manifest.
// check exits 0 when every frame passes, 1 when any fails, 2 on input errors (missing manifest or
// reference), and can write JUnit, JSON and HTML reports. update is the only way references
// change, and writes them only after every frame rendered, each file atomically.
#include "cli/commands.h"
#include "sequence/sequence.h"
#include "core/error.h"
#include "core/numbers.h"
#include "output/frame_output.h"
#include "golden/golden.h"
#include "golden/golden_report.h"
#include "imageio/exr.h"
#include "imageio/flip.h"
#include "integrator/render.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <optional>
#include <string>
#include <vector>

namespace orbitrace::cli {
namespace {

namespace fs = std::filesystem;

struct GoldenArgs {
    std::string dir;                  // a folder with golden.json, or a manifest file
    std::string references;           // where the references are read / written (default: the manifest's folder)
    std::string out_dir;              // check: where failure artifacts go (default DIR/failures)
    std::vector<std::string> cases;   // only these cases (default all)
    std::optional<uint32_t> seed;     // replaces every case's seed (noise measurement, seed tolerance)
    int threads = 0;
    bool quiet = false;
    std::string junit, json, html;    // check: report files
    std::vector<uint32_t> seeds{1, 2};  // measure: the two seeds compared
    double margin = 2.0;              // measure: threshold = margin x measured noise
    double min_fail_percent = 0.5;    // measure: floor for fail_percent
    bool dry_run = false;             // measure: print, do not write the manifest
};

// The case as a sequence: prepare_sequence validates and sets it up exactly as `orbitrace
// render` would. No output: goldens are made in memory and written (or compared) here.
SequenceSpec sequence_spec_for(const GoldenManifest& m, const GoldenCase& c, const GoldenArgs& a) {
    SequenceSpec s;
    s.scene = c.scene;
    if (c.camera_pos) s.camera = FixedCamera{*c.camera_pos, c.camera_quat};
    else if (!c.path.empty()) s.camera = PathFileCamera{c.path};
    s.yfov_deg = c.yfov_deg;
    s.spp = c.spp;
    s.width = c.width;
    s.height = c.height;
    s.max_depth = c.max_depth;
    s.environment.source = parse_environment_source(c.env, m.file.string() + ": case '" + c.name + "': env");
    s.seed = a.seed.value_or(c.seed);
    s.threads = a.threads;
    s.cache_dir = texture_cache_dir({});  // $ORBITRACE_CACHE_DIR: cases reuse decoded textures
    return s;
}

std::vector<const GoldenCase*> selected_cases(const GoldenManifest& m, const GoldenArgs& a) {
    std::vector<const GoldenCase*> out;
    for (const GoldenCase& c : m.cases)
        if (a.cases.empty() || std::find(a.cases.begin(), a.cases.end(), c.name) != a.cases.end()) out.push_back(&c);
    for (const std::string& name : a.cases) {
        bool found = false;
        for (const GoldenCase& c : m.cases) found = found || c.name == name;
        if (!found) {
            std::string names;
            for (const GoldenCase& c : m.cases) names += (names.empty() ? "" : ", ") + c.name;
            throw input_error("--case " + name, "no such case in " + m.file.string(), "one of: " + names);
        }
    }
    return out;
}

// Loads the case's scene and builds its BVH once, then renders each frame and hands it over as
// a complete EXR frame (camera attributes included, render time left out so references are
// byte-stable).
template <class OnFrame>
void render_case(const GoldenManifest& m, const GoldenCase& c, const GoldenArgs& a, OnFrame&& on_frame) {
    SequenceJob job = prepare_sequence(sequence_spec_for(m, c, a), [](const std::string&) {});
    if (job.path) {
        for (int f : c.frames)
            if (f >= job.path->frame_count())
                throw input_error(m.file.string() + ": case '" + c.name + "'", "frame " + std::to_string(f) + " is beyond the path",
                                  "frames 0 to " + std::to_string(job.path->frame_count() - 1) + " of " + c.path.string());
        job.frames = c.frames;
    }
    job.scene_file = c.scene.lexically_relative(m.dir).string();
    const Renderer renderer(*job.scene, job.environment);
    for (int f : job.frames) {
        RenderStats stats;
        ExrImage image = render_frame_image(job, renderer, f, &stats);
        on_frame(f, std::move(image), stats.seconds);
    }
}

fs::path reference_dir(const GoldenManifest& m, const GoldenArgs& a) {
    if (a.references.empty()) return m.dir;
    std::error_code ec;
    if (!fs::is_directory(a.references, ec))
        throw input_error("--references " + a.references, "folder does not exist", "an existing folder");
    return a.references;
}

std::string noise_note(const GoldenCase& c, size_t frame_index) {
    if (!c.noise || frame_index >= c.noise->value.size()) return "";
    const double noise = c.noise->value[frame_index];
    char buf[96];
    if (noise > 0) std::snprintf(buf, sizeof buf, "  (seed noise %.4g, x%.3g)", noise, c.thresholds.threshold / noise);
    else std::snprintf(buf, sizeof buf, "  (seed noise 0)");
    return buf;
}

// A report's folder must exist (it is the user's choice of place); index.html's folder is made.
fs::path report_file(const std::string& flag, const std::string& value, bool make_folder) {
    if (value.empty()) return {};
    const fs::path file = fs::absolute(value);
    std::error_code ec;
    if (make_folder) fs::create_directories(file.parent_path(), ec);
    if (!fs::is_directory(file.parent_path(), ec))
        throw input_error(flag + " " + value, "the folder does not exist", "a file in an existing folder");
    if (fs::is_directory(file, ec)) throw input_error(flag + " " + value, "is a folder", "a file name");
    return file;
}

std::string reproduce_command(const GoldenManifest& m, const GoldenCase& c, const GoldenArgs& a) {
    std::string cmd = "orbitrace golden check " + shell_quoted(m.file.string()) + " --case " + c.name;
    if (!a.references.empty()) cmd += " --references " + shell_quoted(a.references);
    if (a.seed) cmd += " --seed " + std::to_string(*a.seed);
    return cmd;
}

int run_check(const GoldenArgs& a) {
    const GoldenManifest m = load_golden_manifest(a.dir);
    const std::vector<const GoldenCase*> cases = selected_cases(m, a);
    const fs::path ref_dir = reference_dir(m, a);
    const fs::path junit = report_file("--junit", a.junit, false);
    const fs::path json_file = report_file("--json", a.json, false);
    const fs::path html = report_file("--html", a.html, true);
    const std::string update_hint = "run `orbitrace golden update " + a.dir + "` to create it";
    size_t missing = 0;
    fs::path first_missing;
    for (const GoldenCase* c : cases)
        for (int f : c->frames) {
            std::error_code ec;
            if (!fs::is_regular_file(golden_reference(ref_dir, *c, f), ec) && missing++ == 0)
                first_missing = golden_reference(ref_dir, *c, f);
        }
    if (missing)
        throw input_error(first_missing.string(), "reference image missing" +
                          (missing > 1 ? " (and " + std::to_string(missing - 1) + " more)" : std::string()),
                          update_hint);

    const fs::path out_dir = a.out_dir.empty() ? m.dir / "failures" : fs::path(a.out_dir);
    // Artifacts of an earlier failure of a case checked now would outlive its passing: remove them
    // (only those of the selected frames; other files in the folder stay).
    for (const GoldenCase* c : cases)
        for (int f : c->frames)
            for (const fs::path& p : golden_failure_files(out_dir, golden_stem(*c, f))) {
                std::error_code ec;
                fs::remove(p, ec);
            }
    if (!html.empty())
        for (const GoldenCase* c : cases)
            for (int f : c->frames)
                for (const fs::path& p : golden_failure_files(html.parent_path(), golden_stem(*c, f))) {
                    std::error_code ec;
                    fs::remove(p, ec);
                }
    const auto start = std::chrono::steady_clock::now();
    int frames = 0, failed = 0;
    GoldenRun run;
    run.manifest = m.file;
    std::printf("golden check %s: %zu case(s)%s\n", m.file.string().c_str(), cases.size(),
                a.seed ? (", every seed replaced by " + std::to_string(*a.seed)).c_str() : "");
    for (const GoldenCase* c : cases) {
        size_t index = 0;
        GoldenCaseResult result;
        result.c = c;
        result.command = reproduce_command(m, *c, a);
        const auto case_start = std::chrono::steady_clock::now();
        render_case(m, *c, a, [&](int f, const ExrImage& actual, double seconds) {
            const auto compare_start = std::chrono::steady_clock::now();
            const fs::path ref = golden_reference(ref_dir, *c, f);
            const Image expected = rgb_of(read_exr(ref));
            const Image actual_rgb = rgb_of(actual);
            if (expected.width != actual_rgb.width || expected.height != actual_rgb.height)
                throw input_error(ref.string(), "reference has a different size than the case",
                                  std::to_string(c->width) + "x" + std::to_string(c->height) + " (" + update_hint + ")",
                                  std::to_string(expected.width) + "x" + std::to_string(expected.height));
            const GoldenVerdict v = judge_golden_frame(actual_rgb, expected, c->thresholds);
            ++frames;
            std::printf("%s %-28s frame %-4d %s%s  %s  %.2f s\n", v.pass ? "PASS" : "FAIL", c->name.c_str(), f,
                        describe_metric(*c, v).c_str(), noise_note(*c, index).c_str(), describe_outliers(*c, v).c_str(),
                        seconds);
            GoldenFrameResult fr{f, v, seconds, ref, flip_ldr(actual_rgb, expected).mean, {}};
            if (!v.pass) {
                ++failed;
                result.pass = false;
                std::printf("     %s\n", v.failure.c_str());
                const GoldenArtifacts art = write_golden_failure(out_dir, golden_stem(*c, f), actual, expected, c->thresholds);
                for (const fs::path* p : {&art.actual_exr, &art.expected_png, &art.actual_png, &art.diff_png})
                    std::printf("     wrote %s\n", p->string().c_str());
            }
            if (!html.empty())
                fr.images = write_golden_previews(html.parent_path(), golden_stem(*c, f), actual_rgb, expected, c->thresholds);
            fr.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - compare_start).count();
            result.frames.push_back(std::move(fr));
            std::fflush(stdout);
            ++index;
        });
        result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - case_start).count();
        run.cases.push_back(std::move(result));
    }
    const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    run.seconds = total_s;
    if (!junit.empty()) write_golden_junit(junit, run);
    if (!json_file.empty()) write_golden_json(json_file, run);
    if (!html.empty()) write_golden_html(html, run);
    for (const fs::path* p : {&junit, &json_file, &html})
        if (!p->empty()) std::printf("report %s\n", p->string().c_str());
    if (failed)
        std::printf("golden check: %d of %d frames FAILED (%.1f s); artifacts in %s; if the change is intended, "
                    "review them and run `orbitrace golden update %s`\n",
                    failed, frames, total_s, out_dir.string().c_str(), a.dir.c_str());
    else std::printf("golden check: all %d frames passed (%.1f s)\n", frames, total_s);
    std::fflush(stdout);
    return failed ? kExitCheckFailed : kExitOk;
}

int run_update(const GoldenArgs& a) {
    const GoldenManifest m = load_golden_manifest(a.dir);
    const std::vector<const GoldenCase*> cases = selected_cases(m, a);
    const fs::path ref_dir = reference_dir(m, a);
    std::error_code ec;

    // Render everything first: a failing case leaves every reference as it was.
    struct Pending {
        const GoldenCase* c;
        int frame;
        ExrImage image;
    };
    std::vector<Pending> pending;
    for (const GoldenCase* c : cases)
        render_case(m, *c, a, [&](int f, const ExrImage& img, double seconds) {
            if (!a.quiet) std::fprintf(stderr, "rendered %s frame %d in %.2f s\n", c->name.c_str(), f, seconds);
            pending.push_back({c, f, img});
        });
    for (const Pending& p : pending) {
        const fs::path file = golden_reference(ref_dir, *p.c, p.frame);
        std::string change = "new";
        if (fs::is_regular_file(file, ec)) {
            try {
                const Image old = rgb_of(read_exr(file));
                const Image now = rgb_of(p.image);
                if (old.width == now.width && old.height == now.height) {
                    const GoldenVerdict v = judge_golden_frame(now, old, p.c->thresholds);
                    char buf[96];
                    std::snprintf(buf, sizeof buf, "%s %.4g vs the old reference", to_string(p.c->thresholds.metric), v.value);
                    change = buf;
                } else {
                    change = "size changed";
                }
            } catch (const std::exception&) {
                change = "old reference unreadable";
            }
        }
        // Half keeps references small, but turns radiance above 65504 into infinity, which every
        // later check would fail on: such a frame is stored as float.
        bool fits_half = true;
        for (const ExrLayer& layer : p.image.layers)
            for (float v : layer.pixels) fits_half &= !(std::abs(v) > 65504.0f) || std::isinf(v);
        write_exr(file, p.image, fits_half ? ExrPixelType::half : ExrPixelType::float32, ExrCompression::zip);
        std::printf("wrote %s (%s%s)\n", file.string().c_str(), change.c_str(), fits_half ? "" : "; float: values beyond half's range");
    }
    std::fflush(stdout);
    return kExitOk;
}

// x rounded up to 2 significant figures: thresholds read better that way, and never drop below x.
double round_up(double x) {
    if (!(x > 0)) return 0.0;
    const double scale = std::pow(10.0, 1.0 - std::floor(std::log10(x)));
    return std::ceil(x * scale - 1e-9) / scale;
}

// Renders every selected case with two seeds and compares them with the check's own code, then
// sets threshold = margin x the largest noise of the case's frames and, for cases that count
// outliers, fail_percent = max(margin x the largest outlier share, the floor), at most 100. Cases
// without pixel_threshold keep outliers unchecked. The new manifest is parsed as `check` parses
// it before it replaces the old one, so measure never writes a manifest check rejects.
int run_measure(const GoldenArgs& a) {
    const GoldenManifest m = load_golden_manifest(a.dir);
    const std::vector<const GoldenCase*> cases = selected_cases(m, a);
    if (a.seeds.size() != 2 || a.seeds[0] == a.seeds[1])
        throw input_error("--seeds", "need two different seeds", "e.g. --seeds 1 2");
    if (!(a.margin >= 1.0)) throw input_error("--margin " + format_number(a.margin), "margin below 1", "a factor >= 1, e.g. 2");
    std::ifstream in(m.file);
    std::stringstream text;
    text << in.rdbuf();
    nlohmann::ordered_json manifest = nlohmann::ordered_json::parse(text.str());

    std::printf("| case | frame | metric | seed %u vs %u | outliers %% | threshold | fail_percent |\n|---|---|---|---|---|---|---|\n",
                a.seeds[0], a.seeds[1]);
    for (const GoldenCase* c : cases) {
        std::vector<Image> first;
        GoldenArgs seeded = a;
        seeded.seed = a.seeds[0];
        render_case(m, *c, seeded, [&](int, const ExrImage& img, double) { first.push_back(rgb_of(img)); });
        seeded.seed = a.seeds[1];
        GoldenNoise noise;
        noise.seeds = {a.seeds[0], a.seeds[1]};
        noise.margin = a.margin;
        size_t index = 0;
        render_case(m, *c, seeded, [&](int f, const ExrImage& img, double) {
            const GoldenVerdict v = judge_golden_frame(rgb_of(img), first[index++], c->thresholds);
            if (!std::isfinite(v.value))
                throw input_error(m.file.string() + ": case '" + c->name + "'", "frame " + std::to_string(f) +
                                  " renders non-finite values", "finite radiance (run orbitrace render on it)");
            noise.value.push_back(v.value);
            noise.percent_over.push_back(v.percent_over);
        });
        const double threshold = round_up(a.margin * *std::max_element(noise.value.begin(), noise.value.end()));
        const double fail_percent = std::min(100.0, round_up(std::max(
            a.margin * *std::max_element(noise.percent_over.begin(), noise.percent_over.end()), a.min_fail_percent)));
        auto percent = [&](double p) {
            char buf[32];
            std::snprintf(buf, sizeof buf, "%.3g", p);
            return c->thresholds.check_outliers ? std::string(buf) : std::string("not checked");
        };
        for (size_t i = 0; i < c->frames.size(); ++i)
            std::printf("| %s | %d | %s | %.4g | %s | %.3g | %s |\n", c->name.c_str(), c->frames[i],
                        to_string(c->thresholds.metric), noise.value[i], percent(noise.percent_over[i]).c_str(), threshold,
                        percent(fail_percent).c_str());
        for (auto& j : manifest["cases"]) {
            if (j.value("name", "") != c->name) continue;
            j["threshold"] = threshold;
            nlohmann::ordered_json n = {{"seeds", noise.seeds}, {"margin", a.margin}, {"value", noise.value}};
            if (c->thresholds.check_outliers) {
                j["fail_percent"] = fail_percent;
                n["percent_over"] = noise.percent_over;
            }
            j["noise"] = n;
        }
        std::fflush(stdout);
    }
    const std::string out = manifest.dump(2) + "\n";
    parse_golden_manifest(out, m.file);  // throws if check would reject it: then nothing is written
    if (a.dry_run) {
        std::printf("dry run: %s left as it was\n", m.file.string().c_str());
        return kExitOk;
    }
    const fs::path tmp = m.file.parent_path() / ("." + m.file.filename().string() + ".tmp");
    {
        std::ofstream o(tmp, std::ios::binary);
        o << out;
        o.close();
        if (!o) throw input_error(m.file.string(), "cannot write the manifest", "a writable folder");
    }
    std::error_code ec;
    fs::rename(tmp, m.file, ec);
    if (ec) throw input_error(m.file.string(), "cannot replace the manifest", "a writable folder", ec.message());
    std::printf("wrote thresholds and noise of %zu case(s) into %s\n", cases.size(), m.file.string().c_str());
    std::fflush(stdout);
    return kExitOk;
}

void add_common_options(CLI::App& sub, GoldenArgs& a) {
    sub.add_option("dir", a.dir, "Folder with golden.json (or the manifest file itself)")->required();
    sub.add_option("--references", a.references,
                   "Folder of the reference EXRs (default: the manifest's)");
    sub.add_option("--case", a.cases, "Only this case (repeatable)");
    sub.add_option("--seed", a.seed, "Render every case with this seed instead of its own");
    sub.add_option("--threads", a.threads, "Worker threads (default 0 = all cores)")->check(CLI::NonNegativeNumber);
    sub.add_flag("--quiet,-q", a.quiet, "Print only results and errors");
}

}  // namespace

void add_golden_command(CLI::App& app, CommandList& commands) {
    CLI::App* golden = app.add_subcommand("golden", "Golden-image regression checks (README: Golden-frame tests)");
    golden->require_subcommand(1);
    auto check_args = std::make_shared<GoldenArgs>();
    CLI::App* check = golden->add_subcommand("check", "Render every case and compare with its references; exit 1 on any failure");
    add_common_options(*check, *check_args);
    check->add_option("--out-dir", check_args->out_dir, "Where failure artifacts go (default DIR/failures)");
    check->add_option("--junit", check_args->junit, "Also write a JUnit XML report (one testcase per case) to this file");
    check->add_option("--json", check_args->json, "Also write the results as JSON to this file");
    check->add_option("--html", check_args->html,
                      "Also write an HTML report, e.g. report/index.html, with its images beside it");
    commands.push_back({check, [check_args] { return run_check(*check_args); }});
    auto update_args = std::make_shared<GoldenArgs>();
    CLI::App* update = golden->add_subcommand("update", "Render every case and overwrite its references (review the change first)");
    add_common_options(*update, *update_args);
    commands.push_back({update, [update_args] { return run_update(*update_args); }});
    auto measure_args = std::make_shared<GoldenArgs>();
    CLI::App* measure = golden->add_subcommand(
        "measure", "Render every case with two seeds and write thresholds from the measured noise into the manifest");
    add_common_options(*measure, *measure_args);
    measure->add_option("--seeds", measure_args->seeds, "The two seeds compared")->expected(2)->capture_default_str();
    measure->add_option("--margin", measure_args->margin, "threshold = margin x the largest noise")->capture_default_str();
    measure->add_option("--min-fail-percent", measure_args->min_fail_percent,
                        "Floor for fail_percent (outlier counts of a few pixels vary a lot between seeds)")
        ->check(CLI::Range(0.0, 100.0))
        ->capture_default_str();
    measure->add_flag("--dry-run", measure_args->dry_run, "Print the table, leave the manifest as it is");
    commands.push_back({measure, [measure_args] { return run_measure(*measure_args); }});
}

}  // namespace orbitrace::cli
