// The environment map's importance sampling is consistent: the density sample() reports is the
// density pdf() gives, and E[L/pdf] over its samples is the map's integral over the sphere.
// Also: non-finite samples are counted and dropped, never written.
#include "core/sampler.h"
#include "integrator/lights.h"
#include "render_util.h"

#include <random>

namespace orbitrace::test {

TEST(Environment, ImportanceSamplingIntegratesTheMap) {
    const int w = 16, h = 8;
    std::vector<float> px(size_t(w) * h * 3);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (float& v : px) v = u(rng) * u(rng) * 4.0f;
    px[(3 * w + 5) * 3 + 0] = 200.0f;  // a sun: most samples should go there
    const Environment env = Environment::equirect(w, h, 3, px);

    // The integral of the red channel over the sphere, texel by texel.
    double exact = 0.0;
    for (int y = 0; y < h; ++y) {
        const double solid = (2.0 * kPiD / w) * (std::cos(kPiD * y / h) - std::cos(kPiD * (y + 1) / h));
        for (int x = 0; x < w; ++x) exact += px[(size_t(y) * w + x) * 3] * solid;
    }
    double estimate = 0.0;
    const int n = 1 << 16;
    for (int i = 0; i < n; ++i) {
        Sampler s(0, 0, uint32_t(i), 0, 0);
        float a, b;
        s.next_2d(a, b);
        vec3 dir;
        float pdf = 0.0f;
        const vec3 l = env.sample(vec2(a, b), dir, pdf);
        ASSERT_GT(pdf, 0.0f);
        ASSERT_NEAR(glm::length(dir), 1.0f, 1e-5f);
        ASSERT_NEAR(env.pdf(dir) / pdf, 1.0f, 2e-3f) << "sample " << i;
        ASSERT_EQ(env.eval(dir), l);
        estimate += l.x / pdf;
    }
    estimate /= n;
    EXPECT_NEAR(estimate / exact, 1.0, 0.01) << "estimate " << estimate << " exact " << exact;
}

TEST(Environment, ConstantMapRendersLikeAConstantEnvironment) {
    const Scene scene = load_quiet(source_path("scenes/furnace_sphere.gltf"));
    const std::vector<float> ones(size_t(8) * 4 * 3, 1.0f);
    const Environment env = Environment::equirect(8, 4, 3, ones);
    const Renderer r(scene, env);
    const RenderOutput out = r.render(scene_camera(scene, 16, 16), settings(16, 16, 256));
    for (const vec4& p : out.rgba) ASSERT_NEAR(p.x, 1.0f, 0.03f);
}

TEST(NonFinite, SamplesAreCountedAndDropped) {
    Scene scene = load_quiet(source_path("scenes/test/plane_directional.gltf"));
    // A NaN albedo poisons the path throughput; the sky it then reaches makes the sample NaN.
    scene.materials.at(0).base_color = vec4(std::numeric_limits<float>::quiet_NaN());
    const Environment env = Environment::constant(vec3(1.0f));
    const Renderer r(scene, env);
    const RenderOutput out = r.render(scene_camera(scene, 8, 8), settings(8, 8, 4));
    EXPECT_EQ(out.stats.nonfinite_samples, 8u * 8u * 4u);
    EXPECT_EQ(out.stats.first_nonfinite_x, 0);
    EXPECT_EQ(out.stats.first_nonfinite_y, 0);
    for (const vec4& p : out.rgba) EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::isfinite(p.a));
}

}  // namespace orbitrace::test
