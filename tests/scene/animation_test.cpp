// glTF node animation as a camera path: STEP, LINEAR (slerp) and CUBICSPLINE channels of
// InterpolationTest, and BoxAnimated's parent chain, against poses computed by hand from the
// key values in those files.
#include "scene/gltf_loader.h"

#include <gtest/gtest.h>

namespace orbitrace {
namespace {

Scene load(const std::string& rel) {
    LoadOptions opt;
    opt.warn = [](const std::string&) {};
    return load_gltf(std::string(ORBITRACE_TEST_MODELS_DIR) + "/" + rel, opt);
}

dvec3 translation_of(const dmat4& m) { return dvec3(m[3]); }

TEST(NodeAnimation, LinearRotationIsSlerp) {
    // Cube.005 keys: t=0 identity, t=0.41667 -45 deg about Z. Halfway: -22.5 deg about Z.
    const Scene s = load("InterpolationTest/InterpolationTest.gltf");
    const int32_t n = s.find_node("Cube.005");
    ASSERT_GE(n, 0);
    const dmat4 m = s.node_world_at(n, 0.4166666567325592 / 2);
    const dvec3 up = glm::normalize(dvec3(m[1]));
    EXPECT_NEAR(up.x, std::sin(radians(22.5)), 1e-6);
    EXPECT_NEAR(up.y, std::cos(radians(22.5)), 1e-6);
    EXPECT_NEAR(glm::distance(translation_of(m), dvec3(-3.311399221420288, 3.356412410736084, 0.0)), 0.0, 1e-6);
    // Before the first key and after the last the end keys hold (-180 deg: up = -Y).
    EXPECT_NEAR(glm::normalize(dvec3(s.node_world_at(n, 5.0)[1])).y, -1.0, 1e-6);
}

TEST(NodeAnimation, StepHoldsEachKey) {
    // Cube.006 translation keys y: 6.665 (t=0), 10 (t=0.4583), 6 (t=0.8333).
    const Scene s = load("InterpolationTest/InterpolationTest.gltf");
    const int32_t n = s.find_node("Cube.006");
    EXPECT_NEAR(translation_of(s.node_world_at(n, 0.45)).y, 6.665226459503174, 1e-6);
    EXPECT_NEAR(translation_of(s.node_world_at(n, 0.46)).y, 10.0, 1e-6);
    EXPECT_NEAR(translation_of(s.node_world_at(n, 0.8)).y, 10.0, 1e-6);
    EXPECT_NEAR(translation_of(s.node_world_at(n, 0.84)).y, 6.0, 1e-6);
}

TEST(NodeAnimation, CubicSplineUsesHermiteBasis) {
    // Cube.008: y keys 6.640117 (t=0), 10 (t=0.41667), all tangents zero. At u = 1/4 the Hermite
    // basis gives h00 = 0.84375, h01 = 0.15625 (linear would give 0.75 / 0.25).
    const Scene s = load("InterpolationTest/InterpolationTest.gltf");
    const int32_t n = s.find_node("Cube.008");
    const double t = 0.4166666567325592 / 4;
    EXPECT_NEAR(translation_of(s.node_world_at(n, t)).y, 0.84375 * 6.640117168426514 + 0.15625 * 10.0, 1e-5);
    EXPECT_NEAR(translation_of(s.node_world_at(n, 0.4166666567325592)).y, 10.0, 1e-6);
}

TEST(NodeAnimation, ParentChannelsApplyToChildren) {
    // BoxAnimated: node 0 translates (0,0,0) -> (0,2.52,0) over t in [0,1.25]; its grandchild
    // node 2 rotates 180 deg about X over [1.25, 2.5] and holds its first key before.
    const Scene s = load("BoxAnimated/BoxAnimated.gltf");
    const dmat4 early = s.node_world_at(2, 0.625);
    EXPECT_NEAR(glm::distance(translation_of(early), dvec3(0.0, 1.26, 0.0)), 0.0, 1e-6);
    EXPECT_NEAR(glm::distance(dvec3(early[1]), dvec3(0.0, 1.0, 0.0)), 0.0, 1e-6);
    const dmat4 quarter = s.node_world_at(2, 1.25 + 1.25 / 4);
    EXPECT_NEAR(glm::distance(translation_of(quarter), dvec3(0.0, 2.52, 0.0)), 0.0, 1e-6);
    // A quarter of the way through a half turn about X: 45 deg (direction of turn is the
    // shortest-arc choice glm::slerp makes between keys 180 deg apart).
    EXPECT_NEAR(dvec3(quarter[0]).x, 1.0, 1e-6);
    EXPECT_NEAR(std::abs(dvec3(quarter[1]).y), std::cos(radians(45.0)), 1e-6);
    EXPECT_NEAR(std::abs(dvec3(quarter[1]).z), std::sin(radians(45.0)), 1e-6);
    const auto [t0, t1] = s.node_animation_span(2);
    EXPECT_DOUBLE_EQ(t0, 0.0);
    EXPECT_NEAR(t1, 3.708329916000366, 1e-9);
}

}  // namespace
}  // namespace orbitrace
