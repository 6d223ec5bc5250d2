// `orbitrace frames PATH [--frames LIST] [--shard K/N] [--frame-offset N] [--out PATTERN]`: the
// output frame numbers (and file names) that `orbitrace render` with the same flags writes, one
// per line. Scripts and render managers take the frame list from here, never by parsing a path
// file themselves (a minified JSON file has no "frames" line to grep).
#include "camera/camera_path.h"
#include "camera/frame_range.h"
#include "cli/commands.h"
#include "cli/render_setup.h"
#include "core/error.h"
#include "imageio/sequence.h"
#include "scene/gltf_loader.h"

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

namespace orbitrace::cli {
namespace {

struct FramesArgs {
    std::string path;    // camera path JSON, or gltf[:NODE] with --scene
    std::string scene;
    double fps = 24.0;
    std::string frame, frames, shard, out;
    int frame_offset = 0;
};

int run_frames(const FramesArgs& a) {
    const bool gltf = is_gltf_path(a.path);
    if (gltf && a.scene.empty()) throw input_error("--path " + a.path, "a glTF animation path needs its scene", "--scene SCENE.gltf");
    if (!gltf && !a.scene.empty()) throw input_error("--scene", "only used with a gltf[:NODE] path", "no --scene for a path file");
    if (!(a.fps > 0.0 && a.fps <= 1000.0)) throw input_error("--fps", "out of range", "0 < fps <= 1000", std::to_string(a.fps));
    const CameraPath path = gltf ? gltf_camera_path(std::make_shared<const Scene>(load_gltf(a.scene)), gltf_animation(a.path, a.fps))
                                 : load_camera_path(a.path);
    const std::vector<int> frames = select_frames(path.frame_count(), a.frame_offset, a.frame, a.frames, a.shard);
    if (!a.out.empty() && frames.size() > 1 && !has_frame_field(a.out))
        throw input_error("--out " + a.out, "several frames need a frame number in the file name",
                          "a pattern such as out/frame_####.exr or out/frame_%04d.exr");
    for (int f : frames) {
        if (a.out.empty()) std::printf("%d\n", f);
        else std::printf("%d\t%s\n", f, has_frame_field(a.out) ? frame_filename(a.out, f).c_str() : a.out.c_str());
    }
    if (std::fflush(stdout) != 0 || std::ferror(stdout)) throw std::runtime_error("writing the frame list to stdout failed");
    return kExitOk;
}

}  // namespace

void add_frames_command(CLI::App& app, CommandList& commands) {
    CLI::App* sub = app.add_subcommand(
        "frames", "Print the output frame numbers a render with these flags writes, one per line (with --out: number, tab, file)");
    auto a = std::make_shared<FramesArgs>();
    sub->add_option("path", a->path, "Camera path JSON file, or gltf[:NODE] (with --scene)")->required();
    sub->add_option("--scene", a->scene, "The scene whose animation a gltf[:NODE] path plays");
    sub->add_option("--fps", a->fps, "Frames per second of a gltf[:NODE] path (default 24)");
    sub->add_option("--frame", a->frame, "One frame: K");
    sub->add_option("--frames", a->frames, "K, A-B or A-B:STEP, or a comma-separated list of those (1-3,5,7-20:4)");
    sub->add_option("--shard", a->shard, "K/N: the frames shard K of N renders");
    sub->add_option("--frame-offset", a->frame_offset, "Output frame numbers start at N (path frame f is f + N)");
    sub->add_option("--out", a->out, "An output pattern (frame_####.exr): print each frame's file name too");
    commands.push_back({sub, [a] { return run_frames(*a); }});
}

}  // namespace orbitrace::cli
