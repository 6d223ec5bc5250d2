// Renders whose right answer is known in closed form: furnaces, and a diffuse plane under a
// directional and a point light.
#include "integrator/bsdf.h"
#include "render_util.h"

#include <cmath>
#include <cstdio>

namespace orbitrace::test {

TEST(Furnace, LambertSphereIsOneInEveryPixel) {
    const Scene scene = load_quiet(source_path("scenes/furnace_sphere.gltf"));
    const Environment env = Environment::constant(vec3(1.0f));
    const Renderer r(scene, env);
    const RenderOutput out = r.render(scene_camera(scene, 32, 32), settings(32, 32, 256));
    int covered = 0;
    for (size_t i = 0; i < out.rgba.size(); ++i) {
        for (int c = 0; c < 3; ++c) ASSERT_NEAR(out.rgba[i][c], 1.0f, 0.02f) << "pixel " << i;
        covered += out.rgba[i].a > 0.99f;
    }
    EXPECT_GT(covered, 200);  // the sphere fills a good part of the frame
}

// Directional albedo E(mu_o) of the glTF BRDF by midpoint quadrature over the hemisphere.
float predicted_albedo(const GltfBsdf& bsdf, float mu) {
    const vec3 wo(std::sqrt(std::max(0.0f, 1.0f - mu * mu)), 0.0f, mu);
    const int n_t = 200, n_p = 100;
    double sum = 0.0;
    for (int i = 0; i < n_t; ++i) {
        const double ct = (i + 0.5) / n_t;  // uniform in cos(theta): d(omega) = d(cos) d(phi)
        const double st = std::sqrt(1.0 - ct * ct);
        for (int j = 0; j < n_p; ++j) {
            const double phi = kPiD * (j + 0.5) / n_p;  // symmetric in phi: integrate half, double
            const vec3 wi(float(st * std::cos(phi)), float(st * std::sin(phi)), float(ct));
            sum += double(bsdf.eval(wo, wi).x) * ct;
        }
    }
    return float(sum * (1.0 / n_t) * (2.0 * kPiD / n_p));
}

TEST(Furnace, GgxSphereLosesOnlyWhatTheModelPredicts) {
    const Scene scene = load_quiet(source_path("scenes/test/furnace_ggx_sphere.gltf"));
    const Environment env = Environment::constant(vec3(1.0f));
    const Renderer r(scene, env);
    RenderSettings st = settings(32, 32, 256);
    st.aovs = true;
    const FrameCamera cam = scene_camera(scene, 32, 32);
    const RenderOutput out = r.render(cam, st);
    const GltfBsdf bsdf(vec3(1.0f), 1.0f, 1.0f, 1.5f, 1.0f, vec3(1.0f));
    double rendered = 0.0, predicted = 0.0;
    int n = 0;
    for (size_t i = 0; i < out.rgba.size(); ++i) {
        if (out.rgba[i].a < 1.0f) continue;  // silhouette pixels mix sphere and background
        const vec3 view = glm::normalize(vec3(cam.pose.position) - out.position[i]);
        const float mu = std::clamp(glm::dot(out.normal[i], view), 0.0f, 1.0f);
        if (mu < 0.2f) continue;  // facets at grazing angles differ from the smooth sphere
        rendered += out.rgba[i].x;
        predicted += predicted_albedo(bsdf, mu);
        ++n;
    }
    ASSERT_GT(n, 150);
    rendered /= n;
    predicted /= n;
    EXPECT_LT(predicted, 0.99);  // single-scattering GGX does lose energy at roughness 1...
    EXPECT_NEAR(rendered, predicted, 0.01 * predicted) << "rendered " << rendered << " predicted " << predicted;
}

// A white rough dielectric (Lambert under GGX) in a white furnace: no pixel may exceed the
// environment, grazing rims included, where glTF's fresnel_mix reflected up to 1.7 times it.
// With the diffuse lobe coupled to the specular layer's albedo it reflects exactly 1.
TEST(Furnace, DielectricSphereNeverExceedsTheEnvironment) {
    const Scene scene = load_quiet(source_path("scenes/test/furnace_dielectric_sphere.gltf"));
    const Environment env = Environment::constant(vec3(1.0f));
    const Renderer r(scene, env);
    const RenderOutput out = r.render(scene_camera(scene, 32, 32), settings(32, 32, 256));
    double mean = 0.0, brightest = 0.0;
    for (const vec4& p : out.rgba) {
        mean += p.x;
        brightest = std::max({brightest, double(p.x), double(p.y), double(p.z)});
    }
    mean /= double(out.rgba.size());
    std::printf("mean %.4f, brightest pixel %.4f\n", mean, brightest);
    EXPECT_LE(brightest, 1.05);  // 256 spp of noise around 1
    EXPECT_NEAR(mean, 1.0, 0.005);
}

TEST(Furnace, BoxSumsBouncesExactlyForEveryMaxDepth) {
    const Scene scene = load_quiet(source_path("scenes/furnace_box.gltf"));
    const Environment env = Environment::constant(vec3(0.0f));
    const Renderer r(scene, env);
    for (int depth = 0; depth <= 8; ++depth) {
        RenderSettings st = settings(8, 8, 4096, depth);
        st.rr_depth = 1000;  // exact bounce counting needs every path to reach its depth
        const RenderOutput out = r.render(scene_camera(scene, 8, 8), st);
        double expected = 0.0;
        for (int k = 0; k <= depth + 1; ++k) expected += std::pow(0.5, k);
        for (size_t i = 0; i < out.rgba.size(); ++i)
            ASSERT_NEAR(out.rgba[i].x, expected, 0.005 * expected) << "max depth " << depth << " pixel " << i;
    }
}

TEST(Furnace, BoxWithRussianRouletteIsUnbiasedOnAverage) {
    const Scene scene = load_quiet(source_path("scenes/furnace_box.gltf"));
    const Environment env = Environment::constant(vec3(0.0f));
    const Renderer r(scene, env);
    const RenderOutput out = r.render(scene_camera(scene, 16, 16), settings(16, 16, 256, 8));
    double mean = 0.0;
    for (const vec4& p : out.rgba) mean += p.x;
    mean /= double(out.rgba.size());
    EXPECT_NEAR(mean, 1.998046875, 0.005);
}

TEST(Analytic, DiffusePlaneUnderDirectionalLight) {
    const Scene scene = load_quiet(source_path("scenes/test/plane_directional.gltf"));
    const Environment env = Environment::constant(vec3(0.0f));
    const Renderer r(scene, env);
    const RenderOutput out = r.render(scene_camera(scene, 24, 24), settings(24, 24, 16));
    const float expected = 0.5f * 3.0f / kPi;  // albedo * E / pi
    for (const vec4& p : out.rgba) ASSERT_NEAR(p.x, expected, 0.01f * expected);
}

TEST(Analytic, PointLightFollowsTheInverseSquareLaw) {
    const Scene scene = load_quiet(source_path("scenes/test/plane_point.gltf"));
    const Environment env = Environment::constant(vec3(0.0f));
    const Renderer r(scene, env);
    RenderSettings st = settings(24, 24, 16);
    st.aovs = true;
    const RenderOutput out = r.render(scene_camera(scene, 24, 24), st);
    for (size_t i = 0; i < out.rgba.size(); ++i) {
        // Bulb of 10 cd at (0,1,0): E = I cos / d^2 with cos = 1/d.
        const vec3 p = out.position[i];
        const float d2 = glm::length2(vec3(0.0f, 1.0f, 0.0f) - p);
        const float expected = 0.5f / kPi * 10.0f / (d2 * std::sqrt(d2));
        ASSERT_NEAR(out.rgba[i].x, expected, 0.01f * expected) << "at " << p.x << "," << p.z;
    }
}

}  // namespace orbitrace::test
