#include "golden/golden_run.h"

#include "core/error.h"
#include "core/numbers.h"
#include "core/shell.h"
#include "imageio/flip.h"
#include "integrator/render.h"
#include "sequence/sequence.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace orbitrace {

namespace fs = std::filesystem;

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// x rounded up to 2 significant figures: thresholds read better that way, and never drop below x.
double round_up(double x) {
    if (!(x > 0)) return 0.0;
    const double scale = std::pow(10.0, 1.0 - std::floor(std::log10(x)));
    return std::ceil(x * scale - 1e-9) / scale;
}

void remove_files(const std::vector<fs::path>& files) {
    for (const fs::path& p : files) {
        std::error_code ignored;
        fs::remove(p, ignored);
    }
}

std::string update_hint(const GoldenManifest& m) {
    return "run `orbitrace golden update " + shell_quoted(m.file.string()) + "` to create it";
}

// Writes `text` over `file` through a temporary file beside it and a rename.
void replace_file(const fs::path& file, const std::string& text) {
    const fs::path tmp = file.parent_path() / ("." + file.filename().string() + ".tmp");
    {
        std::ofstream o(tmp, std::ios::binary);
        o << text;
        o.close();
        if (!o) throw input_error(file.string(), "cannot write the manifest", "a writable folder");
    }
    std::error_code ec;
    fs::rename(tmp, file, ec);
    if (ec) throw input_error(file.string(), "cannot replace the manifest", "a writable folder", ec.message());
}

}  // namespace

std::vector<const GoldenCase*> select_golden_cases(const GoldenManifest& m, const std::vector<std::string>& names) {
    for (const std::string& name : names) {
        const bool found = std::any_of(m.cases.begin(), m.cases.end(), [&](const GoldenCase& c) { return c.name == name; });
        if (!found) {
            std::string known;
            for (const GoldenCase& c : m.cases) known += (known.empty() ? "" : ", ") + c.name;
            throw input_error("--case " + name, "no such case in " + m.file.string(), "one of: " + known);
        }
    }
    std::vector<const GoldenCase*> out;
    for (const GoldenCase& c : m.cases)
        if (names.empty() || std::find(names.begin(), names.end(), c.name) != names.end()) out.push_back(&c);
    return out;
}

fs::path golden_reference_dir(const GoldenManifest& m, const GoldenOptions& options) {
    if (options.references.empty()) return m.dir;
    std::error_code ec;
    if (!fs::is_directory(options.references, ec))
        throw input_error("--references " + options.references.string(), "folder does not exist", "an existing folder");
    return options.references;
}

SequenceSpec golden_sequence_spec(const GoldenManifest& m, const GoldenCase& c, const GoldenOptions& options) {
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
    s.seed = options.seed.value_or(c.seed);
    s.threads = options.threads;
    s.cache_dir = options.cache_dir;
    return s;
}

void render_golden_case(const GoldenManifest& m, const GoldenCase& c, const GoldenOptions& options,
                        const GoldenFrameSink& on_frame) {
    SequenceJob job = prepare_sequence(golden_sequence_spec(m, c, options), [](const std::string&) {});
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

std::string golden_reproduce_command(const GoldenManifest& m, const GoldenCase& c, const GoldenOptions& options) {
    std::string cmd = "orbitrace golden check " + shell_quoted(m.file.string()) + " --case " + c.name;
    if (!options.references.empty()) cmd += " --references " + shell_quoted(options.references.string());
    if (options.seed) cmd += " --seed " + std::to_string(*options.seed);
    return cmd;
}

GoldenRun check_goldens(const GoldenManifest& m, const GoldenCheckOptions& options, const GoldenCheckCallbacks& callbacks) {
    const std::vector<const GoldenCase*> cases = select_golden_cases(m, options.cases);
    const fs::path ref_dir = golden_reference_dir(m, options);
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
                          update_hint(m));

    const fs::path failures = options.failures.empty() ? m.dir / "failures" : options.failures;
    // Artifacts of an earlier failure of a frame checked now would outlive its passing: remove
    // them (only those of the selected frames; other files in the folders stay).
    for (const GoldenCase* c : cases)
        for (int f : c->frames) {
            remove_files(golden_failure_files(failures, golden_stem(*c, f)));
            if (!options.previews.empty()) remove_files(golden_failure_files(options.previews, golden_stem(*c, f)));
        }

    const auto start = std::chrono::steady_clock::now();
    GoldenRun run;
    run.manifest = m.file;
    for (const GoldenCase* c : cases) {
        if (callbacks.case_started) callbacks.case_started(*c);
        GoldenCaseResult result;
        result.c = c;
        result.command = golden_reproduce_command(m, *c, options);
        const auto case_start = std::chrono::steady_clock::now();
        render_golden_case(m, *c, options, [&](int f, ExrImage&& actual, double seconds) {
            const auto compare_start = std::chrono::steady_clock::now();
            const fs::path ref = golden_reference(ref_dir, *c, f);
            const Image expected = rgb_of(read_exr(ref));
            const Image actual_rgb = rgb_of(actual);
            if (expected.width != actual_rgb.width || expected.height != actual_rgb.height)
                throw input_error(ref.string(), "reference has a different size than the case",
                                  std::to_string(c->width) + "x" + std::to_string(c->height) + " (" + update_hint(m) + ")",
                                  std::to_string(expected.width) + "x" + std::to_string(expected.height));
            GoldenFrameResult fr{f, judge_golden_frame(actual_rgb, expected, c->thresholds), seconds, ref,
                                 flip_ldr(actual_rgb, expected).mean, {}};
            GoldenArtifacts failure;
            if (!fr.verdict.pass) {
                result.pass = false;
                failure = write_golden_failure(failures, golden_stem(*c, f), actual, expected, c->thresholds);
            }
            if (!options.previews.empty())
                fr.images = write_golden_previews(options.previews, golden_stem(*c, f), actual_rgb, expected, c->thresholds);
            fr.seconds += seconds_since(compare_start);
            if (callbacks.frame_done) callbacks.frame_done(*c, fr, fr.verdict.pass ? nullptr : &failure);
            result.frames.push_back(std::move(fr));
        });
        result.seconds = seconds_since(case_start);
        run.cases.push_back(std::move(result));
    }
    run.seconds = seconds_since(start);
    return run;
}

std::vector<GoldenReferenceWrite> update_goldens(const GoldenManifest& m, const GoldenOptions& options,
                                                 const GoldenUpdateCallbacks& callbacks) {
    const std::vector<const GoldenCase*> cases = select_golden_cases(m, options.cases);
    const fs::path ref_dir = golden_reference_dir(m, options);

    // Render everything first: a failing case leaves every reference as it was.
    struct Pending {
        const GoldenCase* c;
        int frame;
        ExrImage image;
    };
    std::vector<Pending> pending;
    for (const GoldenCase* c : cases)
        render_golden_case(m, *c, options, [&](int f, ExrImage&& image, double seconds) {
            if (callbacks.rendered) callbacks.rendered(*c, f, seconds);
            pending.push_back({c, f, std::move(image)});
        });

    std::vector<GoldenReferenceWrite> written;
    for (const Pending& p : pending) {
        GoldenReferenceWrite w{p.c, p.frame, golden_reference(ref_dir, *p.c, p.frame), "new", false};
        std::error_code ec;
        if (fs::is_regular_file(w.file, ec)) {
            try {
                const Image old = rgb_of(read_exr(w.file));
                const Image now = rgb_of(p.image);
                if (old.width == now.width && old.height == now.height) {
                    const GoldenVerdict v = judge_golden_frame(now, old, p.c->thresholds);
                    char buf[96];
                    std::snprintf(buf, sizeof buf, "%s %.4g vs the old reference", to_string(p.c->thresholds.metric), v.value);
                    w.change = buf;
                } else {
                    w.change = "size changed";
                }
            } catch (const std::exception&) {
                w.change = "old reference unreadable";
            }
        }
        // Half keeps references small, but turns radiance above 65504 into infinity, which every
        // later check would fail on: such a frame is stored as float.
        for (const ExrLayer& layer : p.image.layers)
            for (float v : layer.pixels) w.float32 |= std::abs(v) > 65504.0f && !std::isinf(v);
        write_exr(w.file, p.image, w.float32 ? ExrPixelType::float32 : ExrPixelType::half, ExrCompression::zip);
        if (callbacks.written) callbacks.written(w);
        written.push_back(std::move(w));
    }
    return written;
}

std::vector<GoldenMeasured> measure_golden_noise(const GoldenManifest& m, const GoldenMeasureOptions& options,
                                                 const std::function<void(const GoldenMeasured&)>& on_case) {
    const std::vector<const GoldenCase*> cases = select_golden_cases(m, options.cases);
    if (options.seeds[0] == options.seeds[1]) throw input_error("--seeds", "need two different seeds", "e.g. --seeds 1 2");
    if (!(options.margin >= 1.0))
        throw input_error("--margin " + format_number(options.margin), "margin below 1", "a factor >= 1, e.g. 2");
    std::ifstream in(m.file);
    std::stringstream text;
    text << in.rdbuf();
    nlohmann::ordered_json manifest = nlohmann::ordered_json::parse(text.str());

    std::vector<GoldenMeasured> measured;
    for (const GoldenCase* c : cases) {
        GoldenMeasured r;
        r.c = c;
        r.noise.seeds = {options.seeds[0], options.seeds[1]};
        r.noise.margin = options.margin;
        GoldenOptions seeded = options;
        seeded.seed = options.seeds[0];
        std::vector<Image> first;
        render_golden_case(m, *c, seeded, [&](int, ExrImage&& image, double) { first.push_back(rgb_of(image)); });
        seeded.seed = options.seeds[1];
        size_t index = 0;
        render_golden_case(m, *c, seeded, [&](int f, ExrImage&& image, double) {
            const GoldenVerdict v = judge_golden_frame(rgb_of(image), first[index++], c->thresholds);
            if (!std::isfinite(v.value))
                throw input_error(m.file.string() + ": case '" + c->name + "'", "frame " + std::to_string(f) +
                                  " renders non-finite values", "finite radiance (run orbitrace render on it)");
            r.noise.value.push_back(v.value);
            r.noise.percent_over.push_back(v.percent_over);
        });
        r.threshold = round_up(options.margin * *std::max_element(r.noise.value.begin(), r.noise.value.end()));
        r.fail_percent = std::min(100.0, round_up(std::max(
            options.margin * *std::max_element(r.noise.percent_over.begin(), r.noise.percent_over.end()),
            options.min_fail_percent)));
        for (auto& j : manifest["cases"]) {
            if (j.value("name", "") != c->name) continue;
            j["threshold"] = r.threshold;
            nlohmann::ordered_json n = {{"seeds", r.noise.seeds}, {"margin", options.margin}, {"value", r.noise.value}};
            if (c->thresholds.check_outliers) {
                j["fail_percent"] = r.fail_percent;
                n["percent_over"] = r.noise.percent_over;
            }
            j["noise"] = n;
        }
        if (on_case) on_case(r);
        measured.push_back(std::move(r));
    }
    const std::string out = manifest.dump(2) + "\n";
    parse_golden_manifest(out, m.file);  // throws if check would reject it: then nothing is written
    if (!options.dry_run) replace_file(m.file, out);
    return measured;
}

}  // namespace orbitrace
