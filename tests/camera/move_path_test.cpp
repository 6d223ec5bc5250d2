// Move-list paths: the closed form against the blog's per-frame calls, orbit invariants on the
// shipped blog paths, long loops without drift and fractional frames along the arc.
#include "test_util.h"

#include "camera/camera_path.h"

namespace orbitrace {
namespace {

using test::Random;
using test::rotation_angle;

// The blog's way: call the rig once per move, every frame, accumulating.
CameraPose apply_moves(CameraPose pose, const std::vector<Move>& moves) {
    for (const Move& m : moves) {
        if (const auto* o = std::get_if<OrbitMove>(&m))
            pose = rotate_around(pose, o->pivot, o->axis, o->rad_per_frame);
        else {
            const auto& s = std::get<SpinMove>(m);
            pose = rotate_on_self(pose, s.axis, s.rad_per_frame, s.frame);
        }
    }
    return pose;
}

std::vector<Move> random_moves(Random& rng) {
    std::vector<Move> moves;
    const int count = 1 + int(rng.uniform(0.0, 4.0));
    for (int i = 0; i < count; ++i) {
        const double pick = rng.uniform(0.0, 3.0);
        const double rate = radians(rng.uniform(-10.0, 10.0));
        if (pick < 1.0)
            moves.push_back(OrbitMove{rng.vec3(-2, 2), rng.unit_vector(), rate});
        else
            moves.push_back(SpinMove{rng.unit_vector(), rate,
                                     pick < 2.0 ? SpinFrame::local : SpinFrame::world});
    }
    return moves;
}

const PinholeProjection kProjection{radians(40.0), 640, 480};

TEST(MovePath, ClosedFormMatchesPerFrameCalls) {
    Random rng(test::kSeed + 20);
    SCOPED_TRACE(test::seed_trace(test::kSeed + 20));
    for (int trial = 0; trial < 200; ++trial) {
        const std::vector<Move> moves = random_moves(rng);
        const CameraPose start{rng.vec3(-4, 4), rng.rotation()};
        const CameraPath path = CameraPath::from_moves(60, 24.0, start, moves, std::nullopt);
        CameraPose iterated = start;
        for (int n = 0; n <= 60; ++n) {
            const CameraPose closed = path.pose_at(n);
            ASSERT_LE(glm::length(closed.position - iterated.position), 1e-9)
                << "trial " << trial << " frame " << n;
            ASSERT_LE(rotation_angle(closed.orientation, iterated.orientation), 1e-9)
                << "trial " << trial << " frame " << n;
            iterated = apply_moves(iterated, moves);
        }
    }
}

TEST(MovePath, FractionalFramesFollowTheSameMotion) {
    // M^(t+1) = M(M^t): one more frame of moves after a fractional frame lands on the pose a
    // whole frame later. This pins the in-between poses to the motion's own one-parameter group.
    Random rng(test::kSeed + 21);
    SCOPED_TRACE(test::seed_trace(test::kSeed + 21));
    for (int trial = 0; trial < 200; ++trial) {
        const std::vector<Move> moves = random_moves(rng);
        const CameraPose start{rng.vec3(-4, 4), rng.rotation()};
        const CameraPath path = CameraPath::from_moves(60, 24.0, start, moves, std::nullopt);
        const double t = rng.uniform(0.0, 50.0);
        const CameraPose next = apply_moves(path.pose_at(t), moves);
        EXPECT_LE(glm::length(next.position - path.pose_at(t + 1.0).position), 1e-9);
        EXPECT_LE(rotation_angle(next.orientation, path.pose_at(t + 1.0).orientation), 1e-9);
        // Continuity at integer frames.
        const int n = int(t);
        EXPECT_LE(glm::length(path.pose_at(n + 1e-9).position - path.pose_at(n).position), 1e-8);
        EXPECT_LE(rotation_angle(path.pose_at(n - 1e-9).orientation, path.pose_at(n).orientation),
                  1e-8);
    }
}

void expect_centred_orbit(const std::string& name, const dvec3& axis) {
    SCOPED_TRACE(name);
    const CameraPath path = load_camera_path(test::shipped_path(name));
    ASSERT_EQ(path.frame_count(), 120);
    ASSERT_TRUE(path.yfov_rad());
    const CameraPose start = path.pose_at(0);
    for (int n = 0; n <= 120; ++n) {
        const CameraPose pose = path.pose_at(n);
        EXPECT_NEAR(glm::length(pose.position), 3.0, 1e-12);
        const auto px = kProjection.project(pose, dvec3(0.0));
        ASSERT_TRUE(px);
        EXPECT_VEC_NEAR(*px, dvec2(320.0, 240.0), 1e-9);
        // Orbiting about `axis`: the component along it is constant, the rest turns 3° a frame.
        EXPECT_NEAR(glm::dot(pose.position, axis), glm::dot(start.position, axis), 1e-12);
    }
    // Seamless loop: frame 120 is frame 0 again.
    EXPECT_VEC_NEAR(path.pose_at(120).position, start.position, 1e-9);
    EXPECT_LE(rotation_angle(path.pose_at(120).orientation, start.orientation), 1e-9);
    EXPECT_GT(rotation_angle(path.pose_at(60).orientation, start.orientation), 3.0);
}

TEST(MovePath, BlogOrbitsKeepTheTargetCentredAndLoop) {
    expect_centred_orbit("blog_orbit_x.json", {1, 0, 0});
    expect_centred_orbit("blog_orbit_y.json", {0, 1, 0});
    expect_centred_orbit("blog_orbit_z.json", {0, 0, 1});
}

TEST(MovePath, BlogOrbitZRollsAboutTheViewAxis) {
    // Orbiting about +Z from (0,0,3) does not move the camera at all: it rolls.
    const CameraPath path = load_camera_path(test::shipped_path("blog_orbit_z.json"));
    EXPECT_VEC_NEAR(path.pose_at(30).position, dvec3(0, 0, 3), 1e-12);
    EXPECT_VEC_NEAR(path.pose_at(30).up(), dvec3(-1, 0, 0), 1e-12);
}

TEST(MovePath, OffsetPivotStaysOnItsOwnPixel) {
    const CameraPath path = load_camera_path(test::shipped_path("blog_orbit_offset_pivot.json"));
    const dvec3 pivot(-0.5, 0, 0);
    const auto first = kProjection.project(path.pose_at(0), pivot);
    ASSERT_TRUE(first);
    EXPECT_LT(first->x, 320.0 - 10.0);  // off-centre, left of the target
    EXPECT_NEAR(first->y, 240.0, 1e-9);
    const double radius = glm::length(path.pose_at(0).position - pivot);
    for (int n = 0; n <= 120; ++n) {
        const CameraPose pose = path.pose_at(n);
        EXPECT_NEAR(glm::length(pose.position - pivot), radius, 1e-12);
        const auto px = kProjection.project(pose, pivot);
        ASSERT_TRUE(px);
        EXPECT_VEC_NEAR(*px, *first, 1e-9);
    }
    // The target, unlike the pivot, wanders off the centre.
    EXPECT_GT(glm::length(*kProjection.project(path.pose_at(10), dvec3(0.0)) - dvec2(320, 240)),
              5.0);
    EXPECT_VEC_NEAR(path.pose_at(120).position, path.pose_at(0).position, 1e-9);
}

TEST(MovePath, OrbitOverThePolesTurnsUpContinuouslyUnlikeFixedUpLookAt) {
    const CameraPath path = load_camera_path(test::shipped_path("blog_orbit_x.json"));
    double max_quat_step = 0.0, max_look_at_step = 0.0;
    for (int n = 0; n < 120; ++n) {
        const CameraPose a = path.pose_at(n), b = path.pose_at(n + 1);
        max_quat_step = std::max(max_quat_step, test::vector_angle(a.up(), b.up()));
        // A look-at camera with fixed world up, following the same positions.
        const dvec3 up_a = look_at(a.position, dvec3(0.0), {0, 1, 0}) * dvec3(0, 1, 0);
        const dvec3 up_b = look_at(b.position, dvec3(0.0), {0, 1, 0}) * dvec3(0, 1, 0);
        max_look_at_step = std::max(max_look_at_step, test::vector_angle(up_a, up_b));
    }
    // The quaternion camera's up turns exactly 3° a frame, right over the poles.
    EXPECT_NEAR(max_quat_step, radians(3.0), 1e-12);
    // The look-at camera's up flips (about 180°) when it passes over the top.
    EXPECT_GT(max_look_at_step, radians(90.0));
    // It passes exactly over the poles: frame 30 straight above or below the target.
    EXPECT_NEAR(std::abs(path.pose_at(30).position.y), 3.0, 1e-12);
}

TEST(MovePath, OrbitXyIsPowerOfQxQy) {
    const CameraPath path = load_camera_path(test::shipped_path("blog_orbit_xy.json"));
    ASSERT_EQ(path.frame_count(), 240);
    const dquat qx = axis_angle({1, 0, 0}, radians(0.5));
    const dquat qy = axis_angle({0, 1, 0}, radians(0.5));
    // "Y then X" with left multiplication: o -> qx (qy o), so one frame is qx qy.
    const dquat step = qx * qy;
    const dquat wrong_order = qy * qx;
    const dquat start = path.pose_at(0).orientation;
    for (int n = 0; n <= 240; ++n) {
        const CameraPose pose = path.pose_at(n);
        const dquat expected = glm::pow(step, double(n)) * start;
        EXPECT_LE(rotation_angle(pose.orientation, expected), 1e-12) << "frame " << n;
        EXPECT_VEC_NEAR(pose.position, glm::pow(step, double(n)) * dvec3(0, 0, 3), 1e-12);
        const auto px = kProjection.project(pose, dvec3(0.0));
        ASSERT_TRUE(px);
        EXPECT_VEC_NEAR(*px, dvec2(320.0, 240.0), 1e-9);
    }
    EXPECT_GT(rotation_angle(path.pose_at(240).orientation, glm::pow(wrong_order, 240.0) * start),
              1e-3);
}

TEST(MovePath, SevenHundredTwentyHalfDegreesReturnExactly) {
    const CameraPose start{{0.3, -1.0, 3.0}, axis_angle({1, 2, 3}, 0.4)};
    const dvec3 axis(0.2, 1.0, -0.3);
    const std::vector<std::vector<Move>> cases = {
        {OrbitMove{{0.5, 0.0, -1.0}, axis, radians(0.5)}},
        {SpinMove{axis, radians(0.5), SpinFrame::world}},
        {SpinMove{axis, radians(0.5), SpinFrame::local}},
    };
    for (const auto& moves : cases) {
        const CameraPath path = CameraPath::from_moves(720, 24.0, start, moves, std::nullopt);
        EXPECT_VEC_NEAR(path.pose_at(720).position, start.position, 1e-9);
        EXPECT_LE(rotation_angle(path.pose_at(720).orientation, start.orientation), 1e-9);
        EXPECT_GT(rotation_angle(path.pose_at(360).orientation, start.orientation), 3.0);
    }
}

TEST(MovePath, FractionalOrbitFramesLieOnTheArc) {
    const CameraPath path = load_camera_path(test::shipped_path("blog_orbit_y.json"));
    for (double f = 0.0; f < 5.0; f += 0.125) {
        const CameraPose pose = path.pose_at(f);
        EXPECT_NEAR(glm::length(pose.position), 3.0, 1e-12) << f;
        EXPECT_VEC_NEAR(*kProjection.project(pose, dvec3(0.0)), dvec2(320, 240), 1e-9);
    }
    // Half a frame is the blog's call with half the angle, not the chord midpoint.
    const CameraPose half = path.pose_at(7.5);
    const CameraPose expected = rotate_around(path.pose_at(7), dvec3(0.0), {0, 1, 0}, radians(1.5));
    EXPECT_VEC_NEAR(half.position, expected.position, 1e-12);
    EXPECT_LE(rotation_angle(half.orientation, expected.orientation), 1e-12);
    const dvec3 chord_mid = 0.5 * (path.pose_at(7).position + path.pose_at(8).position);
    EXPECT_GT(glm::length(half.position - chord_mid), 1e-3);
}

TEST(MovePath, FramesOutsideTheRangeExtrapolate) {
    const CameraPath path = load_camera_path(test::shipped_path("blog_orbit_y.json"));
    const CameraPose before = path.pose_at(-1);
    const CameraPose after = rotate_around(before, dvec3(0.0), {0, 1, 0}, radians(3.0));
    EXPECT_VEC_NEAR(after.position, path.pose_at(0).position, 1e-12);
    EXPECT_LE(rotation_angle(path.pose_at(119).orientation, path.pose_at(-1).orientation), 1e-12);
}

TEST(MovePath, BlogSpinIsAWorldSpinInPlace) {
    const CameraPath path = load_camera_path(test::shipped_path("blog_spin_y.json"));
    EXPECT_EQ(path.frame_count(), 103);
    for (int n = 0; n < 103; ++n) {
        const CameraPose pose = path.pose_at(n);
        EXPECT_VEC_NEAR(pose.position, dvec3(0, 0, 3), 0.0);
        EXPECT_VEC_NEAR(pose.up(), dvec3(0, 1, 0), 1e-12);
        EXPECT_NEAR(test::vector_angle(pose.forward(), dvec3(0, 0, -1)),
                    std::abs(std::remainder(radians(3.5 * n), 2 * kPiD)), 1e-12);
    }
}

TEST(MovePath, ScrewOfTwoOrbitsSlidesAlongItsAxis) {
    // Orbits about crossed axes through different pivots compose to a screw: rotation about one
    // axis plus a slide along it, so the camera never returns but the closed form still matches.
    const std::vector<Move> moves = {OrbitMove{{1, 0, 0}, {0, 1, 0}, radians(20)},
                                     OrbitMove{{0, 0, 2}, {1, 0, 0}, radians(15)}};
    const CameraPose start{{0, 0, 3}, dquat(1, 0, 0, 0)};
    const CameraPath path = CameraPath::from_moves(100, 24.0, start, moves, std::nullopt);
    CameraPose iterated = start;
    for (int n = 0; n < 100; ++n) {
        EXPECT_VEC_NEAR(path.pose_at(n).position, iterated.position, 1e-9);
        iterated = apply_moves(iterated, moves);
    }
}

TEST(MovePath, RejectsDegenerateMoves) {
    const CameraPose start;
    EXPECT_THROW(CameraPath::from_moves(
                     10, 24.0, start, {SpinMove{dvec3(0.0), 0.1, SpinFrame::local}}, std::nullopt),
                 InputError);
    EXPECT_THROW(CameraPath::from_moves(10, 24.0, start, {OrbitMove{dvec3(NAN), {0, 1, 0}, 0.1}},
                                        std::nullopt),
                 InputError);
    EXPECT_THROW(CameraPath::from_moves(0, 24.0, start, {}, std::nullopt), InputError);
    EXPECT_THROW(CameraPath::from_moves(10, 0.0, start, {}, std::nullopt), InputError);
}

}  // namespace
}  // namespace orbitrace
