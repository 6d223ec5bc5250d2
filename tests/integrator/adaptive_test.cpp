// Adaptive sampling (issue 17): deterministic for any thread count, fewer samples where the
// image is converged (a black sky), and lower error than uniform sampling at the same mean spp.
#include "integrator/render.h"
#include "integrator/render_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace orbitrace {
namespace {

using namespace test;

struct Blog {
    Scene scene = load_quiet(source_path("scenes/blog_scene.gltf"));  // under a black sky
    Environment env = Environment::constant(vec3(0.0f));
    Renderer renderer{scene, env};
    FrameCamera cam = scene_camera(scene, 64, 48);
};

Blog& blog() {
    static Blog* b = new Blog;
    return *b;
}

TEST(AdaptiveSampling, IsTheSameForAnyThreadCount) {
    RenderSettings st = settings(64, 48, 64);
    st.noise_threshold = 0.02;
    st.threads = 1;
    const RenderOutput a = blog().renderer.render(blog().cam, st);
    st.threads = 3;
    const RenderOutput b = blog().renderer.render(blog().cam, st);
    ASSERT_EQ(a.spp.size(), a.rgba.size());
    EXPECT_EQ(a.spp, b.spp);
    for (size_t i = 0; i < a.rgba.size(); ++i) ASSERT_EQ(a.rgba[i], b.rgba[i]) << i;
    EXPECT_EQ(a.stats.spp_mean, b.stats.spp_mean);
}

TEST(AdaptiveSampling, StopsEarlyOnTheBlackSkyAndBeatsUniformSamplingAtItsMeanSpp) {
    RenderSettings st = settings(64, 48, 128);
    st.noise_threshold = 0.01;
    const RenderOutput adaptive = blog().renderer.render(blog().cam, st);
    const auto [lo, hi] = std::minmax_element(adaptive.spp.begin(), adaptive.spp.end());
    EXPECT_EQ(*lo, 4.0f);  // min_spp = max(4, 128 / 64): the sky converges at once
    EXPECT_EQ(*hi, 128.0f);
    ASSERT_LT(adaptive.stats.spp_mean, 0.9 * 128.0);

    RenderSettings uniform = settings(64, 48, int(std::lround(adaptive.stats.spp_mean)));
    const RenderOutput same_budget = blog().renderer.render(blog().cam, uniform);
    RenderSettings ref_settings = settings(64, 48, 1024);
    ref_settings.seed = 99;  // independent noise
    const RenderOutput ref = blog().renderer.render(blog().cam, ref_settings);
    const double e_adaptive = rel_mse(rgb_of(adaptive), rgb_of(ref)), e_uniform = rel_mse(rgb_of(same_budget), rgb_of(ref));
    RecordProperty("relmse_adaptive", std::to_string(e_adaptive));
    RecordProperty("relmse_uniform", std::to_string(e_uniform));
    EXPECT_LT(e_adaptive, 0.9 * e_uniform) << "mean spp " << adaptive.stats.spp_mean;
}

TEST(AdaptiveSampling, ATimeLimitStopsAfterTheFirstPass) {
    RenderSettings st = settings(32, 24, 256);
    st.noise_threshold = 1e-6;  // every noisy pixel stays active
    st.min_spp = 8;
    st.time_limit_s = 1e-9;
    const RenderOutput out = blog().renderer.render(blog().cam, st);
    for (float s : out.spp) ASSERT_EQ(s, 8.0f);
    EXPECT_EQ(out.stats.spp_mean, 8.0);
}

TEST(AdaptiveSampling, OffByDefault) {
    const RenderOutput out = blog().renderer.render(blog().cam, settings(16, 12, 4));
    EXPECT_TRUE(out.spp.empty());
    EXPECT_EQ(out.stats.spp_mean, 4.0);
}

}  // namespace
}  // namespace orbitrace
