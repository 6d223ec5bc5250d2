// The gimbal-lock example the blog left as a TODO: a yaw-pitch-roll camera loses a degree of
// freedom at pitch ±90°, a quaternion camera does not (camera_paths/gimbal_lock.json).
#include "test_util.h"

#include "camera/camera_path.h"

#include <algorithm>

namespace orbitrace {
namespace {

using test::rotation_angle;

// The classic FPS camera: yaw about world +Y, then pitch about the yawed X, then roll about the
// view axis: orientation = Ry(yaw) Rx(pitch) Rz(roll).
dquat euler_camera(double yaw, double pitch, double roll) {
    return axis_angle({0, 1, 0}, yaw) * axis_angle({1, 0, 0}, pitch) * axis_angle({0, 0, 1}, roll);
}

// World angular velocity of each Euler angle, by central differences: the columns of the
// Jacobian from (yaw, pitch, roll) rates to angular velocity.
dmat3 euler_jacobian(double yaw, double pitch, double roll) {
    const double h = 1e-6;
    auto omega = [&](const dvec3& dir) {
        const dquat a = euler_camera(yaw - h * dir.x, pitch - h * dir.y, roll - h * dir.z);
        dquat b = euler_camera(yaw + h * dir.x, pitch + h * dir.y, roll + h * dir.z);
        if (glm::dot(a, b) < 0.0) b = -b;
        const dquat d = b * glm::conjugate(a);
        return dvec3(d.x, d.y, d.z) / h;  // 2 * vector part / (2h)
    };
    return dmat3(omega({1, 0, 0}), omega({0, 1, 0}), omega({0, 0, 1}));
}

// Ry(a) Rx(b) Rz(c) -> (a, b, c) with b in [-90°, 90°], from the back (+Z) column and the
// middle row; at b = ±90° a and c are not separable, which is the point.
dvec3 euler_from(const dquat& q) {
    const dmat3 m = glm::mat3_cast(q);
    return {std::atan2(m[2].x, m[2].z), std::asin(std::clamp(-m[2].y, -1.0, 1.0)),
            std::atan2(m[0].y, m[1].y)};
}

TEST(GimbalLock, EulerCameraLosesADegreeOfFreedomAtPitch90) {
    // Away from the pole the three rates span all rotations: |det J| = cos(pitch).
    EXPECT_NEAR(std::abs(glm::determinant(euler_jacobian(0.4, radians(30), -0.2))),
                std::cos(radians(30)), 1e-8);
    for (double pitch : {radians(90), radians(-90)}) {
        const dmat3 j = euler_jacobian(0.4, pitch, -0.2);
        // Rank 2: yaw and roll turn about the same axis (world ±Y, the view axis), so the
        // camera cannot turn about its own up axis at any finite rate.
        EXPECT_NEAR(glm::determinant(j), 0.0, 1e-8);
        EXPECT_LT(glm::length(glm::cross(j[0], j[2])), 1e-8);
        EXPECT_GT(glm::length(glm::cross(j[0], j[1])), 0.99);
    }
    // Two different (yaw, roll) give one orientation: at pitch +90° only yaw - roll matters.
    const dquat a = euler_camera(0.3, radians(90), 0.5);
    const dquat b = euler_camera(1.3, radians(90), 1.5);
    EXPECT_LT(rotation_angle(a, b), 1e-12);
    EXPECT_GT(
        rotation_angle(euler_camera(0.3, radians(80), 0.5), euler_camera(1.3, radians(80), 1.5)),
        0.1);
}

TEST(GimbalLock, QuaternionCameraKeepsAllThreeAxesAtThePole) {
    const CameraPath path = load_camera_path(test::shipped_path("gimbal_lock.json"));
    // Frame 30 looks straight down (pitch -90°), frame 90 straight up (pitch +90°).
    EXPECT_VEC_NEAR(path.pose_at(30).forward(), dvec3(0, -1, 0), 1e-12);
    EXPECT_VEC_NEAR(path.pose_at(90).forward(), dvec3(0, 1, 0), 1e-12);
    for (int pole : {30, 90}) {
        const CameraPose pose = path.pose_at(pole);
        EXPECT_NEAR(std::abs(euler_from(pose.orientation).y), radians(90), 1e-6);
        // Local spins about the camera's own X, Y and Z still give three independent angular
        // velocities (the camera axes themselves): the quaternion rig has no singular pose.
        const double h = 1e-6;
        dmat3 j;
        for (int axis = 0; axis < 3; ++axis) {
            dvec3 e(0.0);
            e[axis] = 1.0;
            const dquat d = rotate_on_self(pose, e, h, SpinFrame::local).orientation *
                            glm::conjugate(pose.orientation);
            j[axis] = 2.0 * dvec3(d.x, d.y, d.z) / h;
        }
        EXPECT_NEAR(glm::determinant(j), 1.0, 1e-6);
    }
}

TEST(GimbalLock, QuaternionPathTurnsSteadilyThroughThePoles) {
    const CameraPath path = load_camera_path(test::shipped_path("gimbal_lock.json"));
    const double step = rotation_angle(path.pose_at(0).orientation, path.pose_at(1).orientation);
    double max_yaw_jump = 0.0;
    for (int n = 0; n < path.frame_count(); ++n) {
        const CameraPose a = path.pose_at(n), b = path.pose_at(n + 1);
        // The same turn every frame, poles included, and the target stays dead ahead.
        EXPECT_NEAR(rotation_angle(a.orientation, b.orientation), step, 1e-12) << n;
        EXPECT_VEC_NEAR(a.forward(), -glm::normalize(a.position), 1e-12);
        const double yaw_jump = std::abs(
            std::remainder(euler_from(b.orientation).x - euler_from(a.orientation).x, 2.0 * kPiD));
        max_yaw_jump = std::max(max_yaw_jump, yaw_jump);
    }
    EXPECT_NEAR(step, radians(std::hypot(3.0, 1.0)), radians(0.01));
    // Described in Euler angles, the same smooth path needs yaw to jump by ~180° in one frame
    // at each pole: an Euler-driven camera cannot follow it.
    EXPECT_GT(max_yaw_jump, radians(150));
}

}  // namespace
}  // namespace orbitrace
