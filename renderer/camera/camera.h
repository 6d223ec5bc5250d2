// The quaternion camera rig and the pinhole projection.
//
// Conventions (glTF): a pose's orientation is a unit quaternion rotating camera space to world
// space. In camera space the camera looks down -Z, +Y is up and +X is right. World space is
// right-handed with +Y up. All camera math is in double precision, angles in radians.
// Pixel coordinates are continuous: (0,0) is the top-left corner of the top-left pixel, x grows
// right, y grows down; pixel (i, j) covers [i, i+1) x [j, j+1) and its centre is (i+.5, j+.5).
#pragma once

#include "core/math.h"

#include <array>
#include <string>
#include <optional>

namespace orbitrace {

struct CameraPose {
    dvec3 position{0.0};                     // world-space eye position
    dquat orientation{1.0, 0.0, 0.0, 0.0};   // camera-to-world rotation, unit (w, x, y, z)

    dvec3 forward() const;  // world direction of camera -Z
    dvec3 up() const;       // world direction of camera +Y
    dvec3 right() const;    // world direction of camera +X
};

enum class SpinFrame { local, world };

// glTF/file layout [x, y, z, w] -> glm::dquat(w, x, y, z). The only place this conversion happens.
dquat quat_from_xyzw(const std::array<double, 4>& xyzw);
std::array<double, 4> xyzw_from_quat(const dquat& q);

// Every quaternion a user gives (path files, golden manifests, glTF nodes and animation keys,
// --camera-rotation) is accepted when its norm is within a tolerance of 1, then normalised:
// 1e-3 accepts quaternions printed with ~4 digits, and catches [x, y, z, w] typed as degrees or
// Euler angles, which are nowhere near unit length. One check, one wording:
// "<where>: quaternion is not unit length; expected a norm within 0.001 of 1, found norm 1.1".
inline constexpr double kUnitQuaternionTolerance = 1e-3;
inline constexpr const char* kNotUnitQuaternion = "quaternion is not unit length";
bool is_unit_quaternion(const dquat& q, double tolerance = kUnitQuaternionTolerance);  // false for NaN
std::string unit_quaternion_expected(double tolerance = kUnitQuaternionTolerance);     // "a norm within 0.001 of 1"
std::string quaternion_norm_found(const dquat& q);                                      // "norm 1.1"
// normalize(q), or InputError naming `where` as above.
dquat checked_unit_quaternion(const dquat& q, const std::string& where, double tolerance = kUnitQuaternionTolerance);

// Unit quaternion for a rotation of `angle_rad` about `axis` (normalised here; must be non-zero).
dquat axis_angle(const dvec3& axis, double angle_rad);

// Turn the camera in place. local: about the camera's own axis (orientation * r);
// world: about a world axis (r * orientation).
CameraPose rotate_on_self(const CameraPose& pose, const dvec3& axis, double angle_rad, SpinFrame frame);

// Orbit about a world axis through `pivot`: p' = pivot + q (p - pivot) q*, orientation' = q * orientation,
// so a pivot on screen stays on the same pixel.
CameraPose rotate_around(const CameraPose& pose, const dvec3& pivot, const dvec3& axis, double angle_rad);

// Orientation that looks from `eye` toward `target` with `up` as the preferred up direction.
// When forward is (anti)parallel to up, a documented fallback up is used (see camera.cpp).
dquat look_at(const dvec3& eye, const dvec3& target, const dvec3& up);

// The distance at which a sphere of radius r fits a pinhole frame with a 10 % margin: a sphere at
// distance d fills a cone of half-angle asin(r / d), which must fit the narrower half field of view.
double fit_distance(double radius, double yfov_rad, double aspect);

// The camera `render` uses when it is given none: the sphere (centre, radius) framed from the
// front-right-above, along (0.5, 0.35, 1) (glTF models face +Z), at fit_distance, +Y up.
CameraPose framing_pose(const dvec3& centre, double radius, double yfov_rad, double aspect);

// Pose from a glTF camera node's world matrix; scale (and any reflection) is removed.
CameraPose pose_from_matrix(const dmat4& world_from_camera);
dmat4 world_from_camera(const CameraPose& pose);
dmat4 camera_from_world(const CameraPose& pose);

// glTF perspective camera: vertical field of view and the image size in pixels.
struct PinholeProjection {
    double yfov_rad = radians(40.0);  // full vertical field of view
    int width = 640;                  // image width in pixels
    int height = 480;                 // image height in pixels
    // > 0: an orthographic camera (a glTF camera of type "orthographic"): half the view's height
    // in metres (glTF's ymag; the half width is ymag x aspect). yfov_rad is then unused.
    double ortho_ymag = 0.0;

    double aspect() const { return double(width) / double(height); }
    bool orthographic() const { return ortho_ymag > 0.0; }
    // Camera-space direction (unit, z < 0) through continuous pixel coordinate (px, py); for an
    // orthographic camera always (0, 0, -1).
    dvec3 direction_camera(double px, double py) const;
    // Camera-space origin of that ray: the camera's position (0, 0, 0), or for an orthographic
    // camera the point (px, py) of its view rectangle in the plane z = 0.
    dvec3 origin_camera(double px, double py) const;
    // World point -> continuous pixel coordinate; nullopt when behind the camera (z >= 0).
    std::optional<dvec2> project(const CameraPose& pose, const dvec3& world_point) const;
};

}  // namespace orbitrace
