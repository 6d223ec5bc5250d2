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

// The lat-long convention against a marked map: the texel at the image centre is world -Z, the
// top row +Y, u grows towards +X (a direction d reads u = 0.5 + atan2(d.x, -d.z) / 2 pi). With
// --env-rotate 90 the map turns counter-clockwise seen from above: its centre lands on world -X.
TEST(Environment, LatLongConventionAndRotationOnAMarkedMap) {
    const int w = 64, h = 32;
    std::vector<float> px(size_t(w) * h * 3, 0.01f);
    auto mark = [&](int x, int y, int channel) { px[(size_t(y) * w + x) * 3 + channel] = 100.0f; };
    mark(w / 2, h / 2, 0);      // red at the centre: -Z
    mark(3 * w / 4, h / 2, 1);  // green a quarter turn right: +X
    mark(w / 2, 0, 2);          // blue in the top row: +Y
    const Environment env = Environment::equirect(w, h, 3, px);
    const float e = 0.02f;  // inside the marked texel, off its edges
    EXPECT_EQ(env.eval(glm::normalize(vec3(e, -e, -1.0f))).r, 100.0f);
    EXPECT_EQ(env.eval(glm::normalize(vec3(1.0f, -e, e))).g, 100.0f);
    EXPECT_EQ(env.eval(glm::normalize(vec3(0.001f, 1.0f, -0.05f))).b, 100.0f);

    const Environment turned = env.rotated(float(radians(90.0)));
    EXPECT_EQ(turned.eval(glm::normalize(vec3(-1.0f, -e, -e))).r, 100.0f);  // the centre moved to -X
    EXPECT_EQ(turned.eval(glm::normalize(vec3(e, -e, -1.0f))).g, 100.0f);  // +X moved to -Z
    EXPECT_LT(turned.eval(glm::normalize(vec3(e, -e, -1.0f))).r, 1.0f);
    // Sampling follows the rotation: the red sun's samples come from -X, and sample() and pdf()
    // agree on the density.
    int from_minus_x = 0, red = 0;
    for (int i = 0; i < 4096; ++i) {
        Sampler sm(0, 0, uint32_t(i), 0, 0);
        vec3 d;
        float pdf = 0.0f;
        vec2 u;
        sm.next_2d(u.x, u.y);
        const vec3 L = turned.sample(u, d, pdf);
        if (pdf <= 0.0f) continue;
        EXPECT_NEAR(turned.pdf(d), pdf, 1e-3f * pdf);
        if (L.r == 100.0f) {
            ++red;
            from_minus_x += d.x < -0.99f;
        }
    }
    EXPECT_GT(red, 100);
    EXPECT_EQ(from_minus_x, red);
    // Strength scales radiance only.
    EXPECT_FLOAT_EQ(env.scaled(2.5f).eval(glm::normalize(vec3(e, -e, -1.0f))).r, 250.0f);
    EXPECT_TRUE(env.scaled(0.0f).is_black());
}

// --env studio: the formula documented in lights.h, and a white upward surface's irradiance.
TEST(Environment, StudioIsTheDocumentedFormula) {
    const Environment studio = Environment::studio();
    EXPECT_FALSE(studio.is_black());
    const vec3 up(0.0f, 1.0f, 0.0f), key = glm::normalize(vec3(-0.35f, 1.0f, 0.45f));
    EXPECT_GT(Environment::studio_radiance(key).r, 6.0f);                  // the key's peak
    EXPECT_NEAR(Environment::studio_radiance(vec3(1.0f, 0.0f, 0.0f) * 0.9999f + vec3(0, 0.01f, 0)).r, 0.5f * 0.35f, 0.01f);
    EXPECT_NEAR(Environment::studio_radiance(vec3(0.0f, -1.0f, 0.0f)).r, 0.18f, 1e-6f);  // ground bounce
    const vec3 c = Environment::studio_radiance(glm::normalize(vec3(0.3f, 0.2f, 0.5f)));
    EXPECT_EQ(c.r, c.g);  // neutral
    EXPECT_EQ(c.g, c.b);
    // The map is the formula, texel by texel (nearest lookup of the texel centre).
    for (const vec3& d : {up, key, glm::normalize(vec3(0.7f, 0.1f, -0.2f)), glm::normalize(vec3(-0.2f, -0.5f, 0.4f))})
        EXPECT_NEAR(studio.eval(d).r, Environment::studio_radiance(d).r, 0.08f * Environment::studio_radiance(d).r + 0.01f);
    // Irradiance on an upward white surface, E = integral of L cos over the upper hemisphere, by
    // importance sampling the map: about 1.2 pi (so such a surface reads about its albedo).
    double e = 0.0;
    const int n = 1 << 15;
    for (int i = 0; i < n; ++i) {
        Sampler sm(0, 0, uint32_t(i), 0, 0);
        vec3 d;
        float pdf = 0.0f;
        vec2 u;
        sm.next_2d(u.x, u.y);
        const vec3 L = studio.sample(u, d, pdf);
        if (pdf > 0.0f && d.y > 0.0f) e += L.r * d.y / pdf;
    }
    e /= n;
    EXPECT_GT(e, 1.0 * kPiD);
    EXPECT_LT(e, 1.4 * kPiD);
}

}  // namespace orbitrace::test
