#include "cli/render_setup.h"

#include "cli/commands.h"

#include "core/error.h"
#include "core/numbers.h"

#include <cstdlib>
#include <sstream>

namespace orbitrace::cli {

std::string texture_cache_dir(const std::string& flag) {
    const char* env = std::getenv("ORBITRACE_CACHE_DIR");
    const std::string dir = !flag.empty() ? flag : env ? env : "";
    return dir == "none" ? std::string() : dir;
}

void add_render_options(CLI::App& app, RenderArgs& a) {
    app.add_option("scene", a.scene, "glTF 2.0 scene (.gltf or .glb)")->required();
    app.add_option("--out,-o", a.out, "Output EXR; for sequences a pattern with #### or %04d")->required();
    app.add_option("--path", a.path, "Camera path: a camera_paths/*.json file, or gltf[:NODE] for the scene's own animation");
    app.add_option("--fps", a.fps, "Frames per second for --path gltf (default 24; JSON paths carry their own)");
    app.add_option("--frame", a.frame, "Render this one frame of the path");
    app.add_option("--frame-offset", a.frame_offset,
                   "Number output frames from N: path frame f is written as frame f + N (file name and header); "
                   "--frames and --frame name output numbers. Pixels are those of the path frame");
    app.add_option("--frames", a.frames, "Frames of the path to render: K, A-B or A-B:STEP (inclusive), or a comma-separated list of those (1-3,5,7-20:4)");
    app.add_option("--shard", a.shard, "K/N: render only frames f with f mod N == K (for farms)");
    app.add_option("--camera-pos", a.camera_pos, "Camera position x,y,z (world, metres)");
    app.add_option("--camera-rotation", a.camera_rotation,
                   "Camera-to-world orientation as a unit quaternion x,y,z,w (glTF's order, as a path file's \"rotation\")");
    app.add_option("--camera-quat", a.camera_quat, "Deprecated: the orientation as w,x,y,z; use --camera-rotation x,y,z,w");
    app.add_option("--camera", a.camera, "auto: frame the scene's bounds, ignoring the file's own camera");
    app.add_option("--orbit", a.orbit,
                   "A turntable of the scene's bounds: AXIS[:DEG_PER_FRAME], AXIS x, y, z, xy or AX,AY,AZ "
                   "(default 3 deg/frame: 120 frames, a seamless loop); the file's camera is ignored");
    app.add_option("--orbit-elevation", a.orbit_elevation_deg, "Degrees the --orbit camera starts above the pivot (default 20)");
    app.add_option("--yfov-deg", a.yfov_deg, "Vertical field of view in degrees (overrides path and glTF camera)");
    app.add_option("--spp", a.spp, "Samples per pixel (default 16)");
    app.add_option("--width", a.width, "Image width in pixels (default 640, or from the height and the camera aspect)");
    app.add_option("--height", a.height, "Image height in pixels (default from the width and the camera aspect)");
    app.add_option("--max-depth", a.max_depth, "Indirect bounces after the first hit, as Cycles's max bounces (default 8; 0 = direct light only)");
    app.add_option("--env", a.env,
                   "Environment: R,G,B radiance, studio (a neutral built-in studio) or an equirectangular .exr/.hdr (default black)");
    app.add_option("--env-rotate", a.env_rotate_deg, "Turn the environment by DEG about world +Y (default 0)");
    app.add_option("--env-strength", a.env_strength, "Multiply the environment's radiance by S (default 1)");
    app.add_flag("--film-transparent", a.film_transparent,
                 "The environment lights the scene but is not seen: background pixels are RGBA 0, and RGB is premultiplied by A");
    app.add_option("--seed", a.seed, "Sampler seed (default 0)");
    app.add_option("--seed-mode", a.seed_mode, "per-frame (default: each frame's noise differs) or fixed (every frame the same sample pattern)");
    app.add_option("--texture-filter", a.texture_filter,
                   "mip (default: bounce rays read textures at a MIP level from their footprint) or exact (level 0 for every ray)");
    app.add_option("--light-sampler", a.light_sampler,
                   "tree (default: a light tree picks the emitters that light each point most) or power (every "
                   "point picks lights by their power alone)");
    app.add_option("--noise-threshold", a.noise_threshold,
                   "Adaptive sampling: stop sampling a pixel when its relative error is below T (e.g. 0.01); --spp is "
                   "then the most a pixel takes; writes an spp layer and orbitrace:sppMean");
    app.add_option("--min-spp", a.min_spp, "Adaptive sampling: samples every pixel takes first (default max(4, spp/64))");
    app.add_option("--time-limit", a.time_limit_s,
                   "Stop each frame's adaptive passes after S seconds (the image is then that of the samples reached)");
    app.add_flag("--denoise", a.denoise, "Denoise the beauty (the raw one is kept as the noisy.R/G/B layer)");
    app.add_option("--threads", a.threads, "Worker threads (default 0 = all cores)");
    app.add_flag("--float", a.use_float, "Write 32-bit float channels (default half)");
    app.add_option("--compression", a.compression, "EXR compression: zip (default), piz, dwaa or none");
    app.add_option("--aov", a.aov, "First-hit AOV layers: any of albedo,normal,depth,position; halves (half0/half1: "
                   "the even and odd samples' means, for orbitrace denoise)");
    app.add_option("--shutter", a.shutter, "Motion blur: shutter length as a fraction of a frame (default 0)");
    app.add_flag("--resume{on}", a.resume,
                 "Skip frames already rendered with this very scene, path and settings (fingerprint in the "
                 "header); re-render other frames there with a warning. --resume=strict refuses instead (exit 2)");
    app.add_flag("--overwrite", a.overwrite, "Render frames again even if their output exists");
    app.add_flag("--quiet,-q", a.quiet, "Print nothing but warnings and errors");
    app.add_option("--progress", a.progress,
                   "auto (default: a bar on a terminal, else a line per 10% of each frame), json (one JSON "
                   "object a line on stdout: start, frame_start, progress, frame_done, warning, done), none");
    app.add_flag("--allow-outside-uris", a.allow_outside_uris, "Let the scene's buffer and image URIs name files outside its folder (trusted files only)");
    app.add_option("--cache-dir", a.cache_dir,
                   "Keep decoded textures and processed meshes in this folder and reuse them in later renders "
                   "instead of decoding (default: $ORBITRACE_CACHE_DIR, else none; 'none' turns it off)");
    app.add_option("--variant", a.variant, "Render the materials of this KHR_materials_variants variant (orbitrace info lists them)");
    app.add_flag("--dry-run", a.dry_run,
                 "Check every flag and file and load the scene, then print the frames and files the render would "
                 "write (and what is in the way) instead of rendering; creates nothing");
    app.add_option("--pixel", a.debug_pixel, "Debug: trace one sample of pixel x,y (with --sample) and print it");
    app.add_option("--sample", a.debug_sample, "Debug: the sample index for --pixel");
}

bool is_gltf_path(const std::string& path_flag) {
    return path_flag.rfind("gltf", 0) == 0 && (path_flag.size() == 4 || path_flag[4] == ':');
}

GltfAnimationCamera gltf_animation(const std::string& path_flag, double fps) {
    GltfAnimationCamera g;
    if (path_flag.size() > 5) g.node = path_flag.substr(5);
    g.fps = fps;
    return g;
}

ExistingFrames existing_frames(const RenderArgs& a) {
    if (a.resume == "strict") return ExistingFrames::resume_strict;
    if (a.resume == "on") return ExistingFrames::resume;
    return a.overwrite ? ExistingFrames::overwrite : ExistingFrames::refuse;
}

SequenceSpec sequence_spec(const RenderArgs& a) {
    // Which flags go together; prepare_sequence checks the values.
    if (a.progress != "auto" && a.progress != "json" && a.progress != "none")
        throw input_error("--progress", "unknown mode", "auto, json or none", "'" + a.progress + "'");
    if (!a.resume.empty() && a.resume != "on" && a.resume != "strict")
        throw input_error("--resume", "unknown mode", "--resume or --resume=strict", "'" + a.resume + "'");
    if (a.seed_mode != "per-frame" && a.seed_mode != "fixed")
        throw input_error("--seed-mode", "unknown mode", "per-frame or fixed", "'" + a.seed_mode + "'");
    if (a.texture_filter != "mip" && a.texture_filter != "exact")
        throw input_error("--texture-filter", "unknown filter", "mip or exact", "'" + a.texture_filter + "'");
    if (a.light_sampler != "tree" && a.light_sampler != "power")
        throw input_error("--light-sampler", "unknown sampler", "tree or power", "'" + a.light_sampler + "'");
    if (!a.resume.empty() && a.overwrite) throw input_error("--resume/--overwrite", "contradict each other", "at most one of them");
    if (!a.camera.empty() && a.camera != "auto")
        throw input_error("--camera", "unknown camera", "auto", "'" + a.camera + "'");
    if (a.orbit_elevation_deg != 20.0 && a.orbit.empty())
        throw input_error("--orbit-elevation", "given without --orbit", "--orbit AXIS as well");
    if (!a.camera_quat.empty() && !a.camera_rotation.empty())
        throw input_error("--camera-quat/--camera-rotation", "both given", "--camera-rotation x,y,z,w alone");
    const std::string rotation_flag = a.camera_quat.empty() ? "--camera-rotation" : "--camera-quat";
    if ((!a.camera_quat.empty() || !a.camera_rotation.empty()) && a.camera_pos.empty())
        throw input_error(rotation_flag, "given without --camera-pos", "--camera-pos x,y,z as well");
    if (!a.path.empty() && !a.camera_pos.empty())
        throw input_error("--camera-pos", "given together with --path", "either a path or a fixed camera pose");
    const int sources = !a.camera_pos.empty() + !a.path.empty() + !a.orbit.empty() + !a.camera.empty();
    if (sources > 1)
        throw input_error("--camera-pos/--path/--orbit/--camera", "more than one camera source given",
                          "at most one of --camera-pos, --path, --orbit and --camera auto");

    SequenceSpec s;
    s.scene = a.scene;
    s.allow_outside_uris = a.allow_outside_uris;
    s.variant = a.variant;
    if (!a.dry_run) s.cache_dir = texture_cache_dir(a.cache_dir);  // --dry-run creates nothing
    if (!a.camera_pos.empty()) {
        FixedCamera fixed;
        const auto p = parse_number_list("--camera-pos", a.camera_pos, 3, "x,y,z");
        fixed.position = dvec3(p[0], p[1], p[2]);
        if (!a.camera_rotation.empty()) {
            const auto q = parse_number_list("--camera-rotation", a.camera_rotation, 4, "x,y,z,w");
            fixed.orientation = quat_from_xyzw({q[0], q[1], q[2], q[3]});  // the one tested glTF -> glm conversion
        } else if (!a.camera_quat.empty()) {
            const auto q = parse_number_list("--camera-quat", a.camera_quat, 4, "w,x,y,z");
            fixed.orientation = dquat(q[0], q[1], q[2], q[3]);
            a.warn("--camera-quat w,x,y,z is deprecated and goes in the next release: use --camera-rotation " +
                   format_number(q[1]) + "," + format_number(q[2]) + "," + format_number(q[3]) + "," + format_number(q[0]) +
                   " (x,y,z,w: glTF's order, as camera-path files)");
        }
        s.camera = fixed;
    } else if (is_gltf_path(a.path)) {
        s.camera = gltf_animation(a.path, a.fps);
    } else if (!a.path.empty()) {
        s.camera = PathFileCamera{a.path};
    } else if (!a.orbit.empty()) {
        s.camera = OrbitCamera{a.orbit, a.orbit_elevation_deg, a.fps};
    } else if (a.camera == "auto") {
        s.camera = FramingCamera{};
    }
    if (!(a.fps > 0.0 && a.fps <= 1000.0)) throw input_error("--fps", "out of range", "0 < fps <= 1000", std::to_string(a.fps));
    s.yfov_deg = a.yfov_deg;
    s.width = a.width;
    s.height = a.height;
    s.frame = a.frame;
    s.frames = a.frames;
    s.shard = a.shard;
    s.frame_offset = a.frame_offset;
    s.output = a.out;
    s.command_line = command_line();
    s.create_output_folder = !a.dry_run;
    s.environment.source = parse_environment_source(a.env);
    s.environment.rotate_deg = a.env_rotate_deg;
    s.environment.strength = a.env_strength;
    s.environment.film_transparent = a.film_transparent;
    s.spp = a.spp;
    s.max_depth = a.max_depth;
    s.seed = a.seed;
    s.fixed_seed = a.seed_mode == "fixed";
    s.texture_mips = a.texture_filter == "mip";
    s.light_selection = a.light_sampler == "power" ? LightSelection::power : LightSelection::tree;
    s.denoise = a.denoise;
    s.noise_threshold = a.noise_threshold;
    s.min_spp = a.min_spp;
    s.time_limit_s = a.time_limit_s;
    s.threads = a.threads;
    s.shutter = a.shutter;
    s.pixel_type = a.use_float ? ExrPixelType::float32 : ExrPixelType::half;
    s.compression = parse_exr_compression(a.compression);
    if (!a.aov.empty()) {
        std::stringstream ss(a.aov);
        for (std::string name; std::getline(ss, name, ',');) s.aovs.push_back(name);
    }
    return s;
}

}  // namespace orbitrace::cli
