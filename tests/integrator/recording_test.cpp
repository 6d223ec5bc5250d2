// A render through the recording decorator (bench/'s ray log): the same image as without it,
// and the rays the render counts are exactly the rays it asked the accelerator.
#include "accel/recording_accelerator.h"
#include "render_util.h"

#include <cstring>

namespace orbitrace::test {
namespace {

// Shadow rays are occlusion queries; with alpha surfaces, queries that only opaque surfaces
// stop (occluded_opaque), then closest-hit walks over the alpha surfaces they cross.
void expect_recorded_equals_counted(const Scene& scene, const FrameCamera& cam, int spp, bool alpha) {
    const Environment env = Environment::constant(vec3(0.3f, 0.35f, 0.4f));
    const Renderer plain(scene, env);
    auto recorder = std::make_unique<RecordingAccelerator>(plain.accelerator());
    RecordingAccelerator& rec = *recorder;
    const Renderer recording(scene, env, std::move(recorder));
    RenderSettings st = settings(cam.projection.width, cam.projection.height, spp, 4);
    st.threads = 1;
    const RenderOutput a = plain.render(cam, st), b = recording.render(cam, st);
    ASSERT_EQ(a.rgba.size(), b.rgba.size());
    EXPECT_EQ(std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(vec4)), 0);
    const RayLog log = rec.take_log();
    EXPECT_EQ(log.camera.size(), b.stats.camera_rays);
    EXPECT_EQ(log.camera.size() + log.closest.size(), b.stats.closest_rays);
    EXPECT_EQ(log.shadow.size() + log.shadow_opaque.size(), b.stats.shadow_rays);
    EXPECT_GT(log.closest.size(), 0u);
    // Plain occlusion queries without alpha surfaces, occluded_opaque's with them (this alpha
    // scene has no light, so none at all).
    if (!alpha) {
        EXPECT_GT(log.shadow.size(), 0u);
    }
    EXPECT_EQ((alpha ? log.shadow : log.shadow_opaque).size(), 0u);
}

TEST(RecordingRender, CountsEqualRecordedRaysOnTheCornellBox) {
    const Scene scene = load_quiet(source_path("scenes/cornell_box.gltf"));
    expect_recorded_equals_counted(scene, scene_camera(scene, 16, 16), 6, false);
}

// With MASK and BLEND surfaces.
TEST(RecordingRender, CountsEqualRecordedRaysWithAlphaSurfaces) {
    const Scene scene = load_quiet(model_path("AlphaBlendModeTest/AlphaBlendModeTest.gltf"));
    FrameCamera cam;
    const dvec3 c(scene.bounds.centre());
    const dvec3 eye = c + double(scene.bounds.radius()) * dvec3(0.0, 0.2, 1.6);
    cam.pose = {eye, look_at(eye, c, dvec3(0, 1, 0))};
    cam.projection = {radians(40.0), 16, 8};
    expect_recorded_equals_counted(scene, cam, 4, true);
}

}  // namespace
}  // namespace orbitrace::test
