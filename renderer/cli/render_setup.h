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
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace orbitrace::cli {

// Where warnings go: stderr ("orbitrace: warning: ..."), and with --progress json also stdout.
using WarningSink = std::function<void(const std::string&)>;
void print_warning(const std::string& message);

struct RenderArgs {
    std::string scene;
    std::string out;
    std::string path;         // camera-path JSON, or "gltf[:NAME]"
    double fps = 24.0;        // for --path gltf
    std::string frame;        // a single frame of the path ("K")
    std::string frames;       // "A-B[:STEP]" items, comma-separated
    int frame_offset = 0;     // output frame number = path frame + offset
    std::string shard;        // "K/N"
    std::string camera_pos;   // "x,y,z"
    std::string camera_quat;  // "w,x,y,z"
    std::string camera;       // "auto": frame the scene's bounds, ignoring the file's camera
    std::string orbit;        // "AXIS[:DEG_PER_FRAME]": a turntable around the scene's bounds
    double orbit_elevation_deg = 20.0;
    double yfov_deg = 0.0;    // 0 = from the path / glTF camera / 40 deg
    int spp = 16;
    int width = 0;
    int height = 0;
    int max_depth = 8;
    std::string env;          // "R,G,B", "studio" or an image file
    double env_rotate_deg = 0.0;  // about world +Y
    double env_strength = 1.0;
    bool film_transparent = false;
    uint32_t seed = 0;
    std::string seed_mode = "per-frame";  // or "fixed": every frame the same sample pattern
    bool denoise = false;     // denoise the beauty (denoise/denoise.h), keep the raw one as noisy.R/G/B
    int threads = 0;
    bool use_float = false;
    std::string compression = "zip";
    std::string aov;          // "albedo,normal,depth,position"
    double shutter = 0.0;
    std::string resume;       // "" (off), "on" (--resume) or "strict" (--resume=strict)
    bool overwrite = false;
    bool quiet = false;
    std::string progress = "auto";  // "auto" (bar on a terminal, lines otherwise), "json", "none"
    bool allow_outside_uris = false;  // buffer / image URIs outside the scene's folder
    WarningSink warn = print_warning;  // not a flag: the loader's and the job's warnings
    std::string debug_pixel;  // "x,y" with --sample: trace one sample and print it
    int debug_sample = 0;
};

void add_render_options(CLI::App& app, RenderArgs& args);

// --orbit AXIS[:DEG_PER_FRAME]: a turntable of any model. AXIS is x, y, z, xy (per frame DEG about
// +Y, then DEG about +X, as blog_orbit_xy.json) or AX,AY,AZ; DEG defaults to 3, and the path has
// round(360 / DEG) frames (a seamless loop when DEG divides 360). The pivot is the centre of the
// scene's world bounds; the camera starts on the +Z side, `elevation_deg` above the pivot, at the
// distance where the bounding sphere fits the frame (10 % margin) for the field of view and aspect.
CameraPath orbit_camera_path(const Scene& scene, const std::string& spec, double elevation_deg, double yfov_rad,
                             double aspect, double fps);

// --path gltf[:NODE]: the scene's own animation as a camera path, frame f at time t0 + f / fps.
CameraPath gltf_camera_path(std::shared_ptr<const Scene> scene, const std::string& spec, double fps,
                            const WarningSink& warn = print_warning);

// What made a frame's pixels. Stored in every frame's header (orbitrace:fingerprint and its
// parts) so that --resume keeps only frames of this very render: the scene's content (the file
// and every buffer and image it uses), the camera source (a path file's content), the
// environment (a map's content) and every setting that changes pixels, and the orbitrace
// version. Thread count and lossless compression are not in it: they change no pixel.
struct Fingerprint {
    std::string scene;        // Scene::content_hash, hex
    std::string camera;       // e.g. "path 1a2b...", "gltf Camera fps=24", "pose 0,0,3 1,0,0,0", "framing"
    std::string environment;  // "rgb 0.5,0.5,0.5" or "map <content hash>"
    std::string settings;     // "width=64;height=48;spp=8;..."
    std::string version = ORBITRACE_VERSION;

    std::string digest() const;  // one hash of all the parts, hex
    // The header attributes that store it, and the parts read back from a header (empty when
    // the file has none: written by an older orbitrace or another program).
    std::vector<std::pair<std::string, std::string>> attributes() const;
    static std::optional<Fingerprint> from_header(const ExrImage& image);
    // What differs from `before`, for a message: "scene content, seed 0 -> 1".
    std::string differences_from(const Fingerprint& before) const;
};

enum class OutputState { missing, complete, stale, invalid };

struct RenderJob {
    std::shared_ptr<const Scene> scene;
    Environment environment = Environment::constant(vec3(0.0f));
    RenderSettings settings;
    std::optional<CameraPath> path;
    CameraPose fixed_pose;
    PinholeProjection projection;
    double shutter = 0.0;
    double fps = 24.0;
    std::vector<int> frames;  // path frames, selected and in this shard, ascending
    int frame_offset = 0;     // a path frame f is output frame f + frame_offset (file name, header)
    std::string out_pattern;
    std::vector<std::string> aovs;
    bool denoise = false;     // denoise_render_output on every frame (AOVs made internally)
    ExrPixelType pixel_type = ExrPixelType::half;
    ExrCompression compression = ExrCompression::zip;
    std::string scene_file;
    std::string camera_description;  // e.g. "glTF camera 'Camera'", for the log
    Fingerprint fingerprint;

    int output_number(int frame) const { return frame + frame_offset; }
    std::filesystem::path output_for(int frame) const;  // of path frame `frame`
    FrameCamera camera_for(int frame) const;
    FrameInfo frame_info(int frame, const FrameCamera& camera) const;
};

// Validates every flag and loads the scene; throws InputError with the flag or file named.
RenderJob prepare_render(const RenderArgs& args);

// Whether the output of `frame` already holds a complete frame of this job: readable, the right
// size, frame number and layers (else invalid), and the same fingerprint (else stale). `why`
// gets what is wrong with it.
OutputState inspect_output(const RenderJob& job, int frame, std::string* why = nullptr);

// Removes temporary files that a killed run left beside the frame's output (their writer is gone).
void remove_stale_temp_files(const RenderJob& job, int frame);

}  // namespace orbitrace::cli
