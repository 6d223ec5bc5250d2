#include "cli/render_setup.h"

#include "cli/commands.h"

#include "camera/frame_range.h"
#include "core/error.h"
#include "core/hash.h"
#include "imageio/image.h"
#include "imageio/sequence.h"
#include "scene/gltf_loader.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <charconv>
#include <fstream>
#include <csignal>
#include <cstdlib>
#include <cmath>
#include <sstream>

namespace orbitrace::cli {

namespace fs = std::filesystem;

namespace {

std::string format_g(double x, int digits = 17) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.*g", digits, x);
    return buf;
}

// The content hash of a file the render reads (a camera path, an environment map).
std::string file_hash(const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw input_error(file, "cannot read", "a readable file", std::strerror(errno));
    ContentHash h;
    std::vector<uint8_t> buf(1 << 16);
    while (in) {
        in.read(reinterpret_cast<char*>(buf.data()), std::streamsize(buf.size()));
        h.add(std::span(buf.data(), size_t(in.gcount())));
    }
    return h.hex();
}

// "a=1;b=2" -> {{"a", "1"}, {"b", "2"}}, in the string's order.
std::vector<std::pair<std::string, std::string>> split_settings(const std::string& s) {
    std::vector<std::pair<std::string, std::string>> out;
    std::stringstream ss(s);
    for (std::string item; std::getline(ss, item, ';');) {
        const size_t eq = item.find('=');
        out.emplace_back(item.substr(0, eq), eq == std::string::npos ? std::string() : item.substr(eq + 1));
    }
    return out;
}

const std::string* find_setting(const std::vector<std::pair<std::string, std::string>>& settings, const std::string& key) {
    for (const auto& [k, v] : settings)
        if (k == key) return &v;
    return nullptr;
}

// Parses exactly `n` comma-separated finite numbers; InputError naming the flag otherwise.
std::vector<double> parse_numbers(const std::string& flag, const std::string& text, size_t n, const char* shape) {
    std::vector<double> out;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        double v = 0.0;
        const char* b = item.data();
        const char* e = b + item.size();
        while (b < e && *b == ' ') ++b;
        auto [ptr, ec] = std::from_chars(b, e, v);
        if (ec != std::errc() || ptr != e || !std::isfinite(v))
            throw input_error(flag, "not a list of numbers", std::to_string(n) + " comma-separated finite numbers " + shape,
                              "'" + text + "'");
        out.push_back(v);
    }
    if (out.size() != n)
        throw input_error(flag, "wrong number of values", std::to_string(n) + " comma-separated numbers " + shape,
                          std::to_string(out.size()) + " in '" + text + "'");
    return out;
}

Environment make_environment(const std::string& spec) {
    if (spec.empty()) return Environment::constant(vec3(0.0f));
    if (spec == "studio") return Environment::studio();
    const bool numeric = spec.find_first_not_of("0123456789.,-+eE ") == std::string::npos;
    if (numeric) {
        const size_t commas = size_t(std::count(spec.begin(), spec.end(), ','));
        const std::vector<double> v = parse_numbers("--env", spec, commas == 0 ? 1 : 3, "(R,G,B or a single grey value)");
        const vec3 c = v.size() == 1 ? vec3(float(v[0])) : vec3(float(v[0]), float(v[1]), float(v[2]));
        if (glm::any(glm::lessThan(c, vec3(0.0f))))
            throw input_error("--env", "negative radiance", "values >= 0", "'" + spec + "'");
        return Environment::constant(c);
    }
    std::error_code ec;
    if (!fs::exists(spec, ec))
        throw input_error("--env " + spec, "file not found", "R,G,B, studio or an equirectangular .exr/.hdr image");
    const Image img = read_image(spec);
    if (img.channels < 1) throw input_error("--env " + spec, "image has no channels");
    return Environment::equirect(img.width, img.height, img.channels, img.pixels);
}

// A camera that frames the scene's bounds from the front-right-above (glTF models face +Z).
CameraPose framing_pose(const Scene& scene, double yfov_rad, double aspect) {
    const Bounds b = scene.bounds.empty() ? Bounds{vec3(-1.0f), vec3(1.0f)} : scene.bounds;
    const dvec3 centre(b.centre());
    const double r = std::max(double(b.radius()), 1e-3);
    const dvec3 eye = centre + fit_distance(r, yfov_rad, aspect) * glm::normalize(dvec3(0.5, 0.35, 1.0));
    return {eye, look_at(eye, centre, dvec3(0.0, 1.0, 0.0))};
}

// Creates and removes a probe file: access(2) says yes to root even on read-only mounts.
bool writable_folder(const fs::path& folder) {
    const fs::path probe = (folder.empty() ? fs::path(".") : folder) / (".orbitrace-probe-" + std::to_string(::getpid()));
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd < 0) return false;
    ::close(fd);
    ::unlink(probe.c_str());
    return true;
}

// The memory this process may use: physical memory, capped by `ulimit -v` (RLIMIT_AS) and by
// the cgroup v2 limit of the process (containers, Slurm's cgroup plugin); 0 if unknown.
uint64_t physical_memory_bytes() {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    uint64_t have = pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) : 0;
    auto cap = [&](uint64_t limit) {
        if (limit > 0 && (have == 0 || limit < have)) have = limit;
    };
    struct rlimit as {};
    if (::getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY) cap(uint64_t(as.rlim_cur));
    std::ifstream cgroup("/proc/self/cgroup");
    for (std::string line; std::getline(cgroup, line);) {
        if (line.rfind("0::", 0) != 0) continue;  // the cgroup v2 entry
        std::ifstream max("/sys/fs/cgroup" + line.substr(3) + "/memory.max");
        std::string value;
        if (max >> value && value != "max") cap(std::strtoull(value.c_str(), nullptr, 10));
    }
    return have;
}

}  // namespace

// --path gltf[:NODE]: the scene's own animation, played on the first camera's node or on the
// named node (a camera node or any other, to ride along with it), sampled at frame / fps from
// the first key time on. Parents' animations apply too.
CameraPath orbit_camera_path(const Scene& scene, const std::string& spec, double elevation_deg, double yfov_rad,
                             double aspect, double fps) {
    const std::string expected = "AXIS[:DEG_PER_FRAME] with AXIS x, y, z, xy or AX,AY,AZ and 0 < DEG <= 360";
    const size_t colon = spec.find(':');
    const std::string axis_text = spec.substr(0, colon);
    double deg = 3.0;
    if (colon != std::string::npos) {
        const std::string d = spec.substr(colon + 1);
        const auto [ptr, ec] = std::from_chars(d.data(), d.data() + d.size(), deg);
        if (ec != std::errc() || ptr != d.data() + d.size() || !(deg > 0.0 && deg <= 360.0))
            throw input_error("--orbit", "bad degrees per frame", expected, "'" + spec + "'");
    }
    std::vector<dvec3> axes;  // applied in this order each frame
    if (axis_text == "x") axes = {dvec3(1, 0, 0)};
    else if (axis_text == "y") axes = {dvec3(0, 1, 0)};
    else if (axis_text == "z") axes = {dvec3(0, 0, 1)};
    else if (axis_text == "xy") axes = {dvec3(0, 1, 0), dvec3(1, 0, 0)};  // the blog's: y, then x
    else if (axis_text.find(',') != std::string::npos) {
        const auto v = parse_numbers("--orbit", axis_text, 3, "AX,AY,AZ");
        const dvec3 axis(v[0], v[1], v[2]);
        if (!(glm::length(axis) > 1e-12)) throw input_error("--orbit", "zero-length axis", expected, "'" + spec + "'");
        axes = {glm::normalize(axis)};
    } else {
        throw input_error("--orbit", "unknown axis", expected, "'" + spec + "'");
    }
    if (!(elevation_deg > -90.0 && elevation_deg < 90.0))
        throw input_error("--orbit-elevation", "out of range", "-90 < degrees < 90", std::to_string(elevation_deg));
    if (scene.bounds.empty()) throw input_error("--orbit", "the scene has no geometry to orbit", "a scene with triangles");
    const dvec3 centre(scene.bounds.centre());
    const double r = std::max(double(scene.bounds.radius()), 1e-6 * std::max(1.0, glm::length(centre)));
    const double e = radians(elevation_deg);
    const dvec3 eye = centre + fit_distance(r, yfov_rad, aspect) * dvec3(0.0, std::sin(e), std::cos(e));
    const CameraPose start{eye, look_at(eye, centre, dvec3(0.0, 1.0, 0.0))};
    std::vector<Move> moves;
    for (const dvec3& axis : axes) moves.push_back(OrbitMove{centre, axis, radians(deg)});
    const int frames = std::max(1, int(std::lround(360.0 / deg)));
    return CameraPath::from_moves(frames, fps, start, std::move(moves), yfov_rad);
}

void print_warning(const std::string& message) { std::fprintf(stderr, "orbitrace: warning: %s\n", message.c_str()); }

CameraPath gltf_camera_path(std::shared_ptr<const Scene> scene, const std::string& spec, double fps, const WarningSink& warn) {
    int32_t node = -1;
    std::optional<double> yfov;
    if (spec.size() > 5) {
        const std::string name = spec.substr(5);
        node = scene->find_node(name);
        // Unnamed nodes (common in exported files) are reached by their glTF index.
        if (node < 0 && !name.empty() && name.find_first_not_of("0123456789") == std::string::npos &&
            name.size() < 9 && std::stoi(name) < int(scene->nodes.size()))
            node = std::stoi(name);
        if (node < 0) {
            std::string names;
            for (const SceneNode& n : scene->nodes)
                if (!n.name.empty()) names += (names.empty() ? "" : ", ") + n.name;
            throw input_error("--path " + spec, "no node named '" + name + "' in " + scene->file.string(),
                              "a node index 0.." + std::to_string(int(scene->nodes.size()) - 1) + " or one of: " +
                                  (names.empty() ? std::string("(the nodes have no names)") : names));
        }
    } else {
        if (scene->cameras.empty())
            throw input_error("--path gltf", scene->file.string() + " has no perspective camera",
                              "a scene with a camera, or gltf:NODE to follow a named node");
        node = scene->cameras.front().node;
    }
    if (scene->nodes[node].camera >= 0) yfov = scene->cameras[scene->nodes[node].camera].yfov_rad;
    const auto [t0, t1] = scene->node_animation_span(node);
    if (t1 <= t0)
        warn("--path " + spec + ": node '" + scene->nodes[node].name + "' is not animated; every frame is the same");
    const int frames = std::max(1, int(std::floor((t1 - t0) * fps + 1e-9)) + 1);
    const double start = t0;
    return CameraPath::from_function(
        frames, fps, [scene, node, start, fps](double frame) { return pose_from_matrix(scene->node_world_at(node, start + frame / fps)); },
        yfov);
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
    app.add_option("--camera-quat", a.camera_quat, "Camera-to-world orientation w,x,y,z (glTF convention)");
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
    app.add_option("--pixel", a.debug_pixel, "Debug: trace one sample of pixel x,y (with --sample) and print it");
    app.add_option("--sample", a.debug_sample, "Debug: the sample index for --pixel");
}

RenderJob prepare_render(const RenderArgs& a) {
    RenderJob job;
    // Flags first: cheap checks before the scene is loaded.
    if (a.spp < 1) throw input_error("--spp", "must be at least 1", "an integer >= 1", std::to_string(a.spp));
    if (a.width < 0 || a.height < 0)
        throw input_error(a.width < 0 ? "--width" : "--height", "must be positive", "an integer >= 1",
                          std::to_string(a.width < 0 ? a.width : a.height));
    if (a.max_depth < 0) throw input_error("--max-depth", "must not be negative", "an integer >= 0", std::to_string(a.max_depth));
    if (a.threads < 0 || a.threads > 1024)
        throw input_error("--threads", "out of range", "0 (all cores) or a count up to 1024", std::to_string(a.threads));
    if (!(a.shutter >= 0.0 && a.shutter <= 1.0))
        throw input_error("--shutter", "out of range", "a fraction of a frame in [0, 1]", std::to_string(a.shutter));
    if (a.progress != "auto" && a.progress != "json" && a.progress != "none")
        throw input_error("--progress", "unknown mode", "auto, json or none", "'" + a.progress + "'");
    if (!a.resume.empty() && a.resume != "on" && a.resume != "strict")
        throw input_error("--resume", "unknown mode", "--resume or --resume=strict", "'" + a.resume + "'");
    if (a.seed_mode != "per-frame" && a.seed_mode != "fixed")
        throw input_error("--seed-mode", "unknown mode", "per-frame or fixed", "'" + a.seed_mode + "'");
    if (!a.resume.empty() && a.overwrite) throw input_error("--resume/--overwrite", "contradict each other", "at most one of them");
    if (!a.camera.empty() && a.camera != "auto")
        throw input_error("--camera", "unknown camera", "auto", "'" + a.camera + "'");
    if (a.orbit_elevation_deg != 20.0 && a.orbit.empty())
        throw input_error("--orbit-elevation", "given without --orbit", "--orbit AXIS as well");
    if (!a.camera_quat.empty() && a.camera_pos.empty())
        throw input_error("--camera-quat", "given without --camera-pos", "--camera-pos x,y,z as well");
    if (!a.path.empty() && !a.camera_pos.empty())
        throw input_error("--camera-pos", "given together with --path", "either a path or a fixed camera pose");
    {
        const int sources = !a.camera_pos.empty() + !a.path.empty() + !a.orbit.empty() + !a.camera.empty();
        if (sources > 1)
            throw input_error("--camera-pos/--path/--orbit/--camera", "more than one camera source given",
                              "at most one of --camera-pos, --path, --orbit and --camera auto");
    }
    if (a.yfov_deg != 0.0 && !(a.yfov_deg > 0.0 && a.yfov_deg < 180.0))
        throw input_error("--yfov-deg", "out of range", "0 < degrees < 180", std::to_string(a.yfov_deg));
    job.compression = parse_exr_compression(a.compression);
    job.pixel_type = a.use_float ? ExrPixelType::float32 : ExrPixelType::half;
    if (!a.aov.empty()) {
        std::stringstream ss(a.aov);
        std::string name;
        while (std::getline(ss, name, ',')) {
            const auto& known = known_aovs();
            if (std::find(known.begin(), known.end(), name) == known.end())
                throw input_error("--aov", "unknown AOV", "a comma-separated list of albedo, normal, depth, position, halves", "'" + name + "'");
            if (std::find(job.aovs.begin(), job.aovs.end(), name) == job.aovs.end()) job.aovs.push_back(name);
        }
    }
    // Output: an .exr name in a folder we can write to.
    const fs::path out(a.out);
    std::string ext = out.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext != ".exr") throw input_error("--out " + a.out, "not an OpenEXR file name", "a name ending in .exr", "'" + out.extension().string() + "'");
    // A missing output folder is created (as Blender does), once every check has passed; here
    // only that it can be: its nearest existing ancestor is a folder we may write to.
    const fs::path folder = out.parent_path();
    std::error_code ec;
    fs::path existing = folder;
    while (!existing.empty() && !fs::exists(existing, ec)) existing = existing.parent_path();
    if (!existing.empty() && !fs::is_directory(existing, ec))
        throw input_error("--out " + a.out, "cannot create the output folder", "a folder path", "'" + existing.string() + "' is a file");
    if (!writable_folder(existing))
        throw input_error("--out " + a.out, existing == folder ? "output folder cannot be written" : "cannot create the output folder",
                          "a folder you may write to", "'" + (existing.empty() ? std::string(".") : existing.string()) + "' is not writable");
    job.out_pattern = a.out;

    // Camera path before the scene: a bad path file fails fast.
    const bool gltf_path = a.path.rfind("gltf", 0) == 0 && (a.path.size() == 4 || a.path[4] == ':');
    if (!a.path.empty() && !gltf_path) {
        job.path = load_camera_path(a.path);
        job.fps = job.path->fps();
    }
    if (!(a.fps > 0.0 && a.fps <= 1000.0)) throw input_error("--fps", "out of range", "0 < fps <= 1000", std::to_string(a.fps));

    job.scene_file = a.scene;
    LoadOptions load_options;
    load_options.warn = a.warn;
    load_options.allow_outside_uris = a.allow_outside_uris;
    job.scene = std::make_shared<const Scene>(load_gltf(a.scene, load_options));
    const Scene& scene = *job.scene;
    if (gltf_path) job.path = gltf_camera_path(job.scene, a.path, a.fps, a.warn);
    if (job.path && job.path->scene_relative()) {  // "pivot": "bounds_center" / "distance": "fit"
        if (scene.bounds.empty()) throw input_error("--path " + a.path, "a scene-relative path needs geometry to place it on", "a scene with triangles");
        PathPlacement placement;
        placement.centre = dvec3(scene.bounds.centre());
        placement.radius = std::max(double(scene.bounds.radius()), 1e-6 * std::max(1.0, glm::length(placement.centre)));
        if (a.yfov_deg > 0.0) placement.yfov_rad = radians(a.yfov_deg);
        // The aspect the resolution below will have: a path gives none, so 4:3 unless both sides are given.
        if (a.width > 0 && a.height > 0) placement.aspect = double(a.width) / double(a.height);
        job.path = load_camera_path(a.path, &placement);
    }

    // Camera source, in priority order: flags, path, the scene's first camera, a framing camera.
    std::optional<double> yfov;
    std::optional<double> aspect;
    if (a.yfov_deg > 0.0) yfov = radians(a.yfov_deg);
    if (!a.camera_pos.empty()) {
        const auto p = parse_numbers("--camera-pos", a.camera_pos, 3, "x,y,z");
        job.fixed_pose.position = dvec3(p[0], p[1], p[2]);
        if (!a.camera_quat.empty()) {
            const auto q = parse_numbers("--camera-quat", a.camera_quat, 4, "w,x,y,z");
            const dquat quat(q[0], q[1], q[2], q[3]);
            const double len = std::sqrt(glm::dot(quat, quat));
            if (std::abs(len - 1.0) > 1e-3)
                throw input_error("--camera-quat", "not a unit quaternion", "|q| = 1 within 1e-3", "|q| = " + std::to_string(len));
            job.fixed_pose.orientation = glm::normalize(quat);
        } else {
            const dvec3 c(scene.bounds.empty() ? vec3(0.0f) : scene.bounds.centre());
            job.fixed_pose.orientation = look_at(job.fixed_pose.position, c, dvec3(0.0, 1.0, 0.0));
        }
        job.camera_description = "--camera-pos/--camera-quat";
    } else if (job.path) {
        if (!yfov) yfov = job.path->yfov_rad();
        job.camera_description = "camera path " + a.path;
    } else if (!a.orbit.empty()) {
        job.camera_description = "--orbit " + a.orbit + " around the scene's bounds";
    } else if (!scene.cameras.empty() && a.camera != "auto") {
        job.fixed_pose = scene.cameras.front().pose;
        if (!yfov) yfov = scene.cameras.front().yfov_rad;
        aspect = scene.cameras.front().aspect;
        job.camera_description = "glTF camera '" + scene.cameras.front().name + "'";
    }
    job.projection.yfov_rad = yfov.value_or(radians(40.0));

    // Resolution: default 640 wide; a missing side follows the camera's aspect (4:3 by default).
    const double asp = aspect.value_or(4.0 / 3.0);
    int w = a.width, h = a.height;
    if (w == 0 && h == 0) w = 640;
    if (w == 0) w = std::max(1, int(std::lround(h * asp)));
    if (h == 0) h = std::max(1, int(std::lround(w / asp)));
    job.projection.width = w;
    job.projection.height = h;
    if (!a.orbit.empty()) {
        job.path = orbit_camera_path(scene, a.orbit, a.orbit_elevation_deg, job.projection.yfov_rad, job.projection.aspect(), a.fps);
        job.fps = a.fps;
    } else if (a.camera_pos.empty() && !job.path && (scene.cameras.empty() || a.camera == "auto")) {
        job.fixed_pose = framing_pose(scene, job.projection.yfov_rad, job.projection.aspect());
        job.camera_description = "a camera framing the scene bounds";
    }

    // Memory: the output buffers of two frames (one rendering while the last is written) and
    // the EXR copy being written. Refuse what cannot fit.
    const double per_frame = 16.0 /*rgba*/ + (job.aovs.empty() && !a.denoise ? 0.0 : 40.0 /*albedo, normal, position, depth*/) +
                             (a.denoise ? 36.0 : 0.0) /*half-buffers, noisy*/;
    const double per_pixel = 2.0 * per_frame + 16.0 + (job.aovs.empty() ? 0.0 : 40.0) /*exr copy*/;
    const double need = double(w) * double(h) * per_pixel;
    const uint64_t have = physical_memory_bytes();
    if (have && need > 0.75 * double(have)) {
        char msg[160];
        std::snprintf(msg, sizeof msg, "about %.1f GB for a %dx%d frame; this process may use %.1f GB (memory, ulimit -v, cgroup)",
                      need / 1e9, w, h, double(have) / 1e9);
        throw input_error("--width/--height", "the frame would exceed memory", "a resolution that fits in memory", msg);
    }
    if (double(w) * double(h) * double(a.spp) > 1e15)
        throw input_error("--spp", "width x height x spp is beyond what can be counted", "fewer samples", std::to_string(a.spp));

    // Frames: all of the path unless selected; a pose without a path renders one frame. The
    // user names output frame numbers (path frame + --frame-offset); the job keeps path frames.
    job.frame_offset = a.frame_offset;
    const int count = job.path ? job.path->frame_count() : 1;
    if (!job.path && !a.frames.empty()) throw input_error("--frames", "needs --path", "a camera path to take frames from");
    if (!job.path && !a.frame.empty() && a.frame != std::to_string(a.frame_offset))
        throw input_error("--frame", "needs --path", "a camera path to take the frame from");
    const std::vector<int> selected = select_frames(count, a.frame_offset, a.frame, a.frames, a.shard);
    for (int f : selected) job.frames.push_back(f - job.frame_offset);
    // Every pose the render will use must be finite and within the extent limit, also the shutter's
    // end (a path can turn finite keys into an overflow in between).
    if (job.path)
        for (int f : job.frames)
            for (const double t : {double(f), double(f) + a.shutter}) {
                const CameraPose p = job.path->pose_at(t);
                const bool ok = glm::all(glm::lessThanEqual(glm::abs(p.position), dvec3(1e15))) &&
                                std::isfinite(p.orientation.w) && std::isfinite(p.orientation.x) &&
                                std::isfinite(p.orientation.y) && std::isfinite(p.orientation.z);
                if (!ok)
                    throw input_error(job.camera_description, "the camera pose of frame " + std::to_string(job.output_number(f)) +
                                      " is not finite or is beyond 1e15 m", "a path whose every pose is finite and within +-1e15");
            }
    if (job.frames.size() > 1 && !has_frame_field(a.out))
        throw input_error("--out " + a.out, "several frames need a frame number in the file name",
                          "a pattern such as out/frame_####.exr or out/frame_%04d.exr");

    if (!std::isfinite(a.env_rotate_deg) || std::abs(a.env_rotate_deg) > 1e6)
        throw input_error("--env-rotate", "out of range", "finite degrees", std::to_string(a.env_rotate_deg));
    if (!(a.env_strength >= 0.0 && a.env_strength <= 1e9))
        throw input_error("--env-strength", "out of range", "0 <= S <= 1e9", std::to_string(a.env_strength));
    job.environment = make_environment(a.env).rotated(float(radians(a.env_rotate_deg))).scaled(float(a.env_strength));
    job.settings.film_transparent = a.film_transparent;
    job.shutter = a.shutter;
    if (a.shutter > 0.0 && !job.path)
        a.warn("--shutter without --path: the camera does not move, no motion blur");
    job.settings.width = w;
    job.settings.height = h;
    job.settings.spp = a.spp;
    job.settings.max_depth = a.max_depth;
    job.settings.seed = a.seed;
    job.settings.threads = a.threads;
    job.settings.fixed_seed = a.seed_mode == "fixed";
    job.denoise = a.denoise;
    job.settings.aovs = !job.aovs.empty() || a.denoise;
    job.settings.half_buffers = a.denoise || std::find(job.aovs.begin(), job.aovs.end(), "halves") != job.aovs.end();

    Fingerprint& fp = job.fingerprint;
    fp.scene = ContentHash::to_hex(scene.content_hash);
    if (!a.camera_pos.empty())
        fp.camera = "pose " + format_g(job.fixed_pose.position.x) + "," + format_g(job.fixed_pose.position.y) + "," +
                    format_g(job.fixed_pose.position.z) + " " + format_g(job.fixed_pose.orientation.w) + "," +
                    format_g(job.fixed_pose.orientation.x) + "," + format_g(job.fixed_pose.orientation.y) + "," +
                    format_g(job.fixed_pose.orientation.z);
    else if (gltf_path) fp.camera = a.path + " fps=" + format_g(a.fps);  // the animation is in the scene's content
    else if (!a.orbit.empty()) fp.camera = "orbit " + a.orbit + " elevation=" + format_g(a.orbit_elevation_deg);  // bounds: the scene's
    else if (job.path) fp.camera = "path " + file_hash(a.path);
    else if (!scene.cameras.empty() && a.camera != "auto") fp.camera = "gltf camera 0";
    else fp.camera = "framing";
    if (job.environment.is_constant()) {
        const vec3 c = job.environment.eval(vec3(0.0f, 1.0f, 0.0f));
        fp.environment = "rgb " + format_g(c.x, 9) + "," + format_g(c.y, 9) + "," + format_g(c.z, 9);
    } else {
        fp.environment = (a.env == "studio" ? std::string("studio") : "map " + file_hash(a.env)) + " rotate=" +
                         format_g(a.env_rotate_deg) + " strength=" + format_g(a.env_strength);
    }
    if (a.film_transparent) fp.environment += " transparent";
    if (!folder.empty() && !fs::is_directory(folder, ec)) {
        fs::create_directories(folder, ec);
        if (ec) throw input_error("--out " + a.out, "cannot create the output folder", "a folder path you may write to", ec.message());
    }

    std::vector<std::string> aovs_sorted = job.aovs;  // the same layers whatever order they were asked in
    std::sort(aovs_sorted.begin(), aovs_sorted.end());
    std::string aov_list;
    for (const std::string& name : aovs_sorted) aov_list += (aov_list.empty() ? "" : ",") + name;
    fp.settings = "width=" + std::to_string(w) + ";height=" + std::to_string(h) + ";spp=" + std::to_string(a.spp) +
                  ";maxDepth=" + std::to_string(a.max_depth) + ";seed=" + std::to_string(a.seed) +
                  ";shutter=" + format_g(a.shutter) + ";yfovDeg=" + format_g(degrees(job.projection.yfov_rad)) +
                  ";fps=" + format_g(job.fps) + ";aovs=" + aov_list + ";pixelType=" + (a.use_float ? "float" : "half") +
                  (job.compression == ExrCompression::dwaa ? ";lossy=dwaa" : "") +
                  (a.seed_mode == "fixed" ? ";seedMode=fixed" : "") + (a.denoise ? ";denoise=nfor1" : "");  // absent when off: older frames still resume
    return job;
}

std::string Fingerprint::digest() const {
    return ContentHash().add(scene).add(camera).add(environment).add(settings).add(version).hex();
}

std::vector<std::pair<std::string, std::string>> Fingerprint::attributes() const {
    return {{"fingerprint", digest()}, {"sceneHash", scene}, {"camera", camera},
            {"environment", environment}, {"settings", settings}};  // orbitrace:version is written for every frame
}

std::optional<Fingerprint> Fingerprint::from_header(const ExrImage& image) {
    auto text = [&](const char* key) -> std::optional<std::string> {
        const ExrAttributeValue* v = image.find_attribute(std::string("orbitrace:") + key);
        if (!v || !std::holds_alternative<std::string>(*v)) return std::nullopt;
        return std::get<std::string>(*v);
    };
    Fingerprint fp;
    const auto digest = text("fingerprint"), scene = text("sceneHash"), camera = text("camera"),
               env = text("environment"), settings = text("settings"), version = text("version");
    if (!digest || !scene || !camera || !env || !settings || !version) return std::nullopt;
    fp.scene = *scene;
    fp.camera = *camera;
    fp.environment = *env;
    fp.settings = *settings;
    fp.version = *version;
    if (fp.digest() != *digest) return std::nullopt;  // edited by hand: not to be trusted
    return fp;
}

std::string Fingerprint::differences_from(const Fingerprint& before) const {
    std::vector<std::string> d;
    if (scene != before.scene) d.push_back("the scene's content");
    if (camera != before.camera)
        d.push_back(camera.rfind("path ", 0) == 0 && before.camera.rfind("path ", 0) == 0
                        ? "the camera path's content" : "the camera ('" + before.camera + "' -> '" + camera + "')");
    if (environment != before.environment) d.push_back("the environment ('" + before.environment + "' -> '" + environment + "')");
    const auto now = split_settings(settings), then = split_settings(before.settings);
    for (const auto& [key, value] : now) {
        const std::string* old = find_setting(then, key);
        if (!old || *old != value)
            d.push_back(key + " " + (!old ? "unset" : old->empty() ? "none" : *old) + " -> " + (value.empty() ? "none" : value));
    }
    for (const auto& [key, value] : then)
        if (!find_setting(now, key)) d.push_back(key + " " + value + " -> unset");
    if (version != before.version) d.push_back("orbitrace version " + before.version + " -> " + version);
    std::string out;
    for (const std::string& s : d) out += (out.empty() ? "" : ", ") + s;
    return out;
}

fs::path RenderJob::output_for(int frame) const {
    return has_frame_field(out_pattern) ? fs::path(frame_filename(out_pattern, output_number(frame))) : fs::path(out_pattern);
}

FrameCamera RenderJob::camera_for(int frame) const {
    FrameCamera cam;
    cam.projection = projection;
    cam.pose = fixed_pose;
    cam.path = path ? &*path : nullptr;
    cam.frame = frame;
    cam.shutter = shutter;
    return cam;
}

FrameInfo RenderJob::frame_info(int frame, const FrameCamera& camera) const {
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
    info.string_attributes.emplace_back("commandLine", command_line());
    info.capture_date = utc_capture_date();
    return info;
}

void remove_stale_temp_files(const RenderJob& job, int frame) { remove_abandoned_temp_files(job.output_for(frame)); }

OutputState inspect_output(const RenderJob& job, int frame, std::string* why) {
    const fs::path file = job.output_for(frame);
    std::error_code ec;
    if (!fs::exists(file, ec)) return OutputState::missing;
    auto verdict = [why](OutputState state, const std::string& reason) {
        if (why) *why = reason;
        return state;
    };
    try {
        const ExrImage img = read_exr(file);
        const auto* f = img.find_attribute("orbitrace:frame");
        const int number = job.output_number(frame);
        if (!f || !std::holds_alternative<int>(*f) || std::get<int>(*f) != number)
            return verdict(OutputState::invalid, "it is not frame " + std::to_string(number) + " of an orbitrace render");
        for (const std::string& a : job.aovs)
            if (!img.find_layer(a == "halves" ? "half0" : a)) return verdict(OutputState::invalid, "it has no " + a + " layer");
        const std::optional<Fingerprint> before = Fingerprint::from_header(img);
        if (!before)
            return verdict(OutputState::stale, "it has no valid fingerprint (written by an older orbitrace or another program)");
        if (before->digest() != job.fingerprint.digest())
            return verdict(OutputState::stale, "it was rendered with other inputs: " + job.fingerprint.differences_from(*before));
        if (img.width != job.settings.width || img.height != job.settings.height)
            return verdict(OutputState::invalid, "its size differs from its fingerprint's");
        return OutputState::complete;
    } catch (const std::exception& e) {
        return verdict(OutputState::invalid, std::string("it cannot be read (") + e.what() + ")");
    }
}

}  // namespace orbitrace::cli
