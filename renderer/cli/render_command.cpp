// `orbitrace render`: load the scene and build its BVH once, then path trace every selected frame
// of a camera path (or one pose) and write each as an EXR, atomically.
#include "camera/camera_path.h"
#include "camera/frame_range.h"
#include "cli/commands.h"
#include "cli/render_setup.h"
#include "core/error.h"
#include "denoise/denoise.h"
#include "film/frame_output.h"
#include "film/frame_writer.h"
#include "imageio/exr.h"
#include "integrator/render.h"
#include "scene/gltf_loader.h"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>

namespace orbitrace::cli {

namespace {

std::atomic<bool> g_interrupted{false};
std::atomic<int> g_signal{0};

extern "C" void on_signal(int sig) {
    g_signal = sig;
    g_interrupted = true;
}

// What a render reports while it runs. Text goes to stderr: on a terminal a bar rewritten in
// place (~10 updates a second), otherwise one line per 10 % of each frame that log parsers
// (Deadline, OpenCue) can read; and a line per finished frame unless --quiet. With --progress json
// stdout gets one JSON object a line (schema in the README): start, frame_start, progress (at most
// 4 a second), frame_done, warning, done. Called from render threads and the writer thread.
class Reporter {
public:
    enum class Style { bar, lines, none };
    Reporter(Style style, bool json, bool quiet) : m_style(quiet ? Style::none : style), m_json(json) {}

    void warning(const std::string& message) {
        std::lock_guard lock(m_mutex);
        clear_bar();
        print_warning(message);
        emit({{"event", "warning"}, {"message", message}});
    }
    void start(const RenderJob& job, size_t to_render, int skipped) {
        std::lock_guard lock(m_mutex);
        m_frames = int(to_render);
        m_skipped = skipped;
        emit({{"event", "start"}, {"frames", to_render}, {"skipped", skipped}, {"frames_selected", job.frames.size()},
              {"width", job.settings.width}, {"height", job.settings.height}, {"spp", job.settings.spp},
              {"scene", job.scene_file}, {"output", job.out_pattern}});
    }
    void frame_start(int index, int number, const std::string& file) {
        std::lock_guard lock(m_mutex);
        m_index = index;
        m_number = number;
        m_frame_start = clock::now();
        m_last_tick = {};
        m_last_decile = 0;
        emit({{"event", "frame_start"}, {"frame", number}, {"index", index}, {"file", file}});
    }
    void tile(int done, int total, uint64_t rays_this_frame) {
        std::lock_guard lock(m_mutex);
        const auto now = clock::now();
        const double frame_fraction = double(done) / total;
        const double overall = (m_index + frame_fraction) / std::max(1, m_frames);
        const double elapsed = seconds(m_start, now);
        const double eta = overall > 0 ? elapsed * (1.0 - overall) / overall : 0.0;
        const double rays_per_s = double(rays_this_frame) / std::max(1e-9, seconds(m_frame_start, now));
        if (m_json && (done == total || now - m_last_json >= std::chrono::milliseconds(250))) {
            m_last_json = now;
            emit({{"event", "progress"}, {"frame", m_number}, {"fraction", frame_fraction}, {"overall", overall},
                  {"rays_per_second", rays_per_s}, {"eta_seconds", eta}});
        }
        if (m_style == Style::bar && (done == total || now - m_last_tick >= std::chrono::milliseconds(100))) {
            m_last_tick = now;
            const int width = 30, filled = int(overall * width);
            std::fprintf(stderr, "\r[%.*s%*s] frame %d/%d %5.1f%%  %.2f Mrays/s  ETA %s ", filled,
                         "##############################", width - filled, "", m_index + 1, m_frames, 100.0 * overall,
                         rays_per_s * 1e-6, format_time(eta).c_str());
            std::fflush(stderr);
            m_bar_shown = true;
        }
        const int decile = done * 10 / total;
        if (m_style == Style::lines && decile > m_last_decile) {
            m_last_decile = decile;
            std::fprintf(stderr, "frame %d (%d/%d): %d%%  %.2f Mrays/s  ETA %s\n", m_number, m_index + 1, m_frames, decile * 10,
                         rays_per_s * 1e-6, format_time(eta).c_str());
        }
    }
    // From the writer thread once the frame's file is complete under its final name.
    void frame_done(int number, const std::string& file, double render_seconds, int spp, const std::string& line) {
        std::lock_guard lock(m_mutex);
        ++m_rendered;
        if (!line.empty()) {
            clear_bar();
            std::fprintf(stderr, "%s\n", line.c_str());
        }
        emit({{"event", "frame_done"}, {"frame", number}, {"file", file}, {"seconds", render_seconds}, {"spp", spp}});
    }
    void end_frame_line() {
        std::lock_guard lock(m_mutex);
        clear_bar();
    }
    void done(int exit_code, const std::string& error = {}) {
        std::lock_guard lock(m_mutex);
        clear_bar();
        nlohmann::ordered_json j = {{"event", "done"}, {"rendered", m_rendered}, {"skipped", m_skipped},
                            {"seconds", seconds(m_start, clock::now())}, {"exit_code", exit_code}};
        if (!error.empty()) j["error"] = error;
        emit(j);
    }
    int rendered() const { return m_rendered; }

    static std::string format_time(double s) {
        char buf[32];
        if (s < 60) std::snprintf(buf, sizeof buf, "%.0fs", s);
        else if (s < 3600) std::snprintf(buf, sizeof buf, "%dm%02ds", int(s) / 60, int(s) % 60);
        else std::snprintf(buf, sizeof buf, "%dh%02dm", int(s) / 3600, (int(s) / 60) % 60);
        return buf;
    }

private:
    using clock = std::chrono::steady_clock;
    static double seconds(clock::time_point a, clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }
    void emit(const nlohmann::ordered_json& j) {
        if (!m_json) return;
        const std::string line = j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
        std::fwrite(line.data(), 1, line.size(), stdout);
        std::fflush(stdout);
    }
    void clear_bar() {
        if (m_bar_shown) std::fprintf(stderr, "\r\033[K");
        m_bar_shown = false;
        m_last_tick = {};
    }

    Style m_style;
    bool m_json;
    int m_frames = 0, m_skipped = 0, m_rendered = 0, m_index = 0, m_number = 0, m_last_decile = 0;
    bool m_bar_shown = false;
    clock::time_point m_start = clock::now(), m_frame_start{}, m_last_tick{}, m_last_json{};
    std::mutex m_mutex;
};

void install_signal_handlers() {
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

const char* signal_name() { return g_signal == SIGTERM ? "SIGTERM" : "SIGINT"; }

// --pixel x,y --sample s: the one sample a non-finite warning names, traced one ray at a time
// (the reference tracer the batched one is held to) for every selected frame; nothing is written.
int trace_debug_sample(const RenderArgs& args, const RenderJob& job) {
    int x = -1, y = -1;
    char comma = 0, extra = 0;
    std::istringstream in(args.debug_pixel);
    if (!(in >> x >> comma >> y) || comma != ',' || (in >> extra) || x < 0 || y < 0 || x >= job.settings.width ||
        y >= job.settings.height)
        throw input_error("--pixel", "not a pixel of the frame", "x,y with 0 <= x < " + std::to_string(job.settings.width) +
                          " and 0 <= y < " + std::to_string(job.settings.height), "'" + args.debug_pixel + "'");
    if (args.debug_sample < 0 || args.debug_sample >= job.settings.spp)
        throw input_error("--sample", "out of range", "0 <= s < --spp " + std::to_string(job.settings.spp), std::to_string(args.debug_sample));
    const Renderer renderer(*job.scene, job.environment);
    for (int f : job.frames) {
        const vec3 l = renderer.trace_sample(job.camera_for(f), job.settings, x, y, args.debug_sample);
        std::printf("frame %d pixel %d,%d sample %d: radiance %.9g %.9g %.9g%s\n", job.output_number(f), x, y, args.debug_sample,
                    l.x, l.y, l.z, all_finite(l) ? "" : "  (non-finite)");
    }
    return kExitOk;
}

void denoise_frame(RenderOutput& out, int threads) {
    DenoiseSettings settings;
    settings.threads = threads;
    denoise_render_output(out, settings);
}

int render_frames(const RenderArgs& args, Reporter& report) {
    // From the start: a signal while the scene loads stops the run before it renders, with a
    // message, instead of killing it silently.
    install_signal_handlers();
    const RenderJob job = prepare_render(args);  // validates everything before any work
    if (g_interrupted) {
        std::fprintf(stderr, "orbitrace: interrupted by %s while loading; nothing rendered or written\n", signal_name());
        return kExitInterrupted;
    }

    if (!args.debug_pixel.empty()) return trace_debug_sample(args, job);

    // What is already there: a frame of this very render (same fingerprint) is kept under
    // --resume; anything else is re-rendered with a warning (--resume), refused before any work
    // (--resume=strict, or neither flag), or replaced (--overwrite).
    const bool resume = !args.resume.empty(), strict = args.resume == "strict";
    std::vector<int> todo;
    int skipped = 0;
    for (int f : job.frames) {
        remove_stale_temp_files(job, f);
        std::string why;
        const OutputState state = inspect_output(job, f, &why);
        const std::string file = job.output_for(f).string();
        if (state == OutputState::complete && resume) {
            ++skipped;
            continue;
        }
        if (state != OutputState::missing && !args.overwrite) {
            if (!resume && state == OutputState::complete)
                throw input_error(file, "frame already exists",
                                  "--resume to skip finished frames or --overwrite to render them again");
            if (!resume)
                throw input_error(file, "a file that is not a frame of this render is in the way: " + why,
                                  "--resume (re-renders it) or --overwrite");
            if (strict)
                throw input_error(file, "--resume=strict: not a frame of this render: " + why,
                                  "the scene, camera and settings the frames there were rendered with, or --resume to re-render them");
            report.warning(file + ": " + why + "; re-rendering it");
        }
        todo.push_back(f);
    }
    if (!args.quiet && skipped)
        std::fprintf(stderr, "orbitrace: --resume: %d of %zu frames already complete\n", skipped, job.frames.size());

    const Scene& scene = *job.scene;
    const auto build_start = std::chrono::steady_clock::now();
    const Renderer renderer(scene, job.environment);
    const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - build_start).count();
    if (!args.quiet)
        std::fprintf(stderr, "orbitrace: %s: %zu triangles (%zu stored), %zu emissive, %zu punctual lights; BVH %.2f s\n",
                     args.scene.c_str(), scene.rendered_triangle_count(), scene.stored_triangle_count(),
                     renderer.lights().emissive_triangle_count(), scene.lights.size(), build_s);

    if (scene.lights.empty() && renderer.lights().emissive_triangle_count() == 0 && job.environment.is_black())
        report.warning(args.scene + ": the scene has no light (no punctual light, no emissive surface) and the environment "
                       "is black: the frames will be black. Light it with --env studio, --env R,G,B or --env FILE.hdr");

    if (g_interrupted) {
        std::fprintf(stderr, "orbitrace: interrupted by %s before rendering; nothing written\n", signal_name());
        return kExitInterrupted;
    }

    report.start(job, todo.size(), skipped);
    // Frame k is written in the background while frame k+1 renders; last_written is the last
    // frame whose file is complete under its final name.
    std::atomic<int> last_written{-1};
    FrameWriter writer;  // after everything its callbacks use, so it is destroyed (and waited for) first
    uint64_t nonfinite_total = 0;
    for (size_t k = 0; k < todo.size(); ++k) {
        const int f = todo[k];
        const int number = job.output_number(f);
        const FrameCamera cam = job.camera_for(f);
        RenderControl control;
        control.cancel = &g_interrupted;
        std::atomic<uint64_t> rays_so_far{0};
        control.rays_traced = &rays_so_far;
        control.on_tile = [&](int done, int total) { report.tile(done, total, rays_so_far.load()); };
        report.frame_start(int(k), number, job.output_for(f).string());
        auto out = std::make_shared<RenderOutput>();
        try {
            *out = renderer.render(cam, job.settings, control);
            if (job.denoise) denoise_frame(*out, job.settings.threads);
        } catch (const std::runtime_error&) {
            if (!g_interrupted) throw;
        }
        if (g_interrupted) {
            report.end_frame_line();
            writer.finish();  // the previous frame lands (or its error is reported) first
            const int last = last_written.load();
            std::fprintf(stderr, "orbitrace: interrupted by %s during frame %d; no partial file written; %s\n",
                         signal_name(), number,
                         last >= 0 ? ("last finished frame: " + std::to_string(job.output_number(last)) + " (" + job.output_for(last).string() + ")").c_str()
                                   : "no frame finished in this run");
            return kExitInterrupted;
        }
        FrameInfo info = job.frame_info(f, cam);
        info.render_seconds = out->stats.seconds;
        const RenderStats stats = out->stats;
        std::string line;
        if (!args.quiet) {
            const double rays = double(stats.closest_rays + stats.shadow_rays);
            char buf[256];
            std::snprintf(buf, sizeof buf, "frame %d (%zu/%zu): %.2f s, %.2f Mrays/s (%.2f M closest, %.2f M shadow) -> ", number, k + 1,
                          todo.size(), stats.seconds, rays / stats.seconds * 1e-6, stats.closest_rays * 1e-6, stats.shadow_rays * 1e-6);
            line = buf + job.output_for(f).string();
        }
        report.end_frame_line();
        const std::string file = job.output_for(f).string();
        const int spp = job.settings.spp;
        writer.submit(
            job.output_for(f), [out, info, &job] { return make_frame_exr(*out, info, job.aovs); }, job.pixel_type,
            job.compression, [&last_written, &report, f, number, file, spp, line, seconds = stats.seconds] {
                last_written = f;
                report.frame_done(number, file, seconds, spp, line);
            });
        nonfinite_total += stats.nonfinite_samples;
        if (stats.nonfinite_samples)
            report.warning("frame " + std::to_string(number) + ": " + std::to_string(stats.nonfinite_samples) +
                           " non-finite samples dropped; first at --pixel " + std::to_string(stats.first_nonfinite_x) + "," +
                           std::to_string(stats.first_nonfinite_y) + " --sample " + std::to_string(stats.first_nonfinite_sample));
    }
    writer.finish();
    if (!args.quiet && todo.size() > 1)
        std::fprintf(stderr, "orbitrace: %zu frames rendered, %d skipped, %llu non-finite samples dropped\n", todo.size(),
                     skipped, (unsigned long long)nonfinite_total);
    return kExitOk;
}

int run_render(const RenderArgs& flags) {
    const bool tty = isatty(STDERR_FILENO);
    const Reporter::Style style = flags.progress == "none" || flags.progress == "json" ? Reporter::Style::none
                                  : tty ? Reporter::Style::bar : Reporter::Style::lines;
    Reporter report(style, flags.progress == "json", flags.quiet);
    RenderArgs args = flags;
    args.warn = [&report](const std::string& m) { report.warning(m); };
    try {
        const int code = render_frames(args, report);
        report.done(code, code == kExitInterrupted ? "interrupted" : "");
        return code;
    } catch (const InputError& e) {
        report.done(kExitInputError, e.what());
        throw;
    } catch (const std::exception& e) {
        report.done(kExitRenderError, e.what());
        throw;
    }
}

}  // namespace

void add_render_command(CLI::App& app, CommandList& commands) {
    auto args = std::make_shared<RenderArgs>();
    CLI::App* sub = app.add_subcommand("render", "Path trace a glTF scene to OpenEXR (one frame or a sequence)");
    add_render_options(*sub, *args);
    commands.push_back({sub, [args] { return run_render(*args); }});
}

}  // namespace orbitrace::cli
