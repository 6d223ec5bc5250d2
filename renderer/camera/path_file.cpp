// Camera-path JSON files (format in the README, "Camera paths"). Every value is checked where it is
// read, so an error names the file, the JSON pointer of the bad value, what was expected and
// what was found. Degrees become radians here and nowhere else.
#include "camera/camera_path.h"

#include "core/json_input.h"
#include "core/error.h"
#include "core/numbers.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>

namespace orbitrace {
namespace {

using namespace json_input;

// The offending value as it appears in the file (roughly), shortened for one-line messages.







dvec3 read_vec3(const Node& n, const std::string& expected = "an array of 3 numbers") {
    if (!n.value.is_array() || n.value.size() != 3) throw n.error("wrong type", expected);
    dvec3 v;
    for (int i = 0; i < 3; ++i) v[i] = read_number(n.element(size_t(i)));
    return v;
}

dvec3 read_direction(const Node& n) {
    const dvec3 v = read_vec3(n);
    if (!(glm::length(v) > 1e-12)) throw n.error("zero-length vector", "a non-zero direction");
    return v;
}

dquat read_quat_xyzw(const Node& n) {
    const std::string expected = "an array of 4 numbers [x, y, z, w]";
    if (!n.value.is_array() || n.value.size() != 4) throw n.error("wrong type", expected);
    std::array<double, 4> xyzw{};
    for (size_t i = 0; i < 4; ++i) xyzw[i] = read_number(n.element(i));
    return checked_unit_quaternion(quat_from_xyzw(xyzw), n.where());
}

std::string read_string(const Node& n, std::initializer_list<const char*> options) {
    const std::string expected = "one of " + join(options);
    if (!n.value.is_string()) throw n.error("wrong type", expected);
    const std::string s = n.value.get<std::string>();
    for (const char* o : options)
        if (s == o) return s;
    throw n.error("unknown value", expected);
}

double read_yfov(const Node& n) {
    const std::string expected = "a number of degrees in (0, 180)";
    const double deg = read_number(n, expected);
    if (!(deg > 0.0 && deg < 180.0)) throw n.error("field of view out of range", expected);
    return radians(deg);
}

// "position" plus either "look_at" (with an optional "up", default +Y) or "orientation_xyzw".
CameraPose read_pose(const Node& n, std::initializer_list<const char*> allowed) {
    check_keys(n, allowed);
    CameraPose pose;
    const Node position = required(n, "position", "an array of 3 numbers");
    pose.position = read_vec3(position);
    // The renderer works in float: a camera beyond 1e15 m has no usable precision left (and
    // interpolating between such keys can overflow).
    for (int i = 0; i < 3; ++i)
        if (std::abs(pose.position[i]) > 1e15)
            throw position.error("camera position beyond the scene extent limit", "coordinates within +-1e15");
    const bool has_look = n.has("look_at");
    const bool has_quat = n.has("orientation_xyzw");
    if (has_look && has_quat)
        throw input_error(n.where(), "both look_at and orientation_xyzw given",
                          "exactly one of them");
    if (!has_look && !has_quat)
        throw input_error(n.where(), "missing orientation",
                          "\"look_at\" (with optional \"up\") or \"orientation_xyzw\"");
    if (has_quat) {
        if (n.has("up"))
            throw input_error(n.child("up").where(), "up is only used with look_at",
                              "no up next to orientation_xyzw");
        pose.orientation = read_quat_xyzw(n.child("orientation_xyzw"));
        return pose;
    }
    const Node look = n.child("look_at");
    const dvec3 target = read_vec3(look);
    const dvec3 up = n.has("up") ? read_direction(n.child("up")) : dvec3(0.0, 1.0, 0.0);
    if (glm::length(target - pose.position) < 1e-12)
        throw look.error("look_at equals position", "a point other than the camera position");
    pose.orientation = look_at(pose.position, target, up);
    return pose;
}

Move read_move(const Node& n) {
    require_object(n, "an object with \"type\": \"orbit\" or \"spin\"");
    const std::string type =
        read_string(required(n, "type", "\"orbit\" or \"spin\""), {"orbit", "spin"});
    if (type == "orbit") {
        check_keys(n, {"type", "pivot", "axis", "deg_per_frame"});
        OrbitMove m;
        m.pivot = read_vec3(required(n, "pivot", "an array of 3 numbers"));
        m.axis = read_direction(required(n, "axis", "an array of 3 numbers"));
        m.rad_per_frame = radians(read_number(required(n, "deg_per_frame", "a number")));
        return m;
    }
    check_keys(n, {"type", "axis", "deg_per_frame", "frame"});
    SpinMove m;
    m.axis = read_direction(required(n, "axis", "an array of 3 numbers"));
    m.rad_per_frame = radians(read_number(required(n, "deg_per_frame", "a number")));
    m.frame =
        read_string(required(n, "frame", "\"local\" or \"world\""), {"local", "world"}) == "local"
            ? SpinFrame::local
            : SpinFrame::world;
    return m;
}



}  // namespace

CameraPath parse_camera_path(const std::string& json_text, const std::string& file_name, const PathPlacement* placement) {
    const json doc = parse_json(json_text, file_name);
    const Node root{doc, "", file_name};
    require_object(root, "a JSON object");
    // Scene-relative paths (README, "Camera paths"): p -> origin + scale * p once read.
    const bool pivot_centre = root.has("pivot") && read_string(root.child("pivot"), {"bounds_center"}) == "bounds_center";
    const bool fit = root.has("distance") && read_string(root.child("distance"), {"fit"}) == "fit";
    dvec3 origin(0.0);
    double scale = 1.0;
    auto place = [&](const dvec3& p) { return origin + scale * p; };
    // Called with the file's initial camera position and field of view once they are read.
    auto set_placement = [&](const dvec3& initial_position, std::optional<double> file_yfov, const Node& where) {
        if (!placement) return;
        if (pivot_centre) origin = placement->centre;
        if (fit) {
            const double d0 = glm::length(initial_position);
            if (!(d0 > 1e-9))
                throw where.error("\"distance\": \"fit\" needs the initial camera away from the origin",
                                  "a position at a distance from [0, 0, 0], the point the file orbits");
            const double yfov = placement->yfov_rad.value_or(file_yfov.value_or(radians(40.0)));
            scale = fit_distance(std::max(placement->radius, 1e-9), yfov, placement->aspect) / d0;
        }
    };

    const bool keyframed = root.has("keyframes");
    for (const char* key : {"camera", "moves"})
        if (keyframed && root.has(key))
            throw input_error(root.where(key),
                              "\"" + std::string(key) + "\" cannot be combined with \"keyframes\"",
                              "either camera and moves, or keyframes");
    if (keyframed)
        check_keys(root, {"description", "frames", "fps", "yfov_deg", "keyframes",
                          "orientation_interpolation", "position_interpolation", "pivot", "distance"});
    else
        check_keys(root, {"description", "frames", "fps", "yfov_deg", "camera", "moves", "pivot", "distance"});

    if (root.has("description") && !root.value.at("description").is_string())
        throw root.child("description").error("wrong type", "a string");
    const Node frames_node = required(root, "frames", "a positive integer");
    if (!frames_node.value.is_number_integer())
        throw frames_node.error("wrong type", "a positive integer");
    const std::int64_t frame_count = frames_node.value.get<std::int64_t>();
    if (frame_count <= 0)
        throw frames_node.error("frame count must be positive", "an integer >= 1");
    // Frame numbers are ints everywhere downstream (CLI ranges, output names).
    // 2^24 frames is a week at 24 fps; more would only build multi-gigabyte frame lists.
    if (frame_count > (1 << 24)) throw frames_node.error("frame count too large", "at most 2^24 (16777216)");
    const int frames = frames_node.value.get<int>();
    const Node fps_node = required(root, "fps", "a positive number");
    const double fps = read_number(fps_node, "a positive number");
    if (!(fps > 0.0)) throw fps_node.error("fps must be positive", "a positive number");
    std::optional<double> yfov;
    if (root.has("yfov_deg")) yfov = read_yfov(root.child("yfov_deg"));

    if (!keyframed) {
        const Node camera = required(root, "camera", "an object (or use \"keyframes\")");
        require_object(camera, "an object with position and look_at or orientation_xyzw");
        const CameraPose initial =
            read_pose(camera, {"position", "look_at", "up", "orientation_xyzw", "yfov_deg"});
        if (camera.has("yfov_deg")) {
            if (yfov)
                throw input_error(camera.child("yfov_deg").where(), "yfov_deg given twice",
                                  "it either at the top level or in camera");
            yfov = read_yfov(camera.child("yfov_deg"));
        }
        std::vector<Move> moves;
        if (root.has("moves")) {
            const Node list = root.child("moves");
            if (!list.value.is_array()) throw list.error("wrong type", "an array of moves");
            for (size_t i = 0; i < list.value.size(); ++i)
                moves.push_back(read_move(list.element(i)));
        }
        set_placement(initial.position, yfov, camera.child("position"));
        CameraPose placed = initial;
        placed.position = place(initial.position);
        for (Move& m : moves)
            if (auto* orbit = std::get_if<OrbitMove>(&m)) orbit->pivot = place(orbit->pivot);
        CameraPath path = CameraPath::from_moves(frames, fps, placed, std::move(moves), yfov);
        if (pivot_centre || fit) path.mark_scene_relative();
        return path;
    }

    const Node list = root.child("keyframes");
    if (!list.value.is_array()) throw list.error("wrong type", "an array of keyframes");
    if (list.value.empty()) throw list.error("no keyframes", "at least one keyframe");
    std::vector<PathKeyframe> keys;
    for (size_t i = 0; i < list.value.size(); ++i) {
        const Node key = list.element(i);
        require_object(key, "an object with frame, position and look_at or orientation_xyzw");
        PathKeyframe k;
        const Node frame = required(key, "frame", "a number");
        k.frame = read_number(frame, "a number");
        if (i > 0 && !(k.frame > keys.back().frame))
            throw frame.error("keyframe frames must strictly increase",
                              "a frame > " + format_number(keys.back().frame, 9));
        k.pose = read_pose(key, {"frame", "position", "look_at", "up", "orientation_xyzw"});
        keys.push_back(k);
    }
    auto orient = OrientationInterpolation::slerp;
    if (root.has("orientation_interpolation")) {
        const std::string s =
            read_string(root.child("orientation_interpolation"), {"step", "slerp", "squad"});
        orient = s == "step"    ? OrientationInterpolation::step
                 : s == "squad" ? OrientationInterpolation::squad
                                : OrientationInterpolation::slerp;
    }
    auto pos = PositionInterpolation::linear;
    if (root.has("position_interpolation")) {
        const std::string s =
            read_string(root.child("position_interpolation"), {"step", "linear", "catmull_rom"});
        pos = s == "step"          ? PositionInterpolation::step
              : s == "catmull_rom" ? PositionInterpolation::catmull_rom
                                   : PositionInterpolation::linear;
    }
    set_placement(keys.front().pose.position, yfov, list.element(0).child("position"));
    for (PathKeyframe& k : keys) k.pose.position = place(k.pose.position);
    CameraPath path = CameraPath::from_keyframes(frames, fps, std::move(keys), orient, pos, yfov);
    if (pivot_centre || fit) path.mark_scene_relative();
    return path;
}

CameraPath load_camera_path(const std::filesystem::path& file, const PathPlacement* placement) {
    // A path file is a few kilobytes; parsed JSON takes ~25 bytes per input byte, so a limit of
    // 16 MiB bounds the parse at about 400 MB instead of whatever a stray file would take.
    std::error_code ec;
    if (std::filesystem::exists(file, ec) && !std::filesystem::is_regular_file(file, ec))
        throw input_error(file.string(), "not a regular file", "a camera path JSON file");  // a FIFO would hang
    const auto size = std::filesystem::file_size(file, ec);
    if (!ec && size > (16u << 20))
        throw input_error(file.string(), "camera path file too large", "at most 16 MiB", std::to_string(size) + " bytes");
    std::ifstream in(file, std::ios::binary);
    if (!in)
        throw input_error(file.string(), "cannot open camera path file", "a readable JSON file");
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) throw input_error(file.string(), "cannot read camera path file");
    return parse_camera_path(text.str(), file.string(), placement);
}

}  // namespace orbitrace
