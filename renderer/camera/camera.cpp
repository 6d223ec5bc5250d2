// The quaternion camera rig (the moves of the quaternion-camera blog, in double precision),
// look_at, glTF node matrices and the pinhole projection. Conventions are in camera.h.
#include "camera/camera.h"

#include "core/error.h"
#include "core/numbers.h"

#include <cassert>
#include <algorithm>
#include <cmath>

namespace orbitrace {

// Rotating a camera-space axis by the orientation gives its world direction.
dvec3 CameraPose::forward() const { return orientation * dvec3(0.0, 0.0, -1.0); }
dvec3 CameraPose::up() const { return orientation * dvec3(0.0, 1.0, 0.0); }
dvec3 CameraPose::right() const { return orientation * dvec3(1.0, 0.0, 0.0); }

// GLM's constructor takes (w, x, y, z) while glTF and our files store [x, y, z, w].
dquat quat_from_xyzw(const std::array<double, 4>& xyzw) {
    return dquat(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
}
std::array<double, 4> xyzw_from_quat(const dquat& q) { return {q.x, q.y, q.z, q.w}; }

bool is_unit_quaternion(const dquat& q, double tolerance) {
    return std::abs(std::sqrt(glm::dot(q, q)) - 1.0) <= tolerance;
}

std::string unit_quaternion_expected(double tolerance) {
    return "a norm within " + format_number(tolerance, 9) + " of 1";
}

std::string quaternion_norm_found(const dquat& q) {
    return "norm " + format_number(std::sqrt(glm::dot(q, q)), 9);
}

dquat checked_unit_quaternion(const dquat& q, const std::string& where, double tolerance) {
    if (!is_unit_quaternion(q, tolerance))
        throw input_error(where, kNotUnitQuaternion, unit_quaternion_expected(tolerance), quaternion_norm_found(q));
    return glm::normalize(q);
}

dquat axis_angle(const dvec3& axis, double angle_rad) {
    // q = (cos(θ/2), sin(θ/2) n): the sandwich q p q* applies q twice, once from each side, so
    // each factor carries half of the angle.
    const double len = glm::length(axis);
    assert(len > 0.0 && std::isfinite(len));
    const dvec3 n = axis / len;
    const double s = std::sin(0.5 * angle_rad);
    return dquat(std::cos(0.5 * angle_rad), s * n.x, s * n.y, s * n.z);
}

CameraPose rotate_on_self(const CameraPose& pose, const dvec3& axis, double angle_rad,
                          SpinFrame frame) {
    // orientation maps camera to world. Right-multiplying applies r first, in camera space, so the
    // axis is one of the camera's own (local); left-multiplying applies r after, in world space.
    // The blog only left-multiplies, i.e. its rotate_on_self is a world spin.
    const dquat r = axis_angle(axis, angle_rad);
    CameraPose out = pose;
    out.orientation =
        glm::normalize(frame == SpinFrame::local ? pose.orientation * r : r * pose.orientation);
    return out;
}

CameraPose rotate_around(const CameraPose& pose, const dvec3& pivot, const dvec3& axis,
                         double angle_rad) {
    // p' = pivot + q (p - pivot) q*; GLM's quat * vec3 evaluates that sandwich product without
    // forming the pure quaternion. Turning the orientation by the same q keeps the camera-space
    // position of the pivot, conj(o') (pivot - p'), unchanged: the pivot stays on its pixel.
    const dquat q = axis_angle(axis, angle_rad);
    CameraPose out;
    out.position = pivot + q * (pose.position - pivot);
    out.orientation = glm::normalize(q * pose.orientation);
    return out;
}

dquat look_at(const dvec3& eye, const dvec3& target, const dvec3& up) {
    const dvec3 to_target = target - eye;
    assert(glm::length(to_target) > 0.0 && glm::length(up) > 0.0);
    const dvec3 forward = glm::normalize(to_target);
    dvec3 up_ref = glm::normalize(up);
    // Looking along ±up leaves the roll undefined. We then pick the up a camera would have after
    // pitching there from a level view down -Z: looking "up" (forward·up > 0) the screen top
    // points to world +Z, looking "down" to world -Z. If up itself is ±Z, world ±Y plays that
    // role. So look_at(eye, eye - Y, +Y) is the level camera pitched down by 90°.
    if (glm::length(glm::cross(forward, up_ref)) < 1e-9) {
        const double sign = glm::dot(forward, up_ref) > 0.0 ? 1.0 : -1.0;
        up_ref = std::abs(up_ref.z) < 0.9 ? dvec3(0.0, 0.0, sign) : dvec3(0.0, sign, 0.0);
    }
    const dvec3 right = glm::normalize(glm::cross(forward, up_ref));
    const dvec3 cam_up = glm::cross(right, forward);
    // Columns are the world images of camera +X, +Y, +Z (+Z points backwards).
    return glm::normalize(glm::quat_cast(dmat3(right, cam_up, -forward)));
}

CameraPose pose_from_matrix(const dmat4& world_from_camera_m) {
    const dvec3 c0(world_from_camera_m[0]);
    const dvec3 c1(world_from_camera_m[1]);
    const dvec3 c2(world_from_camera_m[2]);
    const dvec3 t(world_from_camera_m[3]);
    // Scale only stretches the columns; where -Z (the view direction) and +Y (up) land is what
    // a camera node means. Gram-Schmidt in that priority keeps the view direction exact, then
    // removes any shear from up, and rebuilds right as up x back. A negative determinant (a
    // mirror, which a pinhole camera cannot represent) is thereby dropped on the X axis.
    const double len2 = glm::length(c2);
    const dvec3 back = c2 / len2;
    const dvec3 up_raw = c1 - glm::dot(c1, back) * back;
    const double len1 = glm::length(up_raw);
    // Relative threshold: a tiny but uniform scale is fine, collinear Y and Z are not.
    if (!all_finite(c0) || !all_finite(c1) || !all_finite(c2) || !all_finite(t) || !(len2 > 0.0) ||
        !(len1 > 1e-9 * glm::length(c1)))
        throw input_error("", "camera matrix has no orientation",
                          "finite, non-zero scale and non-collinear Y and Z axes");
    const dvec3 up = up_raw / len1;
    const dvec3 right = glm::cross(up, back);
    CameraPose pose;
    pose.position = t;
    pose.orientation = glm::normalize(glm::quat_cast(dmat3(right, up, back)));
    return pose;
}

dmat4 world_from_camera(const CameraPose& pose) {
    dmat4 m(glm::mat3_cast(pose.orientation));
    m[3] = dvec4(pose.position, 1.0);
    return m;
}

dmat4 camera_from_world(const CameraPose& pose) {
    // Inverse of a rigid motion: R^T and -R^T t, exact up to rounding (no general inverse).
    const dmat3 r_t = glm::transpose(glm::mat3_cast(pose.orientation));
    dmat4 m(r_t);
    m[3] = dvec4(-(r_t * pose.position), 1.0);
    return m;
}

dvec3 PinholeProjection::direction_camera(double px, double py) const {
    // Pixel -> normalised device coordinates in [-1, 1] (y flipped: pixel rows grow downwards),
    // scaled onto the image plane at z = -1 whose half height is tan(yfov / 2).
    assert(width > 0 && height > 0);
    if (orthographic()) return dvec3(0.0, 0.0, -1.0);
    const double tan_half = std::tan(0.5 * yfov_rad);
    const double x_ndc = 2.0 * px / double(width) - 1.0;
    const double y_ndc = 1.0 - 2.0 * py / double(height);
    return glm::normalize(dvec3(x_ndc * tan_half * aspect(), y_ndc * tan_half, -1.0));
}

dvec3 PinholeProjection::origin_camera(double px, double py) const {
    if (!orthographic()) return dvec3(0.0);
    const double x_ndc = 2.0 * px / double(width) - 1.0;
    const double y_ndc = 1.0 - 2.0 * py / double(height);
    return dvec3(x_ndc * ortho_ymag * aspect(), y_ndc * ortho_ymag, 0.0);
}

std::optional<dvec2> PinholeProjection::project(const CameraPose& pose,
                                                const dvec3& world_point) const {
    // The exact inverse of direction_camera: into camera space with conj(orientation), divide
    // by the depth -z to reach the plane z = -1, then undo the NDC mapping.
    const dvec3 c = glm::conjugate(pose.orientation) * (world_point - pose.position);
    if (!(c.z < 0.0)) return std::nullopt;
    if (orthographic()) {
        const double x_ndc = c.x / (ortho_ymag * aspect()), y_ndc = c.y / ortho_ymag;
        return dvec2(0.5 * (x_ndc + 1.0) * double(width), 0.5 * (1.0 - y_ndc) * double(height));
    }
    const double tan_half = std::tan(0.5 * yfov_rad);
    const double x_ndc = (c.x / -c.z) / (tan_half * aspect());
    const double y_ndc = (c.y / -c.z) / tan_half;
    return dvec2(0.5 * (x_ndc + 1.0) * double(width), 0.5 * (1.0 - y_ndc) * double(height));
}

double fit_distance(double radius, double yfov_rad, double aspect) {
    const double half = 0.5 * std::min(yfov_rad, 2.0 * std::atan(std::tan(0.5 * yfov_rad) * aspect));
    return 1.1 * radius / std::sin(half);
}

CameraPose framing_pose(const dvec3& centre, double radius, double yfov_rad, double aspect) {
    const dvec3 eye = centre + fit_distance(radius, yfov_rad, aspect) * glm::normalize(dvec3(0.5, 0.35, 1.0));
    return {eye, look_at(eye, centre, dvec3(0.0, 1.0, 0.0))};
}

}  // namespace orbitrace
