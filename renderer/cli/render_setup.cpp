#include "cli/render_setup.h"

#include "camera/frame_range.h"
#include "core/error.h"
#include "imageio/image.h"
#include "imageio/sequence.h"
#include "scene/gltf_loader.h"

#include <fcntl.h>
#include <unistd.h>

#include <charconv>
#include <csignal>
#include <cstdlib>
#include <cmath>
#include <sstream>

namespace orbitrace::cli {

namespace fs = std::filesystem;

namespace {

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
        throw input_error("--env " + spec, "file not found", "R,G,B or an equirectangular .exr/.hdr image");
    const Image img = read_image(spec);
    if (img.channels < 1) throw input_error("--env " + spec, "image has no channels");
    return Environment::equirect(img.width, img.height, img.channels, img.pixels);
}

// A camera that frames the scene's bounds from the front-right-above (glTF models face +Z).
CameraPose framing_pose(const Scene& scene, double yfov_rad, double aspect) {
    const Bounds b = scene.bounds.empty() ? Bounds{vec3(-1.0f), vec3(1.0f)} : scene.bounds;
    const dvec3 centre(b.centre());
    const double r = std::max(double(b.radius()), 1e-3);
    const double half = 0.5 * std::min(yfov_rad, 2.0 * std::atan(std::tan(0.5 * yfov_rad) * aspect));
    const double dist = 1.1 * r / std::sin(half);
    const dvec3 eye = centre + dist * glm::normalize(dvec3(0.5, 0.35, 1.0));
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

uint64_t physical_memory_bytes() {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    return pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) : 0;
}

// --path gltf[:NODE]: the scene's own animation, played on the first camera's node or on the
// named node (a camera node or any other, to ride along with it), sampled at frame / fps from
// the first key time on. Parents' animations apply too.
CameraPath gltf_camera_path(std::shared_ptr<const Scene> scene, const std::string& spec, double fps) {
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
        std::fprintf(stderr, "orbitrace: warning: --path %s: node '%s' is not animated; every frame is the same\n",
                     spec.c_str(), scene->nodes[node].name.c_str());
    const int frames = std::max(1, int(std::floor((t1 - t0) * fps + 1e-9)) + 1);
    const double start = t0;
    return CameraPath::from_function(
        frames, fps, [scene, node, start, fps](double frame) { return pose_from_matrix(scene->node_world_at(node, start + frame / fps)); },
        yfov);
}

}  // namespace

void add_render_options(CLI::App& app, RenderArgs& a) {
    app.add_option("scene", a.scene, "glTF 2.0 scene (.gltf or .glb)")->required();
    app.add_option("--out,-o", a.out, "Output EXR; for sequences a pattern with #### or %04d")->required();
    app.add_option("--path", a.path, "Camera path: a camera_paths/*.json file, or gltf[:NODE] for the scene's own animation");
    app.add_option("--fps", a.fps, "Frames per second for --path gltf (default 24; JSON paths carry their own)");
    app.add_option("--frame", a.frame, "Render this one frame of the path");
    app.add_option("--frames", a.frames, "Frames of the path to render: A-B[:STEP] (inclusive) or K");
    app.add_option("--shard", a.shard, "K/N: render only frames f with f mod N == K (for farms)");
    app.add_option("--camera-pos", a.camera_pos, "Camera position x,y,z (world, metres)");
    app.add_option("--camera-quat", a.camera_quat, "Camera-to-world orientation w,x,y,z (glTF convention)");
    app.add_option("--yfov-deg", a.yfov_deg, "Vertical field of view in degrees (overrides path and glTF camera)");
    app.add_option("--spp", a.spp, "Samples per pixel (default 16)");
    app.add_option("--width", a.width, "Image width in pixels (default 640, or from the height and the camera aspect)");
    app.add_option("--height", a.height, "Image height in pixels (default from the width and the camera aspect)");
    app.add_option("--max-depth", a.max_depth, "Indirect bounces after the first hit, as Cycles's max bounces (default 8; 0 = direct light only)");
    app.add_option("--env", a.env, "Environment: R,G,B radiance or an equirectangular .exr/.hdr (default black)");
    app.add_option("--seed", a.seed, "Sampler seed (default 0)");
    app.add_option("--threads", a.threads, "Worker threads (default 0 = all cores)");
    app.add_flag("--float", a.use_float, "Write 32-bit float channels (default half)");
    app.add_option("--compression", a.compression, "EXR compression: zip (default), piz, dwaa or none");
    app.add_option("--aov", a.aov, "First-hit AOV layers: any of albedo,normal,depth,position");
    app.add_option("--shutter", a.shutter, "Motion blur: shutter length as a fraction of a frame (default 0)");
    app.add_flag("--resume", a.resume, "Skip frames whose output is already complete");
    app.add_flag("--overwrite", a.overwrite, "Render frames again even if their output exists");
    app.add_flag("--quiet,-q", a.quiet, "Print nothing but warnings and errors");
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
    if (a.threads < 0) throw input_error("--threads", "must not be negative", "0 (all cores) or a positive count", std::to_string(a.threads));
    if (!(a.shutter >= 0.0 && a.shutter <= 1.0))
        throw input_error("--shutter", "out of range", "a fraction of a frame in [0, 1]", std::to_string(a.shutter));
    if (a.resume && a.overwrite) throw input_error("--resume/--overwrite", "contradict each other", "at most one of them");
    if (!a.camera_quat.empty() && a.camera_pos.empty())
        throw input_error("--camera-quat", "given without --camera-pos", "--camera-pos x,y,z as well");
    if (!a.path.empty() && !a.camera_pos.empty())
        throw input_error("--camera-pos", "given together with --path", "either a path or a fixed camera pose");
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
                throw input_error("--aov", "unknown AOV", "a comma-separated list of albedo, normal, depth, position", "'" + name + "'");
            if (std::find(job.aovs.begin(), job.aovs.end(), name) == job.aovs.end()) job.aovs.push_back(name);
        }
    }
    // Output: an .exr name in a folder we can write to.
    const fs::path out(a.out);
    std::string ext = out.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext != ".exr") throw input_error("--out " + a.out, "not an OpenEXR file name", "a name ending in .exr", "'" + out.extension().string() + "'");
    const fs::path folder = out.parent_path();
    std::error_code ec;
    if (!folder.empty() && !fs::is_directory(folder, ec))
        throw input_error("--out " + a.out, "output folder does not exist", "an existing folder", "'" + folder.string() + "'");
    if (!writable_folder(folder))
        throw input_error("--out " + a.out, "output folder cannot be written", "a folder you may write to", "'" + (folder.empty() ? std::string(".") : folder.string()) + "'");
    job.out_pattern = a.out;

    // Camera path before the scene: a bad path file fails fast.
    const bool gltf_path = a.path.rfind("gltf", 0) == 0 && (a.path.size() == 4 || a.path[4] == ':');
    if (!a.path.empty() && !gltf_path) {
        job.path = load_camera_path(a.path);
        job.fps = job.path->fps();
    }
    if (!(a.fps > 0.0 && a.fps <= 1000.0)) throw input_error("--fps", "out of range", "0 < fps <= 1000", std::to_string(a.fps));

    job.scene_file = a.scene;
    job.scene = std::make_shared<const Scene>(load_gltf(a.scene, {.allow_outside_uris = a.allow_outside_uris}));
    const Scene& scene = *job.scene;
    if (gltf_path) job.path = gltf_camera_path(job.scene, a.path, a.fps);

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
    } else if (!scene.cameras.empty()) {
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
    if (a.camera_pos.empty() && !job.path && scene.cameras.empty()) {
        job.fixed_pose = framing_pose(scene, job.projection.yfov_rad, job.projection.aspect());
        job.camera_description = "a camera framing the scene bounds";
    }

    // Memory: the output buffers of two frames (one rendering while the last is written) and
    // the EXR copy being written. Refuse what cannot fit.
    const double per_frame = 16.0 /*rgba*/ + (job.aovs.empty() ? 0.0 : 40.0 /*albedo, normal, position, depth*/);
    const double per_pixel = 2.0 * per_frame + 16.0 + (job.aovs.empty() ? 0.0 : 40.0) /*exr copy*/;
    const double need = double(w) * double(h) * per_pixel;
    const uint64_t have = physical_memory_bytes();
    if (have && need > 0.75 * double(have)) {
        char msg[160];
        std::snprintf(msg, sizeof msg, "about %.1f GB for a %dx%d frame; this machine has %.1f GB", need / 1e9, w, h, double(have) / 1e9);
        throw input_error("--width/--height", "the frame would exceed memory", "a resolution that fits in memory", msg);
    }
    if (double(w) * double(h) * double(a.spp) > 1e15)
        throw input_error("--spp", "width x height x spp is beyond what can be counted", "fewer samples", std::to_string(a.spp));

    // Frames: all of the path unless selected; a pose without a path renders one frame.
    if (job.path) {
        if (a.frame >= 0 && !a.frames.empty()) throw input_error("--frame/--frames", "given together", "one of them");
        if (a.frame >= 0) job.frames = parse_frame_range(std::to_string(a.frame), job.path->frame_count()).frames;
        else if (!a.frames.empty()) job.frames = parse_frame_range(a.frames, job.path->frame_count()).frames;
        else job.frames = all_frames(job.path->frame_count()).frames;
    } else {
        if (!a.frames.empty()) throw input_error("--frames", "needs --path", "a camera path to take frames from");
        if (a.frame > 0) throw input_error("--frame", "needs --path", "a camera path to take the frame from");
        job.frames = {0};
    }
    if (!a.shard.empty()) {
        int k = -1, n = -1;
        char slash = 0, extra = 0;
        std::istringstream in(a.shard);
        if (!(in >> k >> slash >> n) || slash != '/' || (in >> extra) || n < 1 || k < 0 || k >= n)
            throw input_error("--shard", "malformed shard", "K/N with 0 <= K < N", "'" + a.shard + "'");
        std::vector<int> mine;
        for (int f : job.frames)
            if (f % n == k) mine.push_back(f);
        job.frames = std::move(mine);
    }
    if (job.frames.size() > 1 && !has_frame_field(a.out))
        throw input_error("--out " + a.out, "several frames need a frame number in the file name",
                          "a pattern such as out/frame_####.exr or out/frame_%04d.exr");

    job.environment = make_environment(a.env);
    job.shutter = a.shutter;
    if (a.shutter > 0.0 && !job.path)
        std::fprintf(stderr, "orbitrace: warning: --shutter without --path: the camera does not move, no motion blur\n");
    job.settings.width = w;
    job.settings.height = h;
    job.settings.spp = a.spp;
    job.settings.max_depth = a.max_depth;
    job.settings.seed = a.seed;
    job.settings.threads = a.threads;
    job.settings.aovs = !job.aovs.empty();
    return job;
}

fs::path RenderJob::output_for(int frame) const {
    return has_frame_field(out_pattern) ? fs::path(frame_filename(out_pattern, frame)) : fs::path(out_pattern);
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
    info.frame = frame;
    info.fps = fps;
    info.spp = settings.spp;
    info.seed = settings.seed;
    info.max_depth = settings.max_depth;
    info.shutter = shutter;
    info.pose = camera.path ? camera.path->pose_at(frame) : camera.pose;
    info.projection = projection;
    info.scene_file = scene_file;
    return info;
}

void remove_stale_temp_files(const RenderJob& job, int frame) {
    const fs::path file = job.output_for(frame);
    const fs::path folder = file.parent_path().empty() ? fs::path(".") : file.parent_path();
    const std::string prefix = "." + file.filename().string() + ".tmp-";
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(folder, ec)) {
        const std::string name = e.path().filename().string();
        if (name.rfind(prefix, 0) != 0) continue;
        // The writer's pid follows the prefix; leave files of a live writer alone.
        const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
        if (pid > 0 && (::kill(pid_t(pid), 0) == 0 || errno == EPERM)) continue;
        fs::remove(e.path(), ec);
    }
}

OutputState inspect_output(const RenderJob& job, int frame) {
    const fs::path file = job.output_for(frame);
    std::error_code ec;
    if (!fs::exists(file, ec)) return OutputState::missing;
    try {
        const ExrImage img = read_exr(file);
        if (img.width != job.settings.width || img.height != job.settings.height) return OutputState::invalid;
        const auto* f = img.find_attribute("orbitrace:frame");
        const auto* spp = img.find_attribute("orbitrace:spp");
        if (!f || !spp || !std::holds_alternative<int>(*f) || !std::holds_alternative<int>(*spp)) return OutputState::invalid;
        if (std::get<int>(*f) != frame || std::get<int>(*spp) != job.settings.spp) return OutputState::invalid;
        for (const std::string& a : job.aovs)
            if (!img.find_layer(a)) return OutputState::invalid;
        return OutputState::complete;
    } catch (const std::exception&) {
        return OutputState::invalid;
    }
}

}  // namespace orbitrace::cli
