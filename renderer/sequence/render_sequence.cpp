// render_sequence: what is already there is inspected first (resume), then one Renderer is built
// and every frame rendered; frame k is written in the background while frame k+1 renders.
#include "sequence/sequence.h"

#include "core/error.h"
#include "denoise/denoise.h"
#include "output/frame_writer.h"
#include "imageio/sequence.h"

#include <chrono>
#include <mutex>

namespace orbitrace {

namespace fs = std::filesystem;

fs::path SequenceJob::output_for(int frame) const {
    return has_frame_field(out_pattern) ? fs::path(frame_filename(out_pattern, output_number(frame))) : fs::path(out_pattern);
}

FrameCamera SequenceJob::camera_for(int frame) const {
    FrameCamera cam;
    cam.projection = projection;
    cam.pose = fixed_pose;
    cam.path = path ? &*path : nullptr;
    cam.frame = frame;
    cam.shutter = shutter;
    return cam;
}

FrameInfo SequenceJob::frame_info(int frame, const FrameCamera& camera) const {
    FrameInfo info;
    info.frame = output_number(frame);
    info.fps = fps;
    info.spp = settings.spp;
    info.seed = settings.seed;
    info.max_depth = settings.max_depth;
    info.shutter = shutter;
    info.pose = camera.path ? camera.path->pose_at(frame) : camera.pose;
    info.projection = projection;
    info.scene_file = scene_file;
    info.string_attributes = fingerprint.attributes();
    if (!command_line.empty()) info.string_attributes.emplace_back("commandLine", command_line);
    info.capture_date = utc_capture_date();
    return info;
}

OutputState inspect_output(const SequenceJob& job, int frame, std::string* why) {
    const fs::path file = job.output_for(frame);
    std::error_code ec;
    if (!fs::exists(file, ec)) return OutputState::missing;
    auto verdict = [why](OutputState state, const std::string& reason) {
        if (why) *why = reason;
        return state;
    };
    try {
        // Not more than a frame of this job can hold (every layer orbitrace writes is < 32
        // channels): a file in the way that claims more is refused before it is read.
        const ExrImage img = read_exr(file, int64_t(job.settings.width) * job.settings.height * 32);
        const auto* f = img.find_attribute("orbitrace:frame");
        const int number = job.output_number(frame);
        if (!f || !std::holds_alternative<int>(*f) || std::get<int>(*f) != number)
            return verdict(OutputState::invalid, "it is not frame " + std::to_string(number) + " of an orbitrace render");
        for (const std::string& a : job.aovs)
            if (!img.find_layer(a == "halves" ? "half0" : a)) return verdict(OutputState::invalid, "it has no " + a + " layer");
        const std::optional<Fingerprint> before = Fingerprint::from_header(img);
        if (!before)
            return verdict(OutputState::stale, "it has no valid fingerprint (written by an older orbitrace or another program)");
        if (!job.fingerprint.same_pixels_as(*before))
            return verdict(OutputState::stale, "it was rendered with other inputs: " + job.fingerprint.differences_from(*before));
        if (img.width != job.settings.width || img.height != job.settings.height)
            return verdict(OutputState::invalid, "its size differs from its fingerprint's");
        return OutputState::complete;
    } catch (const std::exception& e) {
        return verdict(OutputState::invalid, std::string("it cannot be read (") + e.what() + ")");
    }
}

namespace {

void denoise_frame(RenderOutput& out, int threads) {
    DenoiseSettings settings;
    settings.threads = threads;
    denoise_render_output(out, settings);
}

}  // namespace

ExrImage render_frame_image(const SequenceJob& job, const Renderer& renderer, int frame, RenderStats* stats) {
    const FrameCamera cam = job.camera_for(frame);
    RenderOutput out = renderer.render(cam, job.settings);
    if (job.denoise) denoise_frame(out, job.settings.threads);
    if (stats) *stats = out.stats;
    FrameInfo info = job.frame_info(frame, cam);
    info.capture_date.clear();  // timeless: the same job gives the same bytes (render time is 0 too)
    return make_frame_exr(out, info, job.aovs);
}

namespace {

// The frames to render: what is already there is kept (resume), refused or replaced. Also
// removes temporary files a killed run left beside each output (their writer is gone).
std::vector<int> frames_to_render(const SequenceJob& job, ExistingFrames existing, const WarningSink& warn, int& skipped) {
    const bool resume = existing == ExistingFrames::resume || existing == ExistingFrames::resume_strict;
    std::vector<int> todo;
    for (int f : job.frames) {
        remove_abandoned_temp_files(job.output_for(f));
        std::string why;
        const OutputState state = inspect_output(job, f, &why);
        const std::string file = job.output_for(f).string();
        if (state == OutputState::complete && resume) {
            ++skipped;
            continue;
        }
        if (state != OutputState::missing && existing != ExistingFrames::overwrite) {
            if (!resume && state == OutputState::complete)
                throw input_error(file, "frame already exists",
                                  "--resume to skip finished frames or --overwrite to render them again");
            if (!resume)
                throw input_error(file, "a file that is not a frame of this render is in the way: " + why,
                                  "--resume (re-renders it) or --overwrite");
            if (existing == ExistingFrames::resume_strict)
                throw input_error(file, "--resume=strict: not a frame of this render: " + why,
                                  "the scene, camera and settings the frames there were rendered with, or --resume to re-render them");
            warn(file + ": " + why + "; re-rendering it");
        }
        todo.push_back(f);
    }
    return todo;
}

}  // namespace

SequenceResult render_sequence(const SequenceJob& job, ExistingFrames existing, const std::atomic<bool>* cancel,
                               const SequenceCallbacks& cb) {
    if (job.out_pattern.empty()) throw input_error("--out", "no output given", "an .exr file name or pattern");
    const WarningSink warn = cb.warning ? cb.warning : WarningSink(print_warning);
    auto cancelled = [cancel] { return cancel && cancel->load(); };
    SequenceResult result;
    const std::vector<int> todo = frames_to_render(job, existing, warn, result.skipped);

    const Scene& scene = *job.scene;
    const auto build_start = std::chrono::steady_clock::now();
    const Renderer renderer(scene, job.environment);
    const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - build_start).count();
    if (cb.scene_ready) cb.scene_ready(renderer, build_s);
    if (scene.lights.empty() && renderer.lights().emissive_triangle_count() == 0 && job.environment.is_black())
        warn(job.scene_file + ": the scene has no light (no punctual light, no emissive surface) and the environment "
             "is black: the frames will be black. Light it with --env studio, --env R,G,B or --env FILE.hdr");
    if (cancelled()) {
        result.cancelled = true;
        return result;
    }

    if (cb.start) cb.start(todo.size(), result.skipped);
    // last_written is the last frame whose file is complete under its final name.
    std::mutex written_mutex;
    FrameWriter writer;  // after everything its callbacks use, so it is destroyed (and waited for) first
    auto record_written = [&](int number, const fs::path& file) {
        std::lock_guard lock(written_mutex);
        ++result.rendered;
        result.last_written = number;
        result.last_written_file = file;
    };
    for (size_t k = 0; k < todo.size(); ++k) {
        const int f = todo[k];
        const int number = job.output_number(f);
        const fs::path file = job.output_for(f);
        const FrameCamera cam = job.camera_for(f);
        RenderControl control;
        control.cancel = cancel;
        std::atomic<uint64_t> rays_so_far{0};
        control.rays_traced = &rays_so_far;
        if (cb.tile) control.on_tile = [&](int done, int total) { cb.tile(done, total, rays_so_far.load()); };
        if (cb.frame_start) cb.frame_start(int(k), number, file);
        auto out = std::make_shared<RenderOutput>();
        try {
            *out = renderer.render(cam, job.settings, control);
            if (job.denoise) denoise_frame(*out, job.settings.threads);
        } catch (const RenderCancelled&) {
        }
        if (cancelled()) {
            writer.finish();  // the previous frame lands (or its error is reported) first
            result.cancelled = true;
            result.cancelled_frame = number;
            return result;
        }
        FrameInfo info = job.frame_info(f, cam);
        info.render_seconds = out->stats.seconds;
        const RenderStats stats = out->stats;
        if (cb.frame_rendered) cb.frame_rendered(int(k), number, file, stats);
        writer.submit(
            file, [out, info, &job] { return make_frame_exr(*out, info, job.aovs); }, job.pixel_type, job.compression,
            [&record_written, &cb, number, file, stats] {
                record_written(number, file);
                if (cb.frame_written) cb.frame_written(number, file, stats);
            });
        result.nonfinite_samples += stats.nonfinite_samples;
        if (stats.nonfinite_samples)
            warn("frame " + std::to_string(number) + ": " + std::to_string(stats.nonfinite_samples) +
                 " non-finite samples dropped; first at --pixel " + std::to_string(stats.first_nonfinite_x) + "," +
                 std::to_string(stats.first_nonfinite_y) + " --sample " + std::to_string(stats.first_nonfinite_sample));
    }
    writer.finish();
    return result;
}

}  // namespace orbitrace
