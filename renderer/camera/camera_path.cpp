// CameraPath: closed-form evaluation of per-frame move lists (screw motions) and keyframe
// interpolation (slerp / squad for orientation, linear / Catmull-Rom / step for position).
#include "camera/camera_path.h"

#include "core/error.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>

namespace orbitrace {
namespace {

// Below this |vector part| a unit quaternion is treated as ±1: its axis is then meaningless.
constexpr double kTinyVector = 1e-15;

// q^t for a unit quaternion, keeping the sign q carries: q = (cos(φ), sin(φ) u) with
// φ = atan2(|v|, w) in [0, π] is a turn of 2φ in [0, 2π], so a move of 200° per frame
// interpolates through 100° rather than the equivalent -160°.
dquat quat_pow(const dquat& q, double t) {
    const dvec3 v(q.x, q.y, q.z);
    const double s = glm::length(v);
    if (s < kTinyVector) {
        // A whole turn (q = -1) has no in-between axis; integer powers are still exact.
        const double w = q.w < 0.0 && std::fmod(std::abs(std::round(t)), 2.0) == 1.0 ? -1.0 : 1.0;
        return dquat(w, 0.0, 0.0, 0.0);
    }
    const double phi = std::atan2(s, q.w) * t;
    const dvec3 u = v / s;
    return dquat(std::cos(phi), std::sin(phi) * u.x, std::sin(phi) * u.y, std::sin(phi) * u.z);
}

// Logarithm of a unit quaternion as the pure vector φ u (half the rotation angle times axis).
dvec3 quat_log(const dquat& q) {
    const dvec3 v(q.x, q.y, q.z);
    const double s = glm::length(v);
    if (s < kTinyVector) return dvec3(0.0);
    return v * (std::atan2(s, q.w) / s);
}

dquat quat_exp(const dvec3& a) {
    const double phi = glm::length(a);
    if (phi < kTinyVector) return dquat(1.0, a.x, a.y, a.z);  // first order; a is ~0
    const dvec3 v = a * (std::sin(phi) / phi);
    return glm::normalize(dquat(std::cos(phi), v.x, v.y, v.z));
}

// Sum_{k<t} R^k d generalised to real t, for the rigid motion p -> R p + d with R = q as above.
// Along the axis u the parallel part of d just adds up: t d_par. In the plane normal to u, R acts
// like the complex number e^{iθ}, and (1 - e^{itθ}) / (1 - e^{iθ}) = e^{i(t-1)θ/2} sin(tθ/2) /
// sin(θ/2): a turn by (t-1)θ/2 and a scale. Written this way it tends to t as θ -> 0 instead of
// dividing 0 by 0, and it needs no screw axis point (I - R)^{-1} d, which is ill-conditioned
// for small angles. This is Chasles' screw motion: rotation about an axis plus slide along it.
dvec3 screw_translation(const dquat& q, const dvec3& d, double t) {
    const dvec3 v(q.x, q.y, q.z);
    const double s = glm::length(v);  // sin(θ/2) for a unit q
    if (s < kTinyVector) return t * d;
    const dvec3 u = v / s;
    const double half = std::atan2(s, q.w);  // θ/2
    const dvec3 d_par = glm::dot(d, u) * u;
    const dvec3 d_perp = d - d_par;
    const double scale = std::sin(t * half) / s;
    const double turn =
        (t - 1.0) * half;  // rotation angle (t-1)θ/2, so its half angle is half that
    const dquat r(std::cos(0.5 * turn), std::sin(0.5 * turn) * u.x, std::sin(0.5 * turn) * u.y,
                  std::sin(0.5 * turn) * u.z);
    return t * d_par + scale * (r * d_perp);
}

void check_path_basics(int frame_count, double fps, std::optional<double> yfov_rad) {
    if (frame_count <= 0)
        throw input_error("camera path", "frame count must be positive", "an integer >= 1",
                          std::to_string(frame_count));
    if (!(fps > 0.0) || !std::isfinite(fps))
        throw input_error("camera path", "fps must be positive", "a finite number > 0",
                          std::to_string(fps));
    if (yfov_rad && !(*yfov_rad > 0.0 && *yfov_rad < kPiD))
        throw input_error("camera path", "yfov out of range", "0 < yfov < 180 degrees",
                          std::to_string(degrees(*yfov_rad)));
}

}  // namespace

CameraPath CameraPath::from_moves(int frame_count, double fps, const CameraPose& initial,
                                  std::vector<Move> moves, std::optional<double> yfov_rad) {
    check_path_basics(frame_count, fps, yfov_rad);
    // Run the list once on a symbolic state. Position is acted on by orbits only; each orbit
    // (q, c) maps p -> q (p - c) + c, so the composite so far, p -> A p + d, becomes
    // p -> (q A) p + q (d - c) + c. Spins leave the position alone.
    // Orientation: orbits and world spins multiply on the left, local spins on the right. Left
    // and right products commute with each other (associativity), so however the moves
    // interleave, one frame is o -> W o L with W = w_k ... w_1 (later moves on the left) and
    // L = l_1 ... l_m (earlier moves on the left). Then n frames give W^n o L^n, and the
    // position p_n = A^n p_0 + sum_{k<n} A^k d, both evaluated in closed form in pose_at.
    if (!all_finite(initial.position) || !(glm::length(initial.orientation) > 0.0))
        throw input_error("camera path", "bad initial pose",
                          "a finite position and a non-zero quaternion");
    for (size_t i = 0; i < moves.size(); ++i) {
        const bool ok = std::visit(
            [](const auto& m) {
                return all_finite(m.axis) && glm::length(m.axis) > 0.0 &&
                       std::isfinite(m.rad_per_frame);
            },
            moves[i]);
        const auto* orbit = std::get_if<OrbitMove>(&moves[i]);
        if (!ok || (orbit && !all_finite(orbit->pivot)))
            throw input_error("camera path: move " + std::to_string(i), "bad move",
                              "a finite pivot and angle and a non-zero axis");
    }
    MoveData data;
    data.initial = initial;
    data.initial.orientation = glm::normalize(initial.orientation);
    for (const Move& move : moves) {
        if (const auto* orbit = std::get_if<OrbitMove>(&move)) {
            const dquat q = axis_angle(orbit->axis, orbit->rad_per_frame);
            data.position_rotation = glm::normalize(q * data.position_rotation);
            data.translation = q * (data.translation - orbit->pivot) + orbit->pivot;
            data.world = glm::normalize(q * data.world);
        } else {
            const auto& spin = std::get<SpinMove>(move);
            const dquat r = axis_angle(spin.axis, spin.rad_per_frame);
            if (spin.frame == SpinFrame::world)
                data.world = glm::normalize(r * data.world);
            else
                data.local = glm::normalize(data.local * r);
        }
    }
    data.moves = std::move(moves);
    return CameraPath(frame_count, fps, yfov_rad, std::move(data));
}

CameraPath CameraPath::from_keyframes(int frame_count, double fps, std::vector<PathKeyframe> keys,
                                      OrientationInterpolation orient, PositionInterpolation pos,
                                      std::optional<double> yfov_rad) {
    check_path_basics(frame_count, fps, yfov_rad);
    if (keys.empty())
        throw input_error("camera path", "no keyframes", "at least one keyframe", "none");
    for (size_t i = 0; i < keys.size(); ++i) {
        if (!std::isfinite(keys[i].frame))
            throw input_error("camera path: keyframe " + std::to_string(i), "non-finite frame");
        if (i > 0 && !(keys[i].frame > keys[i - 1].frame))
            throw input_error("camera path: keyframe " + std::to_string(i),
                              "keyframe frames must strictly increase",
                              "a frame > " + std::to_string(keys[i - 1].frame),
                              std::to_string(keys[i].frame));
        dquat& q = keys[i].pose.orientation;
        q = glm::normalize(q);
        // q and -q are the same rotation; picking the sign nearest the previous key makes every
        // segment the short arc (pbrt's AnimatedTransform does the same at construction).
        if (i > 0 && glm::dot(keys[i - 1].pose.orientation, q) < 0.0) q = -q;
    }

    KeyData data;
    const size_t n = keys.size();
    data.squad_in.resize(n);
    data.squad_out.resize(n);
    data.tangent.assign(n, dvec3(0.0));
    for (size_t i = 0; i < n; ++i) {
        const dquat& q = keys[i].pose.orientation;
        data.squad_in[i] = data.squad_out[i] = q;
        if (n == 1) break;
        // Position tangent per frame: central difference over the neighbours' span (non-uniform
        // Catmull-Rom), one-sided at the ends.
        const size_t lo = i == 0 ? 0 : i - 1;
        const size_t hi = i + 1 == n ? i : i + 1;
        data.tangent[i] =
            (keys[hi].pose.position - keys[lo].pose.position) / (keys[hi].frame - keys[lo].frame);
        if (i == 0 || i + 1 == n) continue;
        // Squad control points. In the tangent space at q_i (q = q_i exp(a)), the squad segment
        // leaving q_i has derivative A+ + 2 B_out per unit segment parameter, with
        // A+ = log(q_i^-1 q_i+1) and s_out = q_i exp(B_out); the one arriving has
        // -(A- + 2 B_in). Choosing one angular velocity T per frame, the finite difference
        // (A+ - A-) / (span of both segments), and scaling it by each segment's length in
        // frames makes the orientation C1 in frames even for unevenly spaced keys. For even
        // spacing this is Shoemake's s_i = q_i exp(-(A+ + A-) / 4).
        const dquat q_inv = glm::conjugate(q);
        const dvec3 a_next = quat_log(q_inv * keys[i + 1].pose.orientation);
        const dvec3 a_prev = quat_log(q_inv * keys[i - 1].pose.orientation);
        const double len_prev = keys[i].frame - keys[i - 1].frame;
        const double len_next = keys[i + 1].frame - keys[i].frame;
        const dvec3 velocity = (a_next - a_prev) / (len_prev + len_next);
        data.squad_out[i] = glm::normalize(q * quat_exp(0.5 * (velocity * len_next - a_next)));
        data.squad_in[i] = glm::normalize(q * quat_exp(0.5 * (-velocity * len_prev - a_prev)));
    }
    data.keys = std::move(keys);
    data.orient = orient;
    data.pos = pos;

    return CameraPath(frame_count, fps, yfov_rad, std::move(data));
}

CameraPath CameraPath::from_function(int frame_count, double fps, std::function<CameraPose(double)> pose_at,
                                     std::optional<double> yfov_rad) {
    return CameraPath(frame_count, fps, yfov_rad, FunctionData{std::move(pose_at)});
}

CameraPose CameraPath::pose_at(double frame) const {
    assert(std::isfinite(frame));
    if (const auto* moves = std::get_if<MoveData>(&m_data)) return move_pose_at(*moves, frame);
    if (const auto* fn = std::get_if<FunctionData>(&m_data)) return fn->pose_at(frame);
    return key_pose_at(std::get<KeyData>(m_data), frame);
}

CameraPose CameraPath::move_pose_at(const MoveData& data, double frame) const {
    // Real powers of the per-frame motion: at integer n exactly the blog's n per-frame calls,
    // between them the same screw motion run for a fraction of a frame (arcs, not chords).
    CameraPose pose;
    pose.position = quat_pow(data.position_rotation, frame) * data.initial.position +
                    screw_translation(data.position_rotation, data.translation, frame);
    pose.orientation = glm::normalize(quat_pow(data.world, frame) * data.initial.orientation *
                                      quat_pow(data.local, frame));
    return pose;
}

CameraPose CameraPath::key_pose_at(const KeyData& data, double frame) const {
    const std::vector<PathKeyframe>& keys = data.keys;
    if (frame <= keys.front().frame) return keys.front().pose;
    if (frame >= keys.back().frame) return keys.back().pose;
    // Segment i with keys[i].frame <= frame < keys[i+1].frame.
    const auto next = std::upper_bound(keys.begin(), keys.end(), frame,
                                       [](double f, const PathKeyframe& k) { return f < k.frame; });
    const size_t i = size_t(next - keys.begin()) - 1;
    const PathKeyframe& a = keys[i];
    const PathKeyframe& b = keys[i + 1];
    const double span = b.frame - a.frame;
    const double h = (frame - a.frame) / span;

    CameraPose pose;
    switch (data.pos) {
    case PositionInterpolation::step: pose.position = a.pose.position; break;
    case PositionInterpolation::linear:
        pose.position = a.pose.position + h * (b.pose.position - a.pose.position);
        break;
    case PositionInterpolation::catmull_rom: {
        // Cubic Hermite basis with per-frame tangents scaled to the segment's length.
        const double h2 = h * h, h3 = h2 * h;
        pose.position =
            (2 * h3 - 3 * h2 + 1) * a.pose.position + (h3 - 2 * h2 + h) * span * data.tangent[i] +
            (-2 * h3 + 3 * h2) * b.pose.position + (h3 - h2) * span * data.tangent[i + 1];
        break;
    }
    }
    switch (data.orient) {
    case OrientationInterpolation::step: pose.orientation = a.pose.orientation; break;
    case OrientationInterpolation::slerp:
        pose.orientation = glm::slerp(a.pose.orientation, b.pose.orientation, h);
        break;
    case OrientationInterpolation::squad: {
        // Shoemake: slerp between the key arc and the control arc, weighted 2h(1-h) so it
        // touches the keys at h = 0 and 1.
        const dquat on_keys = glm::slerp(a.pose.orientation, b.pose.orientation, h);
        const dquat on_controls = glm::slerp(data.squad_out[i], data.squad_in[i + 1], h);
        pose.orientation = glm::slerp(on_keys, on_controls, 2.0 * h * (1.0 - h));
        break;
    }
    }
    pose.orientation = glm::normalize(pose.orientation);
    return pose;
}

}  // namespace orbitrace
