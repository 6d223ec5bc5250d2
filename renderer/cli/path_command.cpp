// `orbitrace path FILE.json [--frames A-B]`: prints a camera path as CSV, one row per frame,
// for plotting and for diffing paths without rendering.
#include "camera/camera_path.h"
#include "camera/frame_range.h"
#include "cli/commands.h"
#include "core/error.h"

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

namespace orbitrace::cli {
namespace {

struct PathArgs {
    std::string file;    // camera path JSON
    std::string frames;  // empty: every frame
};

int run_path(const PathArgs& args) {
    const CameraPath path = load_camera_path(args.file);
    const std::vector<int> frames = args.frames.empty() ? all_frames(path.frame_count()).frames
                                                        : parse_frame_list(args.frames, path.frame_count());
    // %.17g round-trips doubles exactly, so the CSV is a faithful dump of the path.
    std::printf("frame,time,px,py,pz,qw,qx,qy,qz\n");
    for (int frame : frames) {
        const CameraPose pose = path.pose_at(frame);
        const dvec3& p = pose.position;
        const dquat& q = pose.orientation;
        std::printf("%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", frame,
                    double(frame) / path.fps(), p.x, p.y, p.z, q.w, q.x, q.y, q.z);
    }
    if (std::fflush(stdout) != 0 || std::ferror(stdout))
        throw std::runtime_error("writing the CSV to stdout failed");
    return kExitOk;
}

}  // namespace

void add_path_command(CLI::App& app, CommandList& commands) {
    CLI::App* sub = app.add_subcommand(
        "path", "Print a camera path as CSV: frame,time,px,py,pz,qw,qx,qy,qz (camera-to-world)");
    auto args = std::make_shared<PathArgs>();
    // No ExistingFile check: the loader reports a missing file as an InputError naming it.
    sub->add_option("file", args->file, "Camera path JSON file")->required();
    sub->add_option("--frames", args->frames,
                    "Frames to print, 0-based and inclusive: K, A-B, A-B:STEP or a comma-separated list of those");
    commands.push_back({sub, [args]() { return run_path(*args); }});
}

}  // namespace orbitrace::cli
