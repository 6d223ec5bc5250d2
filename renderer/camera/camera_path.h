// Camera paths: a pose for every frame of an animation, from a JSON path file
// (camera_paths/*.json, format in the README) or from keyframes (glTF animation).
#pragma once

#include "camera/camera.h"

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace orbitrace {

// One scripted move applied once per frame, in list order.
struct OrbitMove {  // rotate_around(pivot, axis, deg_per_frame)
    dvec3 pivot{0.0};
    dvec3 axis{0.0, 1.0, 0.0};
    double rad_per_frame = 0.0;
};
struct SpinMove {  // rotate_on_self(axis, deg_per_frame, frame)
    dvec3 axis{0.0, 1.0, 0.0};
    double rad_per_frame = 0.0;
    SpinFrame frame = SpinFrame::local;
};
using Move = std::variant<OrbitMove, SpinMove>;

enum class OrientationInterpolation { step, slerp, squad };
enum class PositionInterpolation { step, linear, catmull_rom };

struct PathKeyframe {
    double frame = 0.0;  // may be fractional (glTF animation keys are times * fps)
    CameraPose pose;
};

namespace detail {
// CameraPath's evaluation data. One frame of a move list, composed (derivation in
// camera_path.cpp): position p -> position_rotation p + translation, orientation
// o -> world * o * local.
struct MovePathData {
    CameraPose initial;        // frame 0
    std::vector<Move> moves;   // as given, for inspection
    dquat position_rotation{1.0, 0.0, 0.0, 0.0};  // orbits only, later moves on the left
    dvec3 translation{0.0};                       // from the orbit pivots
    dquat world{1.0, 0.0, 0.0, 0.0};              // orbits and world spins
    dquat local{1.0, 0.0, 0.0, 0.0};              // local spins, earlier moves on the left
};
struct KeyPathData {
    std::vector<PathKeyframe> keys;  // strictly increasing frames, hemisphere-fixed quaternions
    std::vector<dquat> squad_in;     // squad control point ending the segment into key i
    std::vector<dquat> squad_out;    // squad control point starting the segment out of key i
    std::vector<dvec3> tangent;      // Catmull-Rom position derivative per frame at key i
    OrientationInterpolation orient = OrientationInterpolation::slerp;
    PositionInterpolation pos = PositionInterpolation::linear;
};
struct FunctionPathData {
    std::function<CameraPose(double frame)> pose_at;  // e.g. a glTF node hierarchy sampled at frame / fps
};
}  // namespace detail

class CameraPath {
public:
    // Frame n is the initial pose after the move list has been applied n times.
    static CameraPath from_moves(int frame_count, double fps, const CameraPose& initial,
                                 std::vector<Move> moves, std::optional<double> yfov_rad);
    // Keys must be sorted by frame with no duplicates; quaternion signs are fixed at construction.
    static CameraPath from_keyframes(int frame_count, double fps, std::vector<PathKeyframe> keys,
                                     OrientationInterpolation orient, PositionInterpolation pos,
                                     std::optional<double> yfov_rad);
    // A path whose pose is computed elsewhere (the glTF camera animation); `pose_at` must be
    // defined for fractional frames too.
    static CameraPath from_function(int frame_count, double fps, std::function<CameraPose(double frame)> pose_at,
                                    std::optional<double> yfov_rad);

    // A path file saying "pivot": "bounds_center" or "distance": "fit" is placed on a scene.
    bool scene_relative() const { return m_scene_relative; }
    void mark_scene_relative() { m_scene_relative = true; }

    int frame_count() const { return m_frame_count; }
    double fps() const { return m_fps; }
    std::optional<double> yfov_rad() const { return m_yfov_rad; }
    bool is_keyframed() const { return std::holds_alternative<KeyData>(m_data); }

    // Pose at a frame; fractional frames (motion blur) follow the motion itself: orbits move along
    // the arc and orientations slerp. Evaluated in closed form, so error never accumulates.
    // Move paths extrapolate outside [0, frame_count) (frame_count is the first frame of the next
    // loop); keyframed paths hold their first and last keys.
    CameraPose pose_at(double frame) const;

private:
    using MoveData = detail::MovePathData;
    using KeyData = detail::KeyPathData;
    using FunctionData = detail::FunctionPathData;

    CameraPose move_pose_at(const MoveData& data, double frame) const;
    CameraPose key_pose_at(const KeyData& data, double frame) const;

    int m_frame_count = 1;
    double m_fps = 24.0;
    bool m_scene_relative = false;
    std::optional<double> m_yfov_rad;
    using Data = std::variant<MoveData, KeyData, FunctionData>;
    Data m_data;

    CameraPath() = default;
    CameraPath(int frame_count, double fps, std::optional<double> yfov_rad, Data data)
        : m_frame_count(frame_count), m_fps(fps), m_yfov_rad(yfov_rad), m_data(std::move(data)) {}
};

// Where a scene-relative path file is placed: with "pivot": "bounds_center" every point in the
// file (camera positions, look_at targets, orbit pivots) is relative to the centre of the scene's
// world bounds; with "distance": "fit" the file's lengths are scaled so that its initial camera is
// at the distance where the bounding sphere fits the frame (fit_distance) for the field of view
// (--yfov-deg, else the file's, else 40 degrees) and the aspect.
struct PathPlacement {
    dvec3 centre{0.0};
    double radius = 1.0;
    std::optional<double> yfov_rad;  // an override (--yfov-deg)
    double aspect = 4.0 / 3.0;
};

// Parses a camera-path JSON file. Throws InputError naming the file, the JSON pointer, what was
// expected and what was found. A scene-relative file without a placement is read as it stands
// (its coordinates taken as world coordinates), to check it before a scene is loaded.
CameraPath load_camera_path(const std::filesystem::path& file, const PathPlacement* placement = nullptr);
CameraPath parse_camera_path(const std::string& json_text, const std::string& file_name,
                             const PathPlacement* placement = nullptr);

}  // namespace orbitrace
