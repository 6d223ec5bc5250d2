// PinholeProjection: the conventions written in camera.h, pinned (Mitsuba test_perspective).
#include "test_util.h"

#include "camera/camera.h"

namespace orbitrace {
namespace {

using test::Random;
using test::vector_angle;

PinholeProjection make_projection() {
    PinholeProjection p;
    p.yfov_rad = radians(40.0);
    p.width = 64;
    p.height = 48;
    return p;
}

TEST(Projection, FramingPoseSeesTheWholeSphereFromFrontRightAbove) {
    const dvec3 centre(1.0, -2.0, 0.5);
    const double radius = 3.0, yfov = radians(40.0), aspect = 4.0 / 3.0;
    const CameraPose pose = framing_pose(centre, radius, yfov, aspect);
    const dvec3 to_camera = pose.position - centre;
    EXPECT_NEAR(glm::length(to_camera), fit_distance(radius, yfov, aspect), 1e-9);
    EXPECT_GT(to_camera.x, 0.0);  // right
    EXPECT_GT(to_camera.y, 0.0);  // above
    EXPECT_GT(to_camera.z, 0.0);  // in front (+Z)
    EXPECT_LT(vector_angle(pose.forward(), -to_camera), 1e-9);  // looks at the centre
    EXPECT_GT(pose.up().y, 0.0);
    EXPECT_NEAR(pose.right().y, 0.0, 1e-12);  // no roll
    // The sphere fits the narrower (vertical) half field of view, with the 10 % margin.
    EXPECT_LT(std::asin(radius / glm::length(to_camera)), 0.5 * yfov);
}

TEST(Projection, CentrePixelRayIsForward) {
    const PinholeProjection p = make_projection();
    EXPECT_VEC_NEAR(p.direction_camera(32.0, 24.0), dvec3(0, 0, -1), 1e-15);
    const CameraPose pose{{1, 2, 3}, axis_angle({1, 2, 3}, 0.8)};
    const auto centre = p.project(pose, pose.position + 7.0 * pose.forward());
    ASSERT_TRUE(centre);
    EXPECT_VEC_NEAR(*centre, dvec2(32.0, 24.0), 1e-12);
}

TEST(Projection, EdgeRaysAreAtHalfTheFieldOfView) {
    const PinholeProjection p = make_projection();
    const dvec3 forward(0, 0, -1);
    // Top edge centre: half the vertical fov above the axis; +Y is up, pixel y grows down.
    const dvec3 top = p.direction_camera(32.0, 0.0);
    EXPECT_NEAR(vector_angle(top, forward), radians(20.0), 1e-14);
    EXPECT_GT(top.y, 0.0);
    EXPECT_NEAR(vector_angle(p.direction_camera(32.0, 48.0), forward), radians(20.0), 1e-14);
    // Left edge: horizontal half fov, atan(aspect tan(yfov/2)); pixel x grows to the right.
    const double half_h = std::atan(p.aspect() * std::tan(radians(20.0)));
    const dvec3 left = p.direction_camera(0.0, 24.0);
    EXPECT_NEAR(vector_angle(left, forward), half_h, 1e-14);
    EXPECT_LT(left.x, 0.0);
    // Adjacent pixels along the vertical centre line are tan-spaced on the image plane.
    const double pixel = 2.0 * std::tan(radians(20.0)) / 48.0;
    EXPECT_NEAR(vector_angle(p.direction_camera(32.0, 24.0), p.direction_camera(32.0, 25.0)),
                std::atan(pixel), 1e-14);
}

TEST(Projection, ProjectInvertsDirectionCamera) {
    const PinholeProjection p = make_projection();
    Random rng(test::kSeed + 10);
    SCOPED_TRACE(test::seed_trace(test::kSeed + 10));
    for (int i = 0; i < 1000; ++i) {
        const CameraPose pose{rng.vec3(-5, 5), rng.rotation()};
        const dvec2 px(rng.uniform(-10.0, 74.0), rng.uniform(-10.0, 58.0));
        const dvec3 d = p.direction_camera(px.x, px.y);
        EXPECT_NEAR(glm::length(d), 1.0, 1e-15);
        EXPECT_LT(d.z, 0.0);
        const dvec3 world = pose.position + rng.uniform(0.1, 100.0) * (pose.orientation * d);
        const auto back = p.project(pose, world);
        ASSERT_TRUE(back);
        EXPECT_VEC_NEAR(*back, px, 1e-9);
    }
}

TEST(Projection, PointsBehindTheCameraDoNotProject) {
    const PinholeProjection p = make_projection();
    const CameraPose pose;
    EXPECT_FALSE(p.project(pose, {0, 0, 1}));
    EXPECT_FALSE(p.project(pose, {1, 0, 0}));  // in the camera plane
    EXPECT_TRUE(p.project(pose, {0, 0, -1}));
}

}  // namespace
}  // namespace orbitrace
