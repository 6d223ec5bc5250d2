// The render command's flags and the validated job built from them: scene, environment, camera
// source, frames, output names and settings. Shared by `render`, `golden` and the benchmarks so
// every entry point validates input the same way.
#pragma once

#include "camera/camera_path.h"
#include "film/frame_output.h"
#include "imageio/exr.h"
#include "integrator/lights.h"
#include "integrator/render.h"
#include "scene/scene.h"

#include <CLI/CLI.hpp>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace orbitrace::cli {

struct RenderArgs {
    std::string scene;
    std::string out;
    std::string path;         // camera-path JSON, or "gltf[:NAME]"
    double fps = 24.0;        // for --path gltf
    int frame = -1;           // a single frame of the path
    std::string frames;       // "A-B[:STEP]"
    std::string shard;        // "K/N"
    std::string camera_pos;   // "x,y,z"
    std::string camera_quat;  // "w,x,y,z"
    double yfov_deg = 0.0;    // 0 = from the path / glTF camera / 40 deg
    int spp = 16;
    int width = 0;
    int height = 0;
    int max_depth = 8;
    std::string env;          // "R,G,B" or an image file
    uint32_t seed = 0;
    int threads = 0;
    bool use_float = false;
    std::string compression = "zip";
    std::string aov;          // "albedo,normal,depth,position"
    double shutter = 0.0;
    bool resume = false;
    bool overwrite = false;
    bool quiet = false;
    bool allow_outside_uris = false;  // buffer / image URIs outside the scene's folder
    std::string debug_pixel;  // "x,y" with --sample: trace one sample and print it
    int debug_sample = 0;
};

void add_render_options(CLI::App& app, RenderArgs& args);

enum class OutputState { missing, complete, invalid };

struct RenderJob {
    std::shared_ptr<const Scene> scene;
    Environment environment = Environment::constant(vec3(0.0f));
    RenderSettings settings;
    std::optional<CameraPath> path;
    CameraPose fixed_pose;
    PinholeProjection projection;
    double shutter = 0.0;
    double fps = 24.0;
    std::vector<int> frames;  // selected and in this shard, ascending
    std::string out_pattern;
    std::vector<std::string> aovs;
    ExrPixelType pixel_type = ExrPixelType::half;
    ExrCompression compression = ExrCompression::zip;
    std::string scene_file;
    std::string camera_description;  // e.g. "glTF camera 'Camera'", for the log

    std::filesystem::path output_for(int frame) const;
    FrameCamera camera_for(int frame) const;
    FrameInfo frame_info(int frame, const FrameCamera& camera) const;
};

// Validates every flag and loads the scene; throws InputError with the flag or file named.
RenderJob prepare_render(const RenderArgs& args);

// Whether the output of `frame` already holds a complete frame of this job (right size,
// readable, same frame number and spp).
OutputState inspect_output(const RenderJob& job, int frame);

// Removes temporary files that a killed run left beside the frame's output (their writer is gone).
void remove_stale_temp_files(const RenderJob& job, int frame);

}  // namespace orbitrace::cli
