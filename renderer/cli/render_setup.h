// The render command's flags, and the typed SequenceSpec they make (sequence/sequence.h holds
// the job, its checks and the frame loop, shared with `golden`, the benchmarks and library users).
#pragma once

#include "sequence/sequence.h"

#include <CLI/CLI.hpp>

#include <filesystem>
#include <functional>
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
    std::string frame;        // a single frame of the path ("K")
    std::string frames;       // "A-B[:STEP]" items, comma-separated
    int frame_offset = 0;     // output frame number = path frame + offset
    std::string shard;        // "K/N"
    std::string camera_pos;   // "x,y,z"
    std::string camera_rotation;  // "x,y,z,w": glTF's order, as camera-path files write "rotation"
    std::string camera_quat;  // "w,x,y,z": deprecated (one release, with a warning) for --camera-rotation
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
    std::string texture_filter = "mip";  // or "exact": bounce rays read textures at level 0 too
    std::string light_sampler = "tree";  // or "power": next-event estimation's light choice
    double noise_threshold = 0.0;  // adaptive sampling
    int min_spp = 0;
    double time_limit_s = 0.0;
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
    std::string variant;  // --variant: a KHR_materials_variants name
    std::string cache_dir;  // --cache-dir (else $ORBITRACE_CACHE_DIR; empty: no cache)
    WarningSink warn = print_warning;  // not a flag: the loader's and the job's warnings
    bool dry_run = false;     // check everything, render nothing: print the frames and files
    std::string debug_pixel;  // "x,y" with --sample: trace one sample and print it
    int debug_sample = 0;
};

void add_render_options(CLI::App& app, RenderArgs& args);

// The flags as a typed sequence: parses the numbers and lists, checks which flags go together
// (one camera source, --resume or --overwrite); prepare_sequence checks the rest.
SequenceSpec sequence_spec(const RenderArgs& args);
// --resume / --resume=strict / --overwrite, or refuse what is in the way.
ExistingFrames existing_frames(const RenderArgs& args);

// --path gltf[:NODE] as a camera source ("gltf" -> the first camera's node).
GltfAnimationCamera gltf_animation(const std::string& path_flag, double fps);
bool is_gltf_path(const std::string& path_flag);

}  // namespace orbitrace::cli
