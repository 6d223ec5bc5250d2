// Keyframed paths: slerp properties (GLM's edge list), squad and Catmull-Rom C1 continuity,
// step keys and holding the end keys.
#include "test_util.h"

#include "camera/camera_path.h"

namespace orbitrace {
namespace {

using test::Random;
using test::rotation_angle;

CameraPath make_path(std::vector<PathKeyframe> keys, OrientationInterpolation o,
                     PositionInterpolation p) {
    return CameraPath::from_keyframes(100, 24.0, std::move(keys), o, p, std::nullopt);
}

// Angular velocity (world frame, radians per frame) by a one-sided finite difference.
dvec3 angular_velocity(const CameraPath& path, double frame, double h) {
    const dquat a = path.pose_at(frame).orientation;
    dquat b = path.pose_at(frame + h).orientation;
    if (glm::dot(a, b) < 0.0) b = -b;
    const dquat d = b * glm::conjugate(a);
    return 2.0 * dvec3(d.x, d.y, d.z) / h;
}

dvec3 velocity(const CameraPath& path, double frame, double h) {
    return (path.pose_at(frame + h).position - path.pose_at(frame).position) / h;
}

TEST(Slerp, EndpointsSpeedNormAndShortArc) {
    Random rng(test::kSeed + 30);
    SCOPED_TRACE(test::seed_trace(test::kSeed + 30));
    for (int i = 0; i < 300; ++i) {
        const dquat a = rng.rotation(), b = rng.rotation();
        const CameraPath path =
            make_path({{0.0, {{}, a}}, {10.0, {{}, b}}}, OrientationInterpolation::slerp,
                      PositionInterpolation::linear);
        // Same keys with b given as -b: the same rotation, so the same path.
        const CameraPath flipped =
            make_path({{0.0, {{}, a}}, {10.0, {{}, -b}}}, OrientationInterpolation::slerp,
                      PositionInterpolation::linear);
        EXPECT_LE(rotation_angle(path.pose_at(0).orientation, a), 1e-15);
        EXPECT_LE(rotation_angle(path.pose_at(10).orientation, b), 1e-15);
        // Shortest arc: the total turn is the smaller of the two ways round, at most 180°.
        const double total = rotation_angle(a, b);
        EXPECT_LE(total, kPiD);
        for (double t = 0.0; t <= 1.0; t += 0.0625) {
            const dquat q = path.pose_at(10.0 * t).orientation;
            EXPECT_NEAR(glm::length(q), 1.0, 1e-14);
            // Constant angular speed: the angle from a grows linearly, the rest is left to b.
            EXPECT_NEAR(rotation_angle(a, q), t * total, 1e-9);
            EXPECT_NEAR(rotation_angle(q, b), (1.0 - t) * total, 1e-9);
            EXPECT_LE(rotation_angle(q, flipped.pose_at(10.0 * t).orientation), 1e-12);
        }
    }
}

TEST(Slerp, NearlyEqualAndNearlyOppositeKeysGiveNoNaN) {
    const dquat a = axis_angle({0.3, 1, 0.2}, 0.4);
    for (double angle : {0.0, 1e-12, 1e-7, radians(179.9999), kPiD - 1e-9, kPiD}) {
        SCOPED_TRACE(angle);
        const dquat b = axis_angle({1, -0.5, 0.25}, angle) * a;
        const CameraPath path =
            make_path({{0.0, {{}, a}}, {1.0, {{}, b}}}, OrientationInterpolation::slerp,
                      PositionInterpolation::linear);
        for (double t = 0.0; t <= 1.0; t += 0.125) {
            const dquat q = path.pose_at(t).orientation;
            ASSERT_TRUE(std::isfinite(q.w) && std::isfinite(q.x) && std::isfinite(q.y) &&
                        std::isfinite(q.z));
            EXPECT_NEAR(glm::length(q), 1.0, 1e-14);
            EXPECT_NEAR(rotation_angle(a, q), t * rotation_angle(a, b), 1e-6);
        }
    }
}

std::vector<PathKeyframe> random_keys(Random& rng, int count, bool uneven) {
    std::vector<PathKeyframe> keys;
    double frame = rng.uniform(-2.0, 2.0);
    dquat q = rng.rotation();
    for (int i = 0; i < count; ++i) {
        keys.push_back({frame, {rng.vec3(-4, 4), q}});
        frame += uneven ? rng.uniform(2.0, 12.0) : 8.0;
        // Large steps (up to ~150°) so the arcs and sign fixing matter; random signs.
        q = axis_angle(rng.unit_vector(), rng.uniform(0.2, 2.6)) * q;
        if (rng.uniform(0.0, 1.0) < 0.5) q = -q;
    }
    return keys;
}

TEST(Squad, PassesThroughKeysAndIsC1ThereEvenWithUnevenKeys) {
    Random rng(test::kSeed + 31);
    SCOPED_TRACE(test::seed_trace(test::kSeed + 31));
    double worst_squad_jump = 0.0, worst_slerp_jump = 0.0;
    for (int trial = 0; trial < 100; ++trial) {
        const std::vector<PathKeyframe> keys = random_keys(rng, 5, trial % 2 == 1);
        const CameraPath squad =
            make_path(keys, OrientationInterpolation::squad, PositionInterpolation::linear);
        const CameraPath slerp =
            make_path(keys, OrientationInterpolation::slerp, PositionInterpolation::linear);
        for (size_t i = 0; i < keys.size(); ++i) {
            EXPECT_LE(
                rotation_angle(squad.pose_at(keys[i].frame).orientation, keys[i].pose.orientation),
                1e-12);
            if (i == 0 || i + 1 == keys.size()) continue;
            const double h = 1e-5, f = keys[i].frame;
            const dvec3 w_in = angular_velocity(squad, f - h, h);
            const dvec3 w_out = angular_velocity(squad, f, h);
            const double scale = std::max(1e-3, glm::length(w_in));
            worst_squad_jump = std::max(worst_squad_jump, glm::length(w_out - w_in) / scale);
            const dvec3 s_in = angular_velocity(slerp, f - h, h);
            const dvec3 s_out = angular_velocity(slerp, f, h);
            worst_slerp_jump =
                std::max(worst_slerp_jump, glm::length(s_out - s_in) / glm::length(s_in));
        }
        for (double f = keys.front().frame; f <= keys.back().frame; f += 0.37)
            EXPECT_NEAR(glm::length(squad.pose_at(f).orientation), 1.0, 1e-12);
    }
    // Finite differences of step 1e-5 leave O(h) relative error; slerp's kink is O(1).
    EXPECT_LT(worst_squad_jump, 1e-3);
    EXPECT_GT(worst_slerp_jump, 0.1);
}

TEST(CatmullRom, PassesThroughKeysAndIsC1) {
    Random rng(test::kSeed + 32);
    SCOPED_TRACE(test::seed_trace(test::kSeed + 32));
    for (int trial = 0; trial < 100; ++trial) {
        const std::vector<PathKeyframe> keys = random_keys(rng, 6, true);
        const CameraPath cr =
            make_path(keys, OrientationInterpolation::slerp, PositionInterpolation::catmull_rom);
        const CameraPath lin =
            make_path(keys, OrientationInterpolation::slerp, PositionInterpolation::linear);
        for (size_t i = 0; i < keys.size(); ++i) {
            EXPECT_VEC_NEAR(cr.pose_at(keys[i].frame).position, keys[i].pose.position, 1e-12);
            EXPECT_VEC_NEAR(lin.pose_at(keys[i].frame).position, keys[i].pose.position, 1e-12);
            if (i == 0 || i + 1 == keys.size()) continue;
            const double h = 1e-6, f = keys[i].frame;
            const dvec3 v_in = velocity(cr, f - h, h), v_out = velocity(cr, f, h);
            EXPECT_LE(glm::length(v_out - v_in), 1e-4 * std::max(1.0, glm::length(v_in)));
            // The tangent is the central difference over the neighbours.
            const dvec3 expected = (keys[i + 1].pose.position - keys[i - 1].pose.position) /
                                   (keys[i + 1].frame - keys[i - 1].frame);
            EXPECT_VEC_NEAR(v_out, expected, 1e-4 * std::max(1.0, glm::length(expected)));
        }
    }
}

TEST(KeyframePath, StepHoldsEachKeyUntilTheNext) {
    const dquat a = axis_angle({0, 1, 0}, 0.3), b = axis_angle({1, 0, 0}, 1.2);
    const CameraPath path = make_path({{2.5, {{0, 0, 0}, a}}, {7.25, {{1, 2, 3}, b}}},
                                      OrientationInterpolation::step, PositionInterpolation::step);
    EXPECT_VEC_NEAR(path.pose_at(7.2).position, dvec3(0, 0, 0), 0.0);
    EXPECT_LE(rotation_angle(path.pose_at(7.2).orientation, a), 1e-15);
    EXPECT_VEC_NEAR(path.pose_at(7.25).position, dvec3(1, 2, 3), 0.0);
    EXPECT_LE(rotation_angle(path.pose_at(7.25).orientation, b), 1e-15);
}

TEST(KeyframePath, FramesOutsideTheKeysHoldTheEndKeys) {
    const dquat a = axis_angle({0, 1, 0}, 0.3), b = axis_angle({1, 0, 0}, 1.2);
    for (auto o : {OrientationInterpolation::slerp, OrientationInterpolation::squad}) {
        const CameraPath path =
            make_path({{2.5, {{0, 0, 0}, a}}, {4.5, {{1, 1, 1}, b}}, {7.25, {{1, 2, 3}, b}}}, o,
                      PositionInterpolation::catmull_rom);
        EXPECT_VEC_NEAR(path.pose_at(-10).position, dvec3(0, 0, 0), 0.0);
        EXPECT_LE(rotation_angle(path.pose_at(0).orientation, a), 1e-15);
        EXPECT_VEC_NEAR(path.pose_at(99).position, dvec3(1, 2, 3), 0.0);
        EXPECT_LE(rotation_angle(path.pose_at(1e6).orientation, b), 1e-15);
        // Fractional key frames are hit exactly.
        EXPECT_VEC_NEAR(path.pose_at(4.5).position, dvec3(1, 1, 1), 1e-15);
    }
}

TEST(KeyframePath, SignsAreFixedAtConstruction) {
    // Keys 170° apart on alternating quaternion signs: every segment must still take the short
    // way, so the midpoint is 85° from each key, never 95°.
    const dquat a(1, 0, 0, 0);
    const dquat b = -axis_angle({0, 0, 1}, radians(170));
    const dquat c = axis_angle({0, 0, 1}, radians(340));
    const CameraPath path =
        make_path({{0, {{}, a}}, {1, {{}, b}}, {2, {{}, c}}}, OrientationInterpolation::slerp,
                  PositionInterpolation::linear);
    EXPECT_NEAR(rotation_angle(path.pose_at(0.5).orientation, a), radians(85), 1e-12);
    EXPECT_NEAR(rotation_angle(path.pose_at(1.5).orientation, b), radians(85), 1e-12);
    // And the quaternions along the path are continuous (no jump to the other hemisphere).
    for (double f = 0.0; f < 2.0; f += 0.01)
        EXPECT_GT(glm::dot(path.pose_at(f).orientation, path.pose_at(f + 0.01).orientation), 0.99);
}

TEST(KeyframePath, RejectsUnsortedAndDuplicateKeys) {
    const CameraPose p;
    EXPECT_THROW(
        make_path({{1, p}, {1, p}}, OrientationInterpolation::slerp, PositionInterpolation::linear),
        InputError);
    EXPECT_THROW(
        make_path({{2, p}, {1, p}}, OrientationInterpolation::slerp, PositionInterpolation::linear),
        InputError);
    EXPECT_THROW(make_path({}, OrientationInterpolation::slerp, PositionInterpolation::linear),
                 InputError);
}

}  // namespace
}  // namespace orbitrace
