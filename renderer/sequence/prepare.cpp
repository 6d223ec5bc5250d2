// prepare_sequence: every check of a sequence before any work, then the scene, the camera, the
// frames, the environment and the fingerprint. Errors name the render flag that sets the field.
#include "sequence/sequence.h"

#include "camera/frame_range.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/numbers.h"
#include "imageio/image.h"
#include "imageio/sequence.h"
#include "scene/gltf_loader.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace orbitrace {

namespace fs = std::filesystem;

namespace {

// The content hash of a file the render reads (a camera path, an environment map).
std::string file_hash(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw input_error(file.string(), "cannot read", "a readable file", std::strerror(errno));
    ContentHash h;
    std::vector<uint8_t> buf(1 << 16);
    while (in) {
        in.read(reinterpret_cast<char*>(buf.data()), std::streamsize(buf.size()));
        h.add(std::span(buf.data(), size_t(in.gcount())));
    }
    return h.hex();
}

Environment make_environment(const EnvironmentSpec::Source& source) {
    if (const vec3* c = std::get_if<vec3>(&source)) {
        if (!all_finite(*c) || glm::any(glm::lessThan(*c, vec3(0.0f))))
            throw input_error("--env", "negative or non-finite radiance", "values >= 0",
                              format_number(c->x, 9) + "," + format_number(c->y, 9) + "," + format_number(c->z, 9));
        return Environment::constant(*c);
    }
    if (std::holds_alternative<StudioEnvironment>(source)) return Environment::studio();
    const fs::path& file = std::get<fs::path>(source);
    std::error_code ec;
    if (!fs::exists(file, ec))
        throw input_error("--env " + file.string(), "file not found", "R,G,B, studio or an equirectangular .exr/.hdr image");
    const Image img = read_image(file.string());
    if (img.channels < 1) throw input_error("--env " + file.string(), "image has no channels");
    return Environment::equirect(img.width, img.height, img.channels, img.pixels);
}

// camera/'s framing pose of the scene's bounds (of a unit cube about the origin when empty).
CameraPose scene_framing_pose(const Scene& scene, double yfov_rad, double aspect) {
    const Bounds b = scene.bounds.empty() ? Bounds{vec3(-1.0f), vec3(1.0f)} : scene.bounds;
    return framing_pose(dvec3(b.centre()), std::max(double(b.radius()), 1e-3), yfov_rad, aspect);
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

std::string gltf_path_text(const GltfAnimationCamera& a) { return a.node.empty() ? std::string("gltf") : "gltf:" + a.node; }

// The output: an .exr name in a folder we can write to (created later, once every check passed).
void check_output(const std::string& output) {
    const fs::path out(output);
    std::string ext = out.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext != ".exr") throw input_error("--out " + output, "not an OpenEXR file name", "a name ending in .exr", "'" + out.extension().string() + "'");
    // A missing output folder is created (as Blender does); here only that it can be: its
    // nearest existing ancestor is a folder we may write to.
    const fs::path folder = out.parent_path();
    std::error_code ec;
    fs::path existing = folder;
    while (!existing.empty() && !fs::exists(existing, ec)) existing = existing.parent_path();
    if (!existing.empty() && !fs::is_directory(existing, ec))
        throw input_error("--out " + output, "cannot create the output folder", "a folder path", "'" + existing.string() + "' is a file");
    if (!writable_folder(existing))
        throw input_error("--out " + output, existing == folder ? "output folder cannot be written" : "cannot create the output folder",
                          "a folder you may write to", "'" + (existing.empty() ? std::string(".") : existing.string()) + "' is not writable");
}

void check_settings(const SequenceSpec& s) {
    if (s.spp < 1) throw input_error("--spp", "must be at least 1", "an integer >= 1", std::to_string(s.spp));
    if (s.width < 0 || s.height < 0)
        throw input_error(s.width < 0 ? "--width" : "--height", "must be positive", "an integer >= 1",
                          std::to_string(s.width < 0 ? s.width : s.height));
    if (s.max_depth < 0) throw input_error("--max-depth", "must not be negative", "an integer >= 0", std::to_string(s.max_depth));
    if (s.threads < 0 || s.threads > 1024)
        throw input_error("--threads", "out of range", "0 (all cores) or a count up to 1024", std::to_string(s.threads));
    if (!(s.shutter >= 0.0 && s.shutter <= 1.0))
        throw input_error("--shutter", "out of range", "a fraction of a frame in [0, 1]", std::to_string(s.shutter));
    if (s.yfov_deg != 0.0 && !(s.yfov_deg > 0.0 && s.yfov_deg < 180.0))
        throw input_error("--yfov-deg", "out of range", "0 < degrees < 180", std::to_string(s.yfov_deg));
    for (const std::string& name : s.aovs) {
        const auto& known = known_aovs();
        if (std::find(known.begin(), known.end(), name) == known.end())
            throw input_error("--aov", "unknown AOV", "a comma-separated list of albedo, normal, depth, position, halves", "'" + name + "'");
    }
    if (!(s.noise_threshold >= 0.0 && s.noise_threshold <= 1.0))
        throw input_error("--noise-threshold", "out of range", "a relative error in (0, 1], e.g. 0.01 (0: off)",
                          std::to_string(s.noise_threshold));
    if (s.min_spp < 0 || s.min_spp > s.spp)
        throw input_error("--min-spp", "out of range", "0 <= N <= --spp " + std::to_string(s.spp), std::to_string(s.min_spp));
    if (s.min_spp > 0 && s.noise_threshold == 0.0 && s.time_limit_s == 0.0)
        throw input_error("--min-spp", "given without --noise-threshold", "--noise-threshold T as well");
    if (!(s.time_limit_s >= 0.0 && s.time_limit_s <= 1e7))
        throw input_error("--time-limit", "out of range", "seconds per frame, 0 < S <= 1e7", std::to_string(s.time_limit_s));
    const EnvironmentSpec& env = s.environment;
    if (!std::isfinite(env.rotate_deg) || std::abs(env.rotate_deg) > 1e6)
        throw input_error("--env-rotate", "out of range", "finite degrees", std::to_string(env.rotate_deg));
    if (!(env.strength >= 0.0 && env.strength <= 1e9))
        throw input_error("--env-strength", "out of range", "0 <= S <= 1e9", std::to_string(env.strength));
    double fps = 24.0;
    if (const auto* g = std::get_if<GltfAnimationCamera>(&s.camera)) fps = g->fps;
    if (const auto* o = std::get_if<OrbitCamera>(&s.camera)) {
        fps = o->fps;
        if (!(o->elevation_deg > -90.0 && o->elevation_deg < 90.0))
            throw input_error("--orbit-elevation", "out of range", "-90 < degrees < 90", std::to_string(o->elevation_deg));
    }
    if (!(fps > 0.0 && fps <= 1000.0)) throw input_error("--fps", "out of range", "0 < fps <= 1000", std::to_string(fps));
}

std::string fingerprint_settings(const SequenceSpec& s, const SequenceJob& job) {
    std::vector<std::string> aovs_sorted = job.aovs;  // the same layers whatever order they were asked in
    std::sort(aovs_sorted.begin(), aovs_sorted.end());
    std::string aov_list;
    for (const std::string& name : aovs_sorted) aov_list += (aov_list.empty() ? "" : ",") + name;
    return "width=" + std::to_string(job.settings.width) + ";height=" + std::to_string(job.settings.height) +
           ";spp=" + std::to_string(s.spp) + ";maxDepth=" + std::to_string(s.max_depth) + ";seed=" + std::to_string(s.seed) +
           ";shutter=" + format_number(s.shutter) + ";yfovDeg=" + format_number(degrees(job.projection.yfov_rad)) +
           ";fps=" + format_number(job.fps) + ";aovs=" + aov_list +
           (job.projection.orthographic() ? ";orthoYmag=" + format_number(job.projection.ortho_ymag) : "") +
           ";pixelType=" + (s.pixel_type == ExrPixelType::float32 ? "float" : "half") +
           (job.compression == ExrCompression::dwaa ? ";lossy=dwaa" : "") +
           (s.fixed_seed ? ";seedMode=fixed" : "") + (s.denoise ? ";denoise=nfor8" : "") +
           (s.texture_mips ? "" : ";textureFilter=exact") +
           (s.light_selection == LightSelection::power ? ";lightSampler=power" : "") +
           (s.noise_threshold > 0.0 ? ";noiseThreshold=" + format_number(s.noise_threshold) + ";minSpp=" + std::to_string(s.min_spp) : "") +
           (s.time_limit_s > 0.0 ? ";timeLimit=" + format_number(s.time_limit_s) : "");  // absent when off: older frames still resume
}

std::string fingerprint_camera(const SequenceSpec& s, const SequenceJob& job, const Scene& scene) {
    if (std::holds_alternative<FixedCamera>(s.camera)) {
        const CameraPose& p = job.fixed_pose;
        return "pose " + format_number(p.position.x) + "," + format_number(p.position.y) + "," + format_number(p.position.z) + " " +
               format_number(p.orientation.w) + "," + format_number(p.orientation.x) + "," + format_number(p.orientation.y) + "," +
               format_number(p.orientation.z);
    }
    if (const auto* g = std::get_if<GltfAnimationCamera>(&s.camera))
        return gltf_path_text(*g) + " fps=" + format_number(g->fps);  // the animation is in the scene's content
    if (const auto* o = std::get_if<OrbitCamera>(&s.camera))
        return "orbit " + o->orbit + " elevation=" + format_number(o->elevation_deg);  // bounds: the scene's
    if (const auto* p = std::get_if<PathFileCamera>(&s.camera)) return "path " + file_hash(p->file);
    if (std::holds_alternative<SceneFileCamera>(s.camera) && !scene.cameras.empty()) return "gltf camera 0";
    return "framing";
}

std::string fingerprint_environment(const EnvironmentSpec& env, const Environment& made) {
    std::string out;
    if (made.is_constant()) {
        const vec3 c = made.eval(vec3(0.0f, 1.0f, 0.0f));
        out = "rgb " + format_number(c.x, 9) + "," + format_number(c.y, 9) + "," + format_number(c.z, 9);
    } else {
        const auto* file = std::get_if<fs::path>(&env.source);
        out = (file ? "map " + file_hash(*file) : std::string("studio")) + " rotate=" + format_number(env.rotate_deg) +
              " strength=" + format_number(env.strength);
    }
    if (env.film_transparent) out += " transparent";
    return out;
}

}  // namespace

void print_warning(const std::string& message) { std::fprintf(stderr, "orbitrace: warning: %s\n", message.c_str()); }

EnvironmentSpec::Source parse_environment_source(const std::string& text, const std::string& place) {
    if (text.empty()) return vec3(0.0f);
    if (text == "studio") return StudioEnvironment{};
    const bool numeric = text.find_first_not_of("0123456789.,-+eE ") == std::string::npos;
    if (!numeric) return fs::path(text);
    const size_t commas = size_t(std::count(text.begin(), text.end(), ','));
    const std::vector<double> v = parse_number_list(place, text, commas == 0 ? 1 : 3, "(R,G,B or a single grey value)");
    const vec3 c = v.size() == 1 ? vec3(float(v[0])) : vec3(float(v[0]), float(v[1]), float(v[2]));
    if (glm::any(glm::lessThan(c, vec3(0.0f)))) throw input_error(place, "negative radiance", "values >= 0", "'" + text + "'");
    return c;
}

CameraPath orbit_camera_path(const Scene& scene, const OrbitCamera& orbit, double yfov_rad, double aspect) {
    const std::string& spec = orbit.orbit;
    const std::string expected = "AXIS[:DEG_PER_FRAME] with AXIS x, y, z, xy or AX,AY,AZ and 0 < DEG <= 360";
    const size_t colon = spec.find(':');
    const std::string axis_text = spec.substr(0, colon);
    double deg = 3.0;
    if (colon != std::string::npos) {
        const std::string d = spec.substr(colon + 1);
        const auto [ptr, ec] = std::from_chars(d.data(), d.data() + d.size(), deg);
        // At most 2^24 frames (as a path file), so the frame count is a number an int holds.
        if (ec != std::errc() || ptr != d.data() + d.size() || !(deg >= 360.0 / 16777216.0 && deg <= 360.0))
            throw input_error("--orbit", "bad degrees per frame", expected + " (at most 2^24 frames)", "'" + spec + "'");
    }
    std::vector<dvec3> axes;  // applied in this order each frame
    if (axis_text == "x") axes = {dvec3(1, 0, 0)};
    else if (axis_text == "y") axes = {dvec3(0, 1, 0)};
    else if (axis_text == "z") axes = {dvec3(0, 0, 1)};
    else if (axis_text == "xy") axes = {dvec3(0, 1, 0), dvec3(1, 0, 0)};  // the blog's: y, then x
    else if (axis_text.find(',') != std::string::npos) {
        const auto v = parse_number_list("--orbit", axis_text, 3, "AX,AY,AZ");
        const dvec3 axis(v[0], v[1], v[2]);
        if (!(glm::length(axis) > 1e-12)) throw input_error("--orbit", "zero-length axis", expected, "'" + spec + "'");
        axes = {glm::normalize(axis)};
    } else {
        throw input_error("--orbit", "unknown axis", expected, "'" + spec + "'");
    }
    if (!(orbit.elevation_deg > -90.0 && orbit.elevation_deg < 90.0))
        throw input_error("--orbit-elevation", "out of range", "-90 < degrees < 90", std::to_string(orbit.elevation_deg));
    if (scene.bounds.empty()) throw input_error("--orbit", "the scene has no geometry to orbit", "a scene with triangles");
    const dvec3 centre(scene.bounds.centre());
    const double r = std::max(double(scene.bounds.radius()), 1e-6 * std::max(1.0, glm::length(centre)));
    const double e = radians(orbit.elevation_deg);
    const dvec3 eye = centre + fit_distance(r, yfov_rad, aspect) * dvec3(0.0, std::sin(e), std::cos(e));
    const CameraPose start{eye, look_at(eye, centre, dvec3(0.0, 1.0, 0.0))};
    std::vector<Move> moves;
    for (const dvec3& axis : axes) moves.push_back(OrbitMove{centre, axis, radians(deg)});
    const int frames = std::max(1, int(std::lround(360.0 / deg)));
    return CameraPath::from_moves(frames, orbit.fps, start, std::move(moves), yfov_rad);
}

// The scene's own animation, played on the first camera's node or on the named node (a camera
// node or any other, to ride along with it), sampled at frame / fps from the first key time on.
// Parents' animations apply too.
CameraPath gltf_camera_path(std::shared_ptr<const Scene> scene, const GltfAnimationCamera& animation, const WarningSink& warn,
                            int32_t* node_out) {
    const std::string flag = "--path " + gltf_path_text(animation);
    int32_t node = -1;
    if (!animation.node.empty()) {
        const std::string& name = animation.node;
        node = scene->find_node(name);
        // Unnamed nodes (common in exported files) are reached by their glTF index.
        if (node < 0 && name.find_first_not_of("0123456789") == std::string::npos && name.size() < 9 &&
            std::stoi(name) < int(scene->nodes.size()))
            node = std::stoi(name);
        if (node < 0) {
            std::string names;
            for (const SceneNode& n : scene->nodes)
                if (!n.name.empty()) names += (names.empty() ? "" : ", ") + n.name;
            throw input_error(flag, "no node named '" + name + "' in " + scene->file.string(),
                              "a node index 0.." + std::to_string(int(scene->nodes.size()) - 1) + " or one of: " +
                                  (names.empty() ? std::string("(the nodes have no names)") : names));
        }
    } else {
        if (scene->cameras.empty())
            throw input_error(flag, scene->file.string() + " has no perspective camera",
                              "a scene with a camera, or gltf:NODE to follow a named node");
        node = scene->cameras.front().node;
    }
    if (node_out) *node_out = node;
    std::optional<double> yfov;
    if (scene->nodes[node].camera >= 0) yfov = scene->cameras[scene->nodes[node].camera].yfov_rad;
    const auto [t0, t1] = scene->node_animation_span(node);
    if (t1 <= t0) warn(flag + ": node '" + scene->nodes[node].name + "' is not animated; every frame is the same");
    const double fps = animation.fps;
    const double span_frames = std::floor((t1 - t0) * fps + 1e-9);  // key times are finite floats, the product may not fit an int
    if (!(span_frames < 16777216.0))
        throw input_error(flag, "the animation is too long", "at most 2^24 frames at --fps " + format_number(fps),
                          format_number(t1 - t0) + " s");
    const int frames = std::max(1, int(span_frames) + 1);
    const double start = t0;
    return CameraPath::from_function(
        frames, fps, [scene, node, start, fps](double frame) { return pose_from_matrix(scene->node_world_at(node, start + frame / fps)); },
        yfov);
}

SequenceJob prepare_sequence(const SequenceSpec& s, const WarningSink& warn) {
    SequenceJob job;
    // Fields first: cheap checks before the scene is loaded.
    check_settings(s);
    job.compression = s.compression;
    job.pixel_type = s.pixel_type;
    for (const std::string& name : s.aovs)
        if (std::find(job.aovs.begin(), job.aovs.end(), name) == job.aovs.end()) job.aovs.push_back(name);
    if (!s.output.empty()) check_output(s.output);
    job.out_pattern = s.output;
    job.command_line = s.command_line;

    // Camera path before the scene: a bad path file fails fast.
    const auto* path_file = std::get_if<PathFileCamera>(&s.camera);
    const auto* animation = std::get_if<GltfAnimationCamera>(&s.camera);
    const auto* orbit = std::get_if<OrbitCamera>(&s.camera);
    const auto* fixed = std::get_if<FixedCamera>(&s.camera);
    if (path_file) {
        job.path = load_camera_path(path_file->file);
        job.fps = job.path->fps();
    }

    job.scene_file = s.scene.string();
    LoadOptions load_options;
    load_options.warn = warn;
    load_options.allow_outside_uris = s.allow_outside_uris;
    load_options.variant = s.variant;
    load_options.texture_cache_dir = s.cache_dir;
    load_options.mesh_cache_dir = s.cache_dir;
    job.scene = std::make_shared<const Scene>(load_gltf(s.scene, load_options));
    const Scene& scene = *job.scene;
    int32_t animated_node = -1;  // --path gltf: the node it follows
    if (animation) {
        job.path = gltf_camera_path(job.scene, *animation, warn, &animated_node);
        job.fps = animation->fps;
    }
    if (job.path && job.path->scene_relative()) {  // "pivot": "bounds_center" / "distance": "fit"
        if (scene.bounds.empty())
            throw input_error("--path " + path_file->file.string(), "a scene-relative path needs geometry to place it on",
                              "a scene with triangles");
        PathPlacement placement;
        placement.centre = dvec3(scene.bounds.centre());
        placement.radius = std::max(double(scene.bounds.radius()), 1e-6 * std::max(1.0, glm::length(placement.centre)));
        if (s.yfov_deg > 0.0) placement.yfov_rad = radians(s.yfov_deg);
        // The aspect the resolution below will have: a path gives none, so 4:3 unless both sides are given.
        if (s.width > 0 && s.height > 0) placement.aspect = double(s.width) / double(s.height);
        job.path = load_camera_path(path_file->file, &placement);
    }

    // The camera's field of view and aspect: from the flags, the path or the scene's first camera.
    std::optional<double> yfov;
    std::optional<double> aspect;
    if (s.yfov_deg > 0.0) yfov = radians(s.yfov_deg);
    const bool use_scene_camera = std::holds_alternative<SceneFileCamera>(s.camera) && !scene.cameras.empty();
    if (fixed) {
        job.fixed_pose.position = fixed->position;
        if (fixed->orientation) {
            job.fixed_pose.orientation = checked_unit_quaternion(*fixed->orientation, "--camera-rotation");
        } else {
            const dvec3 c(scene.bounds.empty() ? vec3(0.0f) : scene.bounds.centre());
            job.fixed_pose.orientation = look_at(job.fixed_pose.position, c, dvec3(0.0, 1.0, 0.0));
        }
        if (!glm::all(glm::lessThanEqual(glm::abs(fixed->position), dvec3(1e15))))
            throw input_error("--camera-pos", "out of range", "finite coordinates within +-1e15 m");
        job.camera_description = "--camera-pos/--camera-quat";
    } else if (job.path) {
        if (!yfov) yfov = job.path->yfov_rad();
        job.camera_description = path_file ? "camera path " + path_file->file.string() : "--path " + gltf_path_text(*animation);
        // --path gltf on an orthographic camera's node keeps its projection (view rectangle and
        // aspect) as rendering that camera does; the animation moves it.
        if (animation) {
            const int32_t cam = animated_node >= 0 ? scene.nodes[size_t(animated_node)].camera : -1;
            if (cam >= 0 && scene.cameras[size_t(cam)].ortho_ymag > 0.0) {
                job.projection.ortho_ymag = scene.cameras[size_t(cam)].ortho_ymag;
                aspect = scene.cameras[size_t(cam)].aspect;
                job.camera_description += " (orthographic)";
                if (s.yfov_deg > 0.0)
                    warn("--yfov-deg: the animated camera is orthographic (ymag " + format_number(job.projection.ortho_ymag) +
                         " m); the field of view does not apply");
            }
        }
    } else if (orbit) {
        job.camera_description = "--orbit " + orbit->orbit + " around the scene's bounds";
    } else if (use_scene_camera) {
        job.fixed_pose = scene.cameras.front().pose;
        if (!yfov) yfov = scene.cameras.front().yfov_rad;
        aspect = scene.cameras.front().aspect;
        job.projection.ortho_ymag = scene.cameras.front().ortho_ymag;
        job.camera_description = (job.projection.orthographic() ? "orthographic glTF camera '" : "glTF camera '") +
                                 scene.cameras.front().name + "'";
        if (job.projection.orthographic() && s.yfov_deg > 0.0)
            warn("--yfov-deg: the scene's camera is orthographic (ymag " + format_number(job.projection.ortho_ymag) +
                 " m); the field of view does not apply");
    }
    job.projection.yfov_rad = yfov.value_or(radians(40.0));

    // Resolution: default 640 wide; a missing side follows the camera's aspect (4:3 by default).
    const double asp = aspect.value_or(4.0 / 3.0);
    int w = s.width, h = s.height;
    if (w == 0 && h == 0) w = 640;
    if (w == 0) w = std::max(1, int(std::lround(h * asp)));
    if (h == 0) h = std::max(1, int(std::lround(w / asp)));
    job.projection.width = w;
    job.projection.height = h;
    if (orbit) {
        job.path = orbit_camera_path(scene, *orbit, job.projection.yfov_rad, job.projection.aspect());
        job.fps = orbit->fps;
    } else if (!fixed && !job.path && !use_scene_camera) {
        job.fixed_pose = scene_framing_pose(scene, job.projection.yfov_rad, job.projection.aspect());
        job.camera_description = "a camera framing the scene bounds";
    }

    // Memory: the output buffers of two frames (one rendering while the last is written) and
    // the EXR copy being written. Refuse what cannot fit.
    const double per_frame = 16.0 /*rgba*/ + (job.aovs.empty() && !s.denoise ? 0.0 : 40.0 /*albedo, normal, position, depth*/) +
                             (s.denoise ? 36.0 : 0.0) /*half-buffers, noisy*/ +
                             (s.noise_threshold > 0.0 || s.time_limit_s > 0.0 ? 200.0 : 0.0) /*adaptive sums, spp*/;
    const double per_pixel = 2.0 * per_frame + 16.0 + (job.aovs.empty() ? 0.0 : 40.0) /*exr copy*/;
    const double need = double(w) * double(h) * per_pixel;
    const uint64_t have = physical_memory_bytes();
    if (have && need > 0.75 * double(have)) {
        char msg[160];
        std::snprintf(msg, sizeof msg, "about %.1f GB for a %dx%d frame; this process may use %.1f GB (memory, ulimit -v, cgroup)",
                      need / 1e9, w, h, double(have) / 1e9);
        throw input_error("--width/--height", "the frame would exceed memory", "a resolution that fits in memory", msg);
    }
    if (double(w) * double(h) * double(s.spp) > 1e15)
        throw input_error("--spp", "width x height x spp is beyond what can be counted", "fewer samples", std::to_string(s.spp));

    // Frames: all of the path unless selected; a pose without a path renders one frame. The
    // user names output frame numbers (path frame + frame_offset); the job keeps path frames.
    job.frame_offset = s.frame_offset;
    const int count = job.path ? job.path->frame_count() : 1;
    if (!job.path && !s.frames.empty()) throw input_error("--frames", "needs --path", "a camera path to take frames from");
    if (!job.path && !s.frame.empty() && s.frame != std::to_string(s.frame_offset))
        throw input_error("--frame", "needs --path", "a camera path to take the frame from");
    const std::vector<int> selected = select_frames(count, s.frame_offset, s.frame, s.frames, s.shard);
    for (int f : selected) job.frames.push_back(f - job.frame_offset);
    // Every pose the render will use must be finite and within the extent limit, also the shutter's
    // end (a path can turn finite keys into an overflow in between).
    if (job.path)
        for (int f : job.frames)
            for (const double t : {double(f), double(f) + s.shutter}) {
                const CameraPose p = job.path->pose_at(t);
                const bool ok = glm::all(glm::lessThanEqual(glm::abs(p.position), dvec3(1e15))) &&
                                std::isfinite(p.orientation.w) && std::isfinite(p.orientation.x) &&
                                std::isfinite(p.orientation.y) && std::isfinite(p.orientation.z);
                if (!ok)
                    throw input_error(job.camera_description, "the camera pose of frame " + std::to_string(job.output_number(f)) +
                                      " is not finite or is beyond 1e15 m", "a path whose every pose is finite and within +-1e15");
            }
    if (!s.output.empty() && job.frames.size() > 1 && !has_frame_field(s.output))
        throw input_error("--out " + s.output, "several frames need a frame number in the file name",
                          "a pattern such as out/frame_####.exr or out/frame_%04d.exr");

    const EnvironmentSpec& env = s.environment;
    job.environment = make_environment(env.source).rotated(float(radians(env.rotate_deg))).scaled(float(env.strength));
    job.settings.film_transparent = env.film_transparent;
    job.shutter = s.shutter;
    if (s.shutter > 0.0 && !job.path) warn("--shutter without --path: the camera does not move, no motion blur");
    job.settings.width = w;
    job.settings.height = h;
    job.settings.spp = s.spp;
    job.settings.max_depth = s.max_depth;
    job.settings.seed = s.seed;
    job.settings.threads = s.threads;
    job.settings.fixed_seed = s.fixed_seed;
    job.settings.texture_mips = s.texture_mips;
    job.settings.light_selection = s.light_selection;
    // A time limit alone: adaptive passes where only pixels without any noise (black, flat) stop early.
    job.settings.noise_threshold = s.noise_threshold > 0.0 ? s.noise_threshold : s.time_limit_s > 0.0 ? 1e-300 : 0.0;
    job.settings.min_spp = s.min_spp;
    job.settings.time_limit_s = s.time_limit_s;
    job.denoise = s.denoise;
    job.settings.aovs = !job.aovs.empty() || s.denoise;
    job.settings.half_buffers = s.denoise || std::find(job.aovs.begin(), job.aovs.end(), "halves") != job.aovs.end();

    Fingerprint& fp = job.fingerprint;
    fp.scene = ContentHash::to_hex(scene.content_hash);
    fp.camera = fingerprint_camera(s, job, scene);
    fp.environment = fingerprint_environment(env, job.environment);
    fp.settings = fingerprint_settings(s, job);

    // Every check has passed: the output folder may be created now.
    const fs::path folder = fs::path(s.output).parent_path();
    std::error_code ec;
    if (s.create_output_folder && !folder.empty() && !fs::is_directory(folder, ec)) {
        fs::create_directories(folder, ec);
        if (ec) throw input_error("--out " + s.output, "cannot create the output folder", "a folder path you may write to", ec.message());
    }
    return job;
}

}  // namespace orbitrace
