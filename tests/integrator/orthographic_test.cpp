// Orthographic glTF cameras (issue 15): parallel rays, so an object covers the same part of the
// frame at any distance, and depth is measured along the view direction.
#include "output/frame_output.h"
#include "integrator/render.h"
#include "integrator/render_util.h"
#include "scene/gltf_loader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <span>
#include <string>

namespace orbitrace {
namespace {

using namespace test;

// Two copies of the triangle (0,0,0) (1,0,0) (0,1,0), scaled by 0.5: one in the left half of the
// view at z = 0, one in the right half 5 m further away; the camera at z = 10 looks down -Z with
// xmag = ymag = 1 (a 2 m x 2 m view).
const std::string kScene = R"({
  "asset": {"version": "2.0"},
  "scene": 0,
  "scenes": [{"nodes": [0, 1, 2]}],
  "nodes": [
    {"mesh": 0, "translation": [-0.75, -0.25, 0], "scale": [0.5, 0.5, 0.5]},
    {"mesh": 0, "translation": [0.25, -0.25, -5], "scale": [0.5, 0.5, 0.5]},
    {"camera": 0, "translation": [0, 0, 10]}
  ],
  "cameras": [{"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.01, "zfar": 100}}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
  "buffers": [{"byteLength": 44, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA="}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
  ]
})";

Scene ortho_scene() {
    const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(kScene.data()), kScene.size());
    LoadOptions quiet;
    quiet.warn = [](const std::string&) {};
    return load_gltf_memory(bytes, {}, "ortho.gltf", quiet);
}

TEST(Orthographic, TheGltfCameraIsRead) {
    const Scene s = ortho_scene();
    ASSERT_EQ(s.cameras.size(), 1u);
    EXPECT_EQ(s.cameras[0].ortho_ymag, 1.0);
    EXPECT_EQ(s.cameras[0].aspect.value_or(0.0), 1.0);
}

TEST(Orthographic, CoverageDoesNotShrinkWithDistanceAndDepthIsAlongTheView) {
    const Scene scene = ortho_scene();
    const Environment black = Environment::constant(vec3(0.0f));  // the Renderer keeps a reference
    const Renderer renderer(scene, black);
    FrameCamera cam;
    cam.pose = scene.cameras[0].pose;
    cam.projection.width = 64;
    cam.projection.height = 64;
    cam.projection.ortho_ymag = scene.cameras[0].ortho_ymag;
    RenderSettings st = settings(64, 64, 64);
    st.aovs = true;
    const RenderOutput out = renderer.render(cam, st);
    double left = 0.0, right = 0.0;
    float near_depth = 0.0f, far_depth = 0.0f;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const size_t i = size_t(y) * 64 + x;
            (x < 32 ? left : right) += out.rgba[i].a;
            if (out.rgba[i].a == 1.0f) (x < 32 ? near_depth : far_depth) = out.depth[i];
        }
    // Each triangle is 0.125 m^2 of the 4 m^2 view: 1/32 of the frame, 128 of its 4096 pixels.
    EXPECT_NEAR(left, 128.0, 3.0);
    EXPECT_NEAR(right, 128.0, 3.0);  // a perspective camera would show the far one 0.44x as large
    EXPECT_FLOAT_EQ(near_depth, 10.0f);
    EXPECT_FLOAT_EQ(far_depth, 15.0f);
}

TEST(Orthographic, ProjectionAndTheExrNdcMatrixAgreeWithTheRays) {
    PinholeProjection p;
    p.width = 40;
    p.height = 20;
    p.ortho_ymag = 2.0;  // a 8 m x 4 m view
    const CameraPose pose{dvec3(1.0, 2.0, 10.0), dquat(1.0, 0.0, 0.0, 0.0)};
    const dvec3 o = p.origin_camera(30.0, 5.0);
    EXPECT_NEAR(o.x, 2.0, 1e-12);  // x_ndc = 0.5 of a 4 m half width
    EXPECT_NEAR(o.y, 1.0, 1e-12);
    EXPECT_EQ(p.direction_camera(30.0, 5.0), dvec3(0.0, 0.0, -1.0));
    for (double depth : {1.0, 7.0, 300.0}) {
        const dvec3 world = pose.position + o + dvec3(0.0, 0.0, -depth);
        const auto px = p.project(pose, world);
        ASSERT_TRUE(px);
        EXPECT_NEAR(px->x, 30.0, 1e-9);
        EXPECT_NEAR(px->y, 5.0, 1e-9);
        const glm::vec4 ndc = exr_world_to_ndc(pose, p) * glm::vec4(vec3(world), 1.0f);
        EXPECT_NEAR(ndc.x / ndc.w, 30.0 / 40.0, 1e-5);
        EXPECT_NEAR(ndc.y / ndc.w, 5.0 / 20.0, 1e-5);
    }
}

}  // namespace
}  // namespace orbitrace
