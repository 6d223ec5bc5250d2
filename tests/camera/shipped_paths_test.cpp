// Every shipped path in camera_paths/ parses, and the keyframed fly-around keeps its subject.
#include "test_util.h"

#include "camera/camera_path.h"

#include <filesystem>

namespace orbitrace {
namespace {

TEST(ShippedPaths, EveryFileParses) {
    const std::filesystem::path dir = std::string(ORBITRACE_SOURCE_DIR) + "/camera_paths";
    int count = 0;
    for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {  // any_model/ too
        if (entry.path().extension() != ".json") continue;
        SCOPED_TRACE(entry.path().string());
        ++count;
        EXPECT_NO_THROW({
            const CameraPath path = load_camera_path(entry.path());
            EXPECT_GT(path.frame_count(), 0);
            ASSERT_TRUE(path.yfov_rad());
            EXPECT_NEAR(*path.yfov_rad(), radians(40.0), 1e-15);
            // Every path starts at (0,0,3), looking at the origin with +Y up.
            EXPECT_VEC_NEAR(path.pose_at(0).position, dvec3(0, 0, 3), 0.0);
            EXPECT_VEC_NEAR(path.pose_at(0).forward(), dvec3(0, 0, -1), 1e-15);
            EXPECT_VEC_NEAR(path.pose_at(0).up(), dvec3(0, 1, 0), 1e-15);
        });
    }
    EXPECT_EQ(count, 14);  // 8, and the six blog paths placed on any model
}

TEST(ShippedPaths, SlerpKeyframesKeepTheOriginInView) {
    const CameraPath path = load_camera_path(test::shipped_path("slerp_keyframes.json"));
    ASSERT_TRUE(path.is_keyframed());
    const PinholeProjection projection{*path.yfov_rad(), 640, 480};
    double widest_key_gap = 0.0;
    for (double f = 0.0; f <= path.frame_count() - 1; f += 0.25) {
        const CameraPose pose = path.pose_at(f);
        const double radius = glm::length(pose.position);
        EXPECT_GE(radius, 2.8) << f;
        EXPECT_LE(radius, 5.0) << f;
        const auto px = projection.project(pose, dvec3(0.0));
        ASSERT_TRUE(px) << f;
        // Inside the central 80% of the frame.
        EXPECT_GT(px->x, 64.0) << f;
        EXPECT_LT(px->x, 576.0) << f;
        EXPECT_GT(px->y, 48.0) << f;
        EXPECT_LT(px->y, 432.0) << f;
    }
    const int keys[] = {0, 24, 48, 72, 96, 119};
    for (int i = 0; i + 1 < 6; ++i)
        widest_key_gap =
            std::max(widest_key_gap, test::rotation_angle(path.pose_at(keys[i]).orientation,
                                                          path.pose_at(keys[i + 1]).orientation));
    EXPECT_GT(widest_key_gap, radians(90.0));
}

}  // namespace
}  // namespace orbitrace
