// The camera rig: axis-angle quaternions against an independent Rodrigues matrix, orbits,
// local vs world spins, look_at, glTF layout and node matrices.
#include "test_util.h"

#include "camera/camera.h"
#include "core/error.h"

namespace orbitrace {
namespace {

using test::Random;

// Rodrigues' formula, written from R = I + sin θ K + (1 - cos θ) K², with K the cross-product
// matrix of the unit axis; shares no code with axis_angle.
dmat3 rodrigues(const dvec3& axis, double angle) {
    const dvec3 n = glm::normalize(axis);
    const double c = std::cos(angle), s = std::sin(angle);
    dmat3 r;
    for (int col = 0; col < 3; ++col) {
        dvec3 e(0.0);
        e[col] = 1.0;
        // R e = e cos θ + (n x e) sin θ + n (n . e)(1 - cos θ)
        r[col] = e * c + glm::cross(n, e) * s + n * (glm::dot(n, e) * (1.0 - c));
    }
    return r;
}

TEST(Rig, AxisAngleMatchesRodrigues) {
    Random rng(test::kSeed);
    SCOPED_TRACE(test::seed_trace(test::kSeed));
    for (int i = 0; i < 1000; ++i) {
        const dvec3 axis = rng.vec3(-3.0, 3.0);
        if (glm::length(axis) < 1e-3) continue;
        const double angle = rng.uniform(-4.0 * kPiD, 4.0 * kPiD);
        const dquat q = axis_angle(axis, angle);
        EXPECT_NEAR(glm::length(q), 1.0, 1e-15);
        const dmat3 expected = rodrigues(axis, angle);
        const dmat3 actual = glm::mat3_cast(q);
        for (int c = 0; c < 3; ++c) EXPECT_VEC_NEAR(actual[c], expected[c], 1e-12);

        // The sandwich product q (0, p) q*, with Hamilton products, is R p and stays pure.
        const dvec3 p = rng.vec3(-5.0, 5.0);
        const dquat sandwich = q * dquat(0.0, p.x, p.y, p.z) * glm::conjugate(q);
        EXPECT_NEAR(sandwich.w, 0.0, 1e-12);
        EXPECT_VEC_NEAR(dvec3(sandwich.x, sandwich.y, sandwich.z), expected * p, 1e-12);
    }
}

TEST(Rig, RotateAroundRotatesPositionAboutPivotAndKeepsPivotInCameraSpace) {
    Random rng(test::kSeed + 1);
    SCOPED_TRACE(test::seed_trace(test::kSeed + 1));
    for (int i = 0; i < 500; ++i) {
        const CameraPose pose{rng.vec3(-5, 5), rng.rotation()};
        const dvec3 pivot = rng.vec3(-2, 2);
        const dvec3 axis = rng.unit_vector();
        const double angle = rng.uniform(-kPiD, kPiD);
        const CameraPose out = rotate_around(pose, pivot, axis, angle);
        EXPECT_VEC_NEAR(out.position, pivot + rodrigues(axis, angle) * (pose.position - pivot),
                        1e-12);
        const dvec3 pivot_cam_before = glm::conjugate(pose.orientation) * (pivot - pose.position);
        const dvec3 pivot_cam_after = glm::conjugate(out.orientation) * (pivot - out.position);
        EXPECT_VEC_NEAR(pivot_cam_after, pivot_cam_before, 1e-12);
    }
}

// Hand-computed: a camera yawed 90° left (looking down world -X) turns 90° about X.
// Locally X is its right axis (world -Z), so it pitches up to look at +Y with up along +X.
// About world X, the view direction -X is the rotation axis itself: it stays, and up goes
// from +Y to +Z, i.e. the camera rolls.
TEST(Rig, LocalAndWorldSpinDifferAfterATurn) {
    CameraPose yawed;
    yawed.orientation = axis_angle({0, 1, 0}, radians(90));
    EXPECT_VEC_NEAR(yawed.forward(), dvec3(-1, 0, 0), 1e-15);

    const CameraPose local = rotate_on_self(yawed, {1, 0, 0}, radians(90), SpinFrame::local);
    EXPECT_VEC_NEAR(local.forward(), dvec3(0, 1, 0), 1e-15);
    EXPECT_VEC_NEAR(local.up(), dvec3(1, 0, 0), 1e-15);
    EXPECT_VEC_NEAR(local.position, yawed.position, 0.0);

    const CameraPose world = rotate_on_self(yawed, {1, 0, 0}, radians(90), SpinFrame::world);
    EXPECT_VEC_NEAR(world.forward(), dvec3(-1, 0, 0), 1e-15);
    EXPECT_VEC_NEAR(world.up(), dvec3(0, 0, 1), 1e-15);

    EXPECT_GT(test::rotation_angle(local.orientation, world.orientation), 1.0);
}

TEST(Rig, LocalAndWorldSpinAgreeFromIdentity) {
    // From the identity orientation camera and world axes coincide, which is why the blog's
    // first spin example cannot tell them apart.
    const CameraPose start;
    const CameraPose a = rotate_on_self(start, {0, 1, 0}, 0.7, SpinFrame::local);
    const CameraPose b = rotate_on_self(start, {0, 1, 0}, 0.7, SpinFrame::world);
    EXPECT_LT(test::rotation_angle(a.orientation, b.orientation), 1e-15);
}

TEST(Rig, LookAtPointsForwardAndKeepsUpInPlane) {
    Random rng(test::kSeed + 2);
    SCOPED_TRACE(test::seed_trace(test::kSeed + 2));
    for (int i = 0; i < 500; ++i) {
        const dvec3 eye = rng.vec3(-5, 5), target = rng.vec3(-5, 5);
        const dvec3 up_ref = rng.unit_vector();
        const dvec3 forward = glm::normalize(target - eye);
        if (glm::length(glm::cross(forward, up_ref)) < 1e-3) continue;
        const CameraPose pose{eye, look_at(eye, target, up_ref)};
        EXPECT_NEAR(glm::length(pose.orientation), 1.0, 1e-14);
        EXPECT_VEC_NEAR(pose.forward(), forward, 1e-12);
        // Camera up lies in the plane of forward and the reference up, on the reference's side.
        EXPECT_NEAR(glm::dot(pose.right(), up_ref), 0.0, 1e-12);
        EXPECT_GT(glm::dot(pose.up(), up_ref), 0.0);
    }
}

TEST(Rig, LookAtAlongUpFallsBackToPitchedLevelCamera) {
    const CameraPose level;  // looks down -Z with +Y up
    const dvec3 eye(1, 2, 3);
    const dquat down = look_at(eye, eye - dvec3(0, 5, 0), {0, 1, 0});
    const dquat up = look_at(eye, eye + dvec3(0, 5, 0), {0, 1, 0});
    EXPECT_VEC_NEAR(down * dvec3(0, 0, -1), dvec3(0, -1, 0), 1e-15);
    EXPECT_VEC_NEAR(down * dvec3(0, 1, 0), dvec3(0, 0, -1), 1e-15);
    EXPECT_VEC_NEAR(up * dvec3(0, 1, 0), dvec3(0, 0, 1), 1e-15);
    EXPECT_LT(
        test::rotation_angle(
            down, rotate_on_self(level, {1, 0, 0}, radians(-90), SpinFrame::local).orientation),
        1e-15);
    EXPECT_LT(test::rotation_angle(
                  up, rotate_on_self(level, {1, 0, 0}, radians(90), SpinFrame::local).orientation),
              1e-15);
    // With up = ±Z the fallback reference is ±Y; the result is still a valid orthonormal camera.
    const dquat along_z = look_at(eye, eye + dvec3(0, 0, 2), {0, 0, 1});
    EXPECT_VEC_NEAR(along_z * dvec3(0, 0, -1), dvec3(0, 0, 1), 1e-15);
    EXPECT_VEC_NEAR(along_z * dvec3(0, 1, 0), dvec3(0, 1, 0), 1e-15);
}

TEST(Rig, QuatFromXyzwIsGltfLayout) {
    // glTF's rotation [0, sin 45°, 0, cos 45°] is 90° about +Y: it takes +X to -Z.
    const double h = std::sqrt(0.5);
    const dquat q = quat_from_xyzw({0.0, h, 0.0, h});
    EXPECT_EQ(q.w, h);
    EXPECT_EQ(q.x, 0.0);
    EXPECT_EQ(q.y, h);
    EXPECT_EQ(q.z, 0.0);
    EXPECT_VEC_NEAR(q * dvec3(1, 0, 0), dvec3(0, 0, -1), 1e-15);

    const dquat r = quat_from_xyzw({0.1, 0.2, 0.3, 0.4});
    EXPECT_EQ(r.w, 0.4);
    EXPECT_EQ(r.x, 0.1);
    EXPECT_EQ(r.y, 0.2);
    EXPECT_EQ(r.z, 0.3);
    const std::array<double, 4> back = xyzw_from_quat(r);
    EXPECT_EQ(back, (std::array<double, 4>{0.1, 0.2, 0.3, 0.4}));
}

TEST(Rig, PoseFromMatrixRemovesScaleAndRoundTrips) {
    Random rng(test::kSeed + 3);
    SCOPED_TRACE(test::seed_trace(test::kSeed + 3));
    for (int i = 0; i < 500; ++i) {
        const CameraPose pose{rng.vec3(-10, 10), rng.rotation()};
        const dmat4 rigid = world_from_camera(pose);
        // camera_from_world inverts world_from_camera.
        const dmat4 id = camera_from_world(pose) * rigid;
        for (int c = 0; c < 4; ++c) {
            dvec4 e(0.0);
            e[c] = 1.0;
            EXPECT_LE(glm::length(id[c] - e), 1e-12);
        }
        // glTF TRS: T * R * S with a non-uniform positive scale.
        const dvec3 scale = rng.vec3(0.1, 10.0);
        const dmat4 trs = rigid * glm::scale(dmat4(1.0), scale);
        const CameraPose back = pose_from_matrix(trs);
        EXPECT_VEC_NEAR(back.position, pose.position, 1e-12);
        EXPECT_LT(test::rotation_angle(back.orientation, pose.orientation), 1e-12);
        EXPECT_NEAR(glm::length(back.orientation), 1.0, 1e-14);

        // A mirrored node (negative determinant) keeps its view direction and up.
        const dvec3 mirror_scale(-rng.uniform(0.5, 2.0), rng.uniform(0.5, 2.0),
                                 rng.uniform(0.5, 2.0));
        const CameraPose mirrored = pose_from_matrix(rigid * glm::scale(dmat4(1.0), mirror_scale));
        EXPECT_LT(test::rotation_angle(mirrored.orientation, pose.orientation), 1e-12);
    }
}

TEST(Rig, PoseFromMatrixOrthonormalisesShear) {
    // Shear Y towards Z: the view direction (-Z column) is kept, up loses its Z component.
    dmat4 m(1.0);
    m[1] = dvec4(0.0, 1.0, 0.5, 0.0);
    m[3] = dvec4(1.0, 2.0, 3.0, 1.0);
    const CameraPose pose = pose_from_matrix(m);
    EXPECT_VEC_NEAR(pose.forward(), dvec3(0, 0, -1), 1e-15);
    EXPECT_VEC_NEAR(pose.up(), dvec3(0, 1, 0), 1e-15);
    EXPECT_VEC_NEAR(pose.position, dvec3(1, 2, 3), 0.0);
}

TEST(Rig, PoseFromSingularMatrixThrows) {
    dmat4 m(1.0);
    m[2] = dvec4(0.0);
    EXPECT_THROW(pose_from_matrix(m), InputError);
    dmat4 collinear(1.0);
    collinear[1] = collinear[2];
    EXPECT_THROW(pose_from_matrix(collinear), InputError);
}

}  // namespace
}  // namespace orbitrace
