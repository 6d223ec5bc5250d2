// `orbitrace render`: load the scene and build its BVH once, then path trace every selected frame
// of a camera path (or one pose) and write each as an EXR, atomically.
#include "camera/camera_path.h"
#include "camera/frame_range.h"
#include "cli/commands.h"
#include "cli/render_setup.h"
#include "core/error.h"
#include "film/frame_output.h"
#include "film/frame_writer.h"
#include "imageio/exr.h"
#include "integrator/render.h"
#include "scene/gltf_loader.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>

namespace orbitrace::cli {

namespace {

std::atomic<bool> g_interrupted{false};
std::atomic<int> g_signal{0};

extern "C" void on_signal(int sig) {
    g_signal = sig;
    g_interrupted = true;
}

// Progress on a terminal: one line rewritten in place, throttled to ~10 updates a second.
class Progress {
public:
    Progress(bool enabled, int frames) : m_enabled(enabled), m_frames(frames), m_start(clock::now()) {}

    void tile(int frame_index, int done, int total, uint64_t rays_this_frame) {
        if (!m_enabled) return;
        std::lock_guard lock(m_mutex);
        const auto now = clock::now();
        if (done != total && now - m_last < std::chrono::milliseconds(100)) return;
        m_last = now;
        const double frac = (frame_index + double(done) / total) / m_frames;
        const double elapsed = std::chrono::duration<double>(now - m_start).count();
        const double eta = frac > 0 ? elapsed * (1.0 - frac) / frac : 0.0;
        const int width = 30, filled = int(frac * width);
        std::fprintf(stderr, "\r[%.*s%*s] frame %d/%d %5.1f%%  %.2f Mrays/s  ETA %s ", filled,
                     "##############################", width - filled, "", frame_index + 1, m_frames, 100.0 * frac,
                     double(rays_this_frame) / std::max(1e-9, m_frame_elapsed()) * 1e-6, format_time(eta).c_str());
        std::fflush(stderr);
    }
    void frame_started() { m_frame_start = clock::now(); }
    void finish_line() {
        if (m_enabled) std::fprintf(stderr, "\r\033[K");
    }
    // A line of its own from any thread (the frame writer's): clears the bar first; the next
    // tile redraws it.
    void print(const std::string& line) {
        std::lock_guard lock(m_mutex);
        if (m_enabled) std::fprintf(stderr, "\r\033[K");
        std::fprintf(stderr, "%s\n", line.c_str());
        m_last = {};
    }

    static std::string format_time(double s) {
        char buf[32];
        if (s < 60) std::snprintf(buf, sizeof buf, "%.0fs", s);
        else if (s < 3600) std::snprintf(buf, sizeof buf, "%dm%02ds", int(s) / 60, int(s) % 60);
        else std::snprintf(buf, sizeof buf, "%dh%02dm", int(s) / 3600, (int(s) / 60) % 60);
        return buf;
    }

private:
    using clock = std::chrono::steady_clock;
    double m_frame_elapsed() const { return std::chrono::duration<double>(clock::now() - m_frame_start).count(); }
    bool m_enabled;
    int m_frames;
    clock::time_point m_start, m_last{}, m_frame_start{};
    std::mutex m_mutex;
};

int run_render(const RenderArgs& args) {
    const RenderJob job = prepare_render(args);  // validates everything before any work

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
            std::fprintf(stderr, "orbitrace: warning: %s: %s; re-rendering it\n", file.c_str(), why.c_str());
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

    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);

    const bool tty = !args.quiet && isatty(STDERR_FILENO);
    Progress progress(tty, int(todo.size()));
    // Frame k is written in the background while frame k+1 renders; last_written is the last
    // frame whose file is complete under its final name.
    std::atomic<int> last_written{-1};
    FrameWriter writer;  // after everything its callbacks use, so it is destroyed (and waited for) first
    uint64_t nonfinite_total = 0;
    for (size_t k = 0; k < todo.size(); ++k) {
        const int f = todo[k];
        const FrameCamera cam = job.camera_for(f);
        RenderControl control;
        control.cancel = &g_interrupted;
        std::atomic<uint64_t> rays_so_far{0};
        control.rays_traced = &rays_so_far;
        control.on_tile = [&](int done, int total) { progress.tile(int(k), done, total, rays_so_far.load()); };
        progress.frame_started();
        auto out = std::make_shared<RenderOutput>();
        try {
            *out = renderer.render(cam, job.settings, control);
        } catch (const std::runtime_error&) {
            if (!g_interrupted) throw;
        }
        if (g_interrupted) {
            progress.finish_line();
            writer.finish();  // the previous frame lands (or its error is reported) first
            const int last = last_written.load();
            std::fprintf(stderr, "orbitrace: interrupted by %s during frame %d; no partial file written; %s\n",
                         g_signal == SIGTERM ? "SIGTERM" : "SIGINT", f,
                         last >= 0 ? ("last finished frame: " + std::to_string(last) + " (" + job.output_for(last).string() + ")").c_str()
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
            std::snprintf(buf, sizeof buf, "frame %d (%zu/%zu): %.2f s, %.2f Mrays/s (%.2f M closest, %.2f M shadow) -> ", f, k + 1,
                          todo.size(), stats.seconds, rays / stats.seconds * 1e-6, stats.closest_rays * 1e-6, stats.shadow_rays * 1e-6);
            line = buf + job.output_for(f).string();
        }
        progress.finish_line();
        writer.submit(
            job.output_for(f), [out, info, &job] { return make_frame_exr(*out, info, job.aovs); }, job.pixel_type,
            job.compression, [&last_written, &progress, f, line] {
                last_written = f;
                if (!line.empty()) progress.print(line);
            });
        nonfinite_total += stats.nonfinite_samples;
        if (stats.nonfinite_samples)
            std::fprintf(stderr, "orbitrace: warning: frame %d: %llu non-finite samples dropped; first at --pixel %d,%d --sample %d\n", f,
                         (unsigned long long)stats.nonfinite_samples, stats.first_nonfinite_x, stats.first_nonfinite_y,
                         stats.first_nonfinite_sample);
    }
    writer.finish();
    if (!args.quiet && todo.size() > 1)
        std::fprintf(stderr, "orbitrace: %zu frames rendered, %d skipped, %llu non-finite samples dropped\n", todo.size(),
                     skipped, (unsigned long long)nonfinite_total);
    return kExitOk;
}

}  // namespace

void add_render_command(CLI::App& app, CommandList& commands) {
    auto args = std::make_shared<RenderArgs>();
    CLI::App* sub = app.add_subcommand("render", "Path trace a glTF scene to OpenEXR (one frame or a sequence)");
    add_render_options(*sub, *args);
    commands.push_back({sub, [args] { return run_render(*args); }});
}

}  // namespace orbitrace::cli
