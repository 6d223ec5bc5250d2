// Rendering a sequence of frames, as a library: what `orbitrace render`, `orbitrace golden` and
// the benchmarks run, and what a program of your own calls. The whole pipeline:
//
//     SequenceSpec spec;                                  // what to render (typed, no strings to parse)
//     spec.scene = "scenes/blog_scene.gltf";
//     spec.camera = PathFileCamera{"camera_paths/blog_orbit_y.json"};
//     spec.output = "out/frame_####.exr";
//     const SequenceJob job = prepare_sequence(spec);     // every check, the scene loaded: InputError
//     render_sequence(job);                               // renders and writes each frame atomically
//
// prepare_sequence validates everything before any work and names, in its errors, the render
// flag that sets the field (`--spp`, `--out out/x.exr`), so the library and the command line
// report the same way. render_sequence builds the BVH once, renders each selected frame, writes
// frame k in the background while frame k+1 renders, and never leaves a half-written file.
#pragma once

#include "camera/camera_path.h"
#include "core/image_revision.h"
#include "output/frame_output.h"
#include "imageio/exr.h"
#include "integrator/lights.h"
#include "integrator/render.h"
#include "scene/scene.h"

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace orbitrace {

// Where warnings go (the loader's and the job's). The default prints "orbitrace: warning: ..." to stderr.
using WarningSink = std::function<void(const std::string&)>;
void print_warning(const std::string& message);

// ---- The camera: one of these sources --------------------------------------------------------

// The scene file's first camera, or a camera framing the scene's bounds if it has none (default).
struct SceneFileCamera {};
// A camera framing the scene's bounds from front-right-above, ignoring the file's cameras (--camera auto).
struct FramingCamera {};
// One pose (--camera-pos / --camera-quat). Without an orientation it looks at the bounds' centre.
struct FixedCamera {
    dvec3 position{0.0};
    std::optional<dquat> orientation;  // camera-to-world, unit
};
// A camera-path JSON file (--path FILE).
struct PathFileCamera {
    std::filesystem::path file;
};
// The scene's own animation, on its first camera's node or on the named node (--path gltf[:NODE]).
struct GltfAnimationCamera {
    std::string node;  // empty: the first camera's node; a name or a glTF node index
    double fps = 24.0;
};
// A turntable of the scene's bounds (--orbit AXIS[:DEG_PER_FRAME], --orbit-elevation).
struct OrbitCamera {
    std::string orbit = "y";  // AXIS[:DEG_PER_FRAME]: x, y, z, xy or AX,AY,AZ; 3 degrees a frame by default
    double elevation_deg = 20.0;
    double fps = 24.0;
};
using CameraSource = std::variant<SceneFileCamera, FramingCamera, FixedCamera, PathFileCamera, GltfAnimationCamera, OrbitCamera>;

// ---- The environment -------------------------------------------------------------------------

struct StudioEnvironment {};  // the built-in neutral studio
struct EnvironmentSpec {
    // Uniform radiance, the studio, or an equirectangular .exr/.hdr image.
    using Source = std::variant<vec3, StudioEnvironment, std::filesystem::path>;
    Source source = vec3(0.0f);
    double rotate_deg = 0.0;  // about world +Y
    double strength = 1.0;
    bool film_transparent = false;  // lights the scene but is not seen: background RGBA 0
};
// "R,G,B", a single grey value, "studio" or an image file name, as --env takes it; `place` names
// the field in errors ("--env", "golden.json: /cases/2/env").
EnvironmentSpec::Source parse_environment_source(const std::string& text, const std::string& place = "--env");

// ---- What to render --------------------------------------------------------------------------

struct SequenceSpec {
    std::filesystem::path scene;        // glTF 2.0 (.gltf or .glb)
    bool allow_outside_uris = false;    // buffer / image URIs outside the scene's folder (trusted files)
    std::string variant;                // a KHR_materials_variants name ("" = the default materials)
    std::filesystem::path cache_dir;    // decoded textures and processed meshes reused across processes (LoadOptions::texture_cache_dir, mesh_cache_dir); empty: none
    CameraSource camera = SceneFileCamera{};
    double yfov_deg = 0.0;              // 0: from the path / glTF camera, else 40
    int width = 0, height = 0;          // 0: 640 wide, the other side from the camera's aspect (4:3)
    // Frames, as output numbers (path frame + frame_offset): one frame "K", a list "1-3,5,7-20:4",
    // and a farm shard "K/N". Empty: every frame of the path.
    std::string frame, frames, shard;
    int frame_offset = 0;
    std::string output;                 // .exr; a pattern with #### or %04d for several frames; empty:
                                        // frames are only made in memory (render_frame_image)
    EnvironmentSpec environment;
    int spp = 16;
    int max_depth = 8;
    uint32_t seed = 0;
    bool fixed_seed = false;            // every frame the same sample pattern (--seed-mode fixed)
    bool texture_mips = true;           // bounce rays read MIP levels (false: --texture-filter exact)
    LightSelection light_selection = LightSelection::tree;  // --light-sampler tree|power
    bool denoise = false;               // denoise the beauty, keep the raw one as noisy.R/G/B (--denoise)
    double noise_threshold = 0.0;       // adaptive sampling: spp is then the most a pixel takes (--noise-threshold)
    int min_spp = 0;                    // adaptive sampling's first pass (0: max(4, spp / 64)) (--min-spp)
    double time_limit_s = 0.0;          // stop a frame's adaptive passes after this long (--time-limit)
    int threads = 0;                    // 0 = all cores
    double shutter = 0.0;               // motion blur, a fraction of a frame
    ExrPixelType pixel_type = ExrPixelType::half;
    ExrCompression compression = ExrCompression::zip;
    std::vector<std::string> aovs;      // any of albedo, normal, depth, position, halves
    std::string command_line;           // recorded as orbitrace:commandLine when not empty
    bool create_output_folder = true;   // false: prepare_sequence only checks that it can be created
};

// What made a frame's pixels. Stored in every frame's header (orbitrace:fingerprint and its
// parts) so that a resumed render keeps only frames of this very render: the scene's content
// (the file and every buffer and image it uses), the camera source (a path file's content), the
// environment (a map's content) and every setting that changes pixels, and the orbitrace
// version. Thread count and lossless compression are not in it: they change no pixel.
struct Fingerprint {
    std::string scene;        // Scene::content_hash, hex
    std::string camera;       // e.g. "path 1a2b...", "gltf fps=24", "pose 0,0,3 1,0,0,0", "framing"
    std::string environment;  // "rgb 0.5,0.5,0.5" or "map <content hash>"
    std::string settings;     // "width=64;height=48;spp=8;..."
    std::string version = ORBITRACE_VERSION;
    int image_revision = kImageRevision;  // 1 for a frame of a build before the number existed

    std::string digest() const;  // one hash of all the parts, hex
    // The header attributes that store it, and the parts read back from a header (empty when
    // the file has none: written by an older orbitrace or another program).
    std::vector<std::pair<std::string, std::string>> attributes() const;
    static std::optional<Fingerprint> from_header(const ExrImage& image);
    // What differs from `before`, for a message: "the scene's content, seed 0 -> 1".
    std::string differences_from(const Fingerprint& before) const;
    // Whether a frame whose header holds `before` has the pixels this fingerprint's inputs give:
    // the same digest, or the same inputs from an older image revision none of whose changes
    // since touched what such a frame holds (revision_changes_frames).
    bool same_pixels_as(const Fingerprint& before) const;
};

// Whether the step to image revision `revision` (core/image_revision.h) changed the pixels or
// layers of a frame rendered with these fingerprint settings ("width=...;aovs=albedo,halves;...").
bool revision_changes_frames(int revision, const std::string& settings);

// A validated sequence with its scene loaded: everything render_sequence needs.
struct SequenceJob {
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
    std::string command_line;
    Fingerprint fingerprint;

    int output_number(int frame) const { return frame + frame_offset; }
    std::filesystem::path output_for(int frame) const;  // of path frame `frame`
    FrameCamera camera_for(int frame) const;
    FrameInfo frame_info(int frame, const FrameCamera& camera) const;
};

// Validates every field and loads the scene; throws InputError with the field or file named.
// Creates the output folder once every check has passed (unless spec.create_output_folder is false).
SequenceJob prepare_sequence(const SequenceSpec& spec, const WarningSink& warn = print_warning);

// ---- Rendering -------------------------------------------------------------------------------

// What to do with a frame whose output file already exists.
enum class ExistingFrames {
    refuse,         // stop before any work (InputError)
    resume,         // keep frames of this very render (same fingerprint), re-render others with a warning
    resume_strict,  // keep frames of this very render, stop before any work on any other file there
    overwrite,      // render every frame again
};

// Whether the output of `frame` already holds a complete frame of this job: readable, the right
// size, frame number and layers (else invalid), and the same fingerprint (else stale).
enum class OutputState { missing, complete, stale, invalid };
OutputState inspect_output(const SequenceJob& job, int frame, std::string* why = nullptr);

// Everything is optional. `tile` runs on render threads, `frame_written` on the writer thread;
// the others on the calling thread.
struct SequenceCallbacks {
    WarningSink warning = print_warning;
    // The BVH is built: for a log line (triangles, emitters, build time).
    std::function<void(const Renderer& renderer, double build_seconds)> scene_ready;
    std::function<void(size_t frames_to_render, int frames_skipped)> start;
    std::function<void(int index, int number, const std::filesystem::path& file)> frame_start;
    std::function<void(int done, int total, uint64_t rays_this_frame)> tile;
    // The frame is rendered and handed to the writer.
    std::function<void(int index, int number, const std::filesystem::path& file, const RenderStats& stats)> frame_rendered;
    // The frame's file is complete under its final name.
    std::function<void(int number, const std::filesystem::path& file, const RenderStats& stats)> frame_written;
};

struct SequenceResult {
    int rendered = 0;              // frames written by this call
    int skipped = 0;               // frames kept (resume)
    uint64_t nonfinite_samples = 0;
    bool cancelled = false;        // `cancel` became true
    int cancelled_frame = -1;      // output number of the frame being rendered then; -1: before the first
    int last_written = -1;         // output number of the last frame written, -1 if none
    std::filesystem::path last_written_file;
};

// Renders the job's frames that `existing` asks for and writes each atomically (a frame is
// either complete under its final name or not there). Returns early, with nothing partial
// written, when *cancel becomes true. Throws InputError for files in the way (before any work)
// and std::runtime_error for failures while rendering or writing.
SequenceResult render_sequence(const SequenceJob& job, ExistingFrames existing = ExistingFrames::refuse,
                               const std::atomic<bool>* cancel = nullptr, const SequenceCallbacks& callbacks = {});

// One frame of the job as the EXR image render_sequence would write (in memory), without the
// render time and capture date, so the same job gives the same bytes: for goldens and tests. `renderer` must be built on job.scene and job.environment.
ExrImage render_frame_image(const SequenceJob& job, const Renderer& renderer, int frame, RenderStats* stats = nullptr);

// The camera path of an orbit and of the scene's animation, as prepare_sequence builds them.
// --orbit: the pivot is the centre of the scene's world bounds; the camera starts on the +Z side,
// `elevation_deg` above the pivot, at the distance where the bounding sphere fits the frame (10 %
// margin) for the field of view and aspect; round(360 / DEG) frames (a seamless loop when DEG
// divides 360). AXIS xy turns DEG about +Y, then DEG about +X, each frame (as blog_orbit_xy.json).
CameraPath orbit_camera_path(const Scene& scene, const OrbitCamera& orbit, double yfov_rad, double aspect);
// The scene's animation on a node, frame f at time t0 + f / fps; *node_out (if given) is the node it follows.
CameraPath gltf_camera_path(std::shared_ptr<const Scene> scene, const GltfAnimationCamera& animation,
                            const WarningSink& warn = print_warning, int32_t* node_out = nullptr);

}  // namespace orbitrace
