// The batched tracer (a pixel's samples in lock step, one Embree call per bounce for all their
// rays) gives each path exactly what the one-ray-at-a-time tracer gives it: every pixel of a
// render equals the mean of trace_sample over its samples. Checked on a scene without alpha
// (shadow rays batched), one with MASK and BLEND surfaces (stochastic opacity walks) and one
// with glass.
#include "render_util.h"

namespace orbitrace::test {
namespace {

void expect_batched_equals_single_rays(const Scene& scene, const FrameCamera& cam, int spp, int max_depth) {
    const Environment env = Environment::constant(vec3(0.3f, 0.35f, 0.4f));
    const Renderer r(scene, env);
    RenderSettings st = settings(cam.projection.width, cam.projection.height, spp, max_depth);
    st.threads = 1;
    const RenderOutput out = r.render(cam, st);
    int compared = 0, lit = 0;
    for (int y = 0; y < st.height; y += 3)
        for (int x = 0; x < st.width; x += 3) {
            dvec3 sum(0.0);
            for (int s = 0; s < spp; ++s) sum += dvec3(r.trace_sample(cam, st, x, y, s));
            const vec3 expected(sum / double(spp));
            const vec4 got = out.rgba[size_t(y) * st.width + x];
            for (int k = 0; k < 3; ++k)
                ASSERT_NEAR(got[k], expected[k], 1e-6f * std::max(1.0f, expected[k])) << "pixel " << x << "," << y;
            ++compared;
            lit += max_component(expected) > 0.0f;
        }
    EXPECT_GT(lit, compared / 2);
}

TEST(BatchedTracer, EqualsOneRayAtATimeOnTheCornellBox) {
    const Scene scene = load_quiet(source_path("scenes/cornell_box.gltf"));
    // 70 spp: one full group of 64 plus a partial one (and a partial camera packet).
    expect_batched_equals_single_rays(scene, scene_camera(scene, 18, 18), 70, 8);
}

// Both ways a group draws its bounce numbers in a scene with alpha: in one SIMD batch when no path
// of it passed through a BLEND surface at this bounce, else path by path (here about 5 batched
// bounces of groups to 1 per path, counted when the batch was added).
TEST(BatchedTracer, EqualsOneRayAtATimeWithAlphaSurfaces) {
    const Scene scene = load_quiet(model_path("AlphaBlendModeTest/AlphaBlendModeTest.gltf"));
    FrameCamera cam;
    const dvec3 c(scene.bounds.centre());
    const dvec3 eye = c + double(scene.bounds.radius()) * dvec3(0.0, 0.2, 1.6);
    cam.pose = {eye, look_at(eye, c, dvec3(0, 1, 0))};
    cam.projection = {radians(40.0), 24, 12};
    expect_batched_equals_single_rays(scene, cam, 20, 4);
}

// Transmission (rough and smooth glass, a volume), clearcoat-free layered materials: the paths
// that refract and the media they carry are the same in both tracers.
TEST(BatchedTracer, EqualsOneRayAtATimeThroughGlass) {
    const Scene scene = load_quiet(model_path("TransmissionRoughnessTest/TransmissionRoughnessTest.glb"));
    FrameCamera cam;
    cam.pose = {dvec3(1.54383, 1.08068, 3.18766), glm::normalize(dquat(0.962073, -0.147069, 0.227115, 0.0347183))};
    cam.projection = {radians(25.0), 24, 18};
    expect_batched_equals_single_rays(scene, cam, 20, 8);
}

}  // namespace
}  // namespace orbitrace::test
