// `orbitrace golden check DIR` / `update DIR` / `measure DIR`: the golden library's
// check_goldens / update_goldens / measure_golden_noise (golden/golden_run.h), with their results
// printed, the reports written and exit codes.
// check exits 0 when every frame passes, 1 when any fails, 2 on input errors (missing manifest or
// reference), and can write JUnit, JSON and HTML reports. update is the only way references
// change, and writes them only after every frame rendered, each file atomically.
#include "cli/commands.h"
#include "core/error.h"
#include "golden/golden.h"
#include "golden/golden_report.h"
#include "golden/golden_run.h"

#include <cstdio>
#include <filesystem>
#include <memory>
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

template <class Options>
Options options_of(const GoldenArgs& a) {
    Options o;
    o.references = a.references;
    o.cases = a.cases;
    o.seed = a.seed;
    o.threads = a.threads;
    o.cache_dir = texture_cache_dir({});  // $ORBITRACE_CACHE_DIR: cases reuse decoded textures
    return o;
}

// The manifest, its deprecation warnings printed (unless --quiet).
GoldenManifest load_manifest(const GoldenArgs& a) {
    GoldenManifest m = load_golden_manifest(a.dir);
    if (!a.quiet)
        for (const std::string& w : m.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    return m;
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

int run_check(const GoldenArgs& a) {
    const GoldenManifest m = load_manifest(a);
    const fs::path junit = report_file("--junit", a.junit, false);
    const fs::path json_file = report_file("--json", a.json, false);
    const fs::path html = report_file("--html", a.html, true);
    GoldenCheckOptions options = options_of<GoldenCheckOptions>(a);
    options.failures = a.out_dir.empty() ? m.dir / "failures" : fs::path(a.out_dir);
    if (!html.empty()) options.previews = html.parent_path();
    // The heading is printed when the first case starts: after check_goldens's own checks of the
    // cases, the references folder and the references, whose errors come alone.
    bool started = false;
    const auto heading = [&] {
        if (started) return;
        started = true;
        std::printf("golden check %s: %zu case(s)%s\n", m.file.string().c_str(), select_golden_cases(m, options.cases).size(),
                    a.seed ? (", every seed replaced by " + std::to_string(*a.seed)).c_str() : "");
        std::fflush(stdout);
    };
    int frames = 0, failed = 0;
    size_t index = 0;
    GoldenCheckCallbacks callbacks;
    callbacks.case_started = [&](const GoldenCase&) {
        heading();
        index = 0;
    };
    callbacks.frame_done = [&](const GoldenCase& c, const GoldenFrameResult& fr, const GoldenArtifacts* failure) {
        ++frames;
        std::printf("%s %-28s frame %-4d %s%s  %s  %.2f s\n", fr.verdict.pass ? "PASS" : "FAIL", c.name.c_str(), fr.frame,
                    describe_metric(c, fr.verdict).c_str(), noise_note(c, index++).c_str(),
                    describe_outliers(c, fr.verdict).c_str(), fr.seconds);
        if (failure) {
            ++failed;
            std::printf("     %s\n", fr.verdict.failure.c_str());
            for (const fs::path* p : {&failure->actual_exr, &failure->expected_png, &failure->actual_png, &failure->diff_png})
                std::printf("     wrote %s\n", p->string().c_str());
        }
        std::fflush(stdout);
    };
    const GoldenRun run = check_goldens(m, options, callbacks);
    heading();
    if (!junit.empty()) write_golden_junit(junit, run);
    if (!json_file.empty()) write_golden_json(json_file, run);
    if (!html.empty()) write_golden_html(html, run);
    for (const fs::path* p : {&junit, &json_file, &html})
        if (!p->empty()) std::printf("report %s\n", p->string().c_str());
    if (failed)
        std::printf("golden check: %d of %d frames FAILED (%.1f s); artifacts in %s; if the change is intended, "
                    "review them and run `orbitrace golden update %s`\n",
                    failed, frames, run.seconds, options.failures.string().c_str(), a.dir.c_str());
    else std::printf("golden check: all %d frames passed (%.1f s)\n", frames, run.seconds);
    std::fflush(stdout);
    return failed ? kExitCheckFailed : kExitOk;
}

int run_update(const GoldenArgs& a) {
    const GoldenManifest m = load_manifest(a);
    GoldenUpdateCallbacks callbacks;
    if (!a.quiet)
        callbacks.rendered = [](const GoldenCase& c, int frame, double seconds) {
            std::fprintf(stderr, "rendered %s frame %d in %.2f s\n", c.name.c_str(), frame, seconds);
        };
    callbacks.written = [](const GoldenReferenceWrite& w) {
        std::printf("wrote %s (%s%s)\n", w.file.string().c_str(), w.change.c_str(),
                    w.float32 ? "; float: values beyond half's range" : "");
    };
    update_goldens(m, options_of<GoldenOptions>(a), callbacks);
    std::fflush(stdout);
    return kExitOk;
}

int run_measure(const GoldenArgs& a) {
    const GoldenManifest m = load_manifest(a);
    GoldenMeasureOptions options = options_of<GoldenMeasureOptions>(a);
    if (a.seeds.size() != 2) throw input_error("--seeds", "need two different seeds", "e.g. --seeds 1 2");
    options.seeds = {a.seeds[0], a.seeds[1]};
    options.margin = a.margin;
    options.min_fail_percent = a.min_fail_percent;
    options.dry_run = a.dry_run;
    bool header = false;
    const auto print_case = [&](const GoldenMeasured& r) {
        if (!header)
            std::printf("| case | frame | metric | seed %u vs %u | outliers %% | threshold | fail_percent |\n"
                        "|---|---|---|---|---|---|---|\n", options.seeds[0], options.seeds[1]);
        header = true;
        const GoldenCase& c = *r.c;
        auto percent = [&](double p) {
            char buf[32];
            std::snprintf(buf, sizeof buf, "%.3g", p);
            return c.thresholds.check_outliers ? std::string(buf) : std::string("not checked");
        };
        for (size_t i = 0; i < c.frames.size(); ++i)
            std::printf("| %s | %d | %s | %.4g | %s | %.3g | %s |\n", c.name.c_str(), c.frames[i],
                        to_string(c.thresholds.metric), r.noise.value[i], percent(r.noise.percent_over[i]).c_str(),
                        r.threshold, percent(r.fail_percent).c_str());
        std::fflush(stdout);
    };
    const std::vector<GoldenMeasured> measured = measure_golden_noise(m, options, print_case);
    if (a.dry_run) std::printf("dry run: %s left as it was\n", m.file.string().c_str());
    else std::printf("wrote thresholds and noise of %zu case(s) into %s\n", measured.size(), m.file.string().c_str());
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
