// RenderSettings::texture_mips (--texture-filter): bounce rays read MIP levels, camera rays and
// emission level 0. So a direct-light-only render is bit-identical with and without it, a
// render with bounces differs (the levels are read) but agrees in the mean, and it stays
// deterministic across thread counts and equal to the one-path tracer.
#include "render_util.h"

#include <cstring>

namespace orbitrace::test {
namespace {

struct FilterScene {
    Scene scene = load_quiet(model_path("NormalTangentTest/NormalTangentTest.gltf"));
    FrameCamera cam;
    Environment env = Environment::constant(vec3(0.8f));
    FilterScene() {
        const dvec3 c(scene.bounds.centre());
        const dvec3 eye = c + double(scene.bounds.radius()) * dvec3(0.3, 0.4, 1.6);
        cam.pose = {eye, look_at(eye, c, dvec3(0, 1, 0))};
        cam.projection = {radians(40.0), 24, 24};
    }
    RenderOutput render(bool mips, int max_depth, int threads = 1) const {
        RenderSettings st = settings(24, 24, 8, max_depth);
        st.texture_mips = mips;
        st.threads = threads;
        return Renderer(scene, env).render(cam, st);
    }
};

bool same_pixels(const RenderOutput& a, const RenderOutput& b) {
    return a.rgba.size() == b.rgba.size() && std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(vec4)) == 0;
}

dvec3 mean(const RenderOutput& o) {
    dvec3 m(0.0);
    for (const vec4& p : o.rgba) m += dvec3(vec3(p));
    return m / double(o.rgba.size());
}

TEST(TextureFilter, DirectLightOnlyIsUnchanged) {
    const FilterScene s;
    ASSERT_FALSE(s.scene.textures.empty());
    for (const Texture& t : s.scene.textures) ASSERT_TRUE(t.mips) << t.name;
    EXPECT_TRUE(same_pixels(s.render(true, 0), s.render(false, 0)));
}

TEST(TextureFilter, BouncesReadTheLevelsAndAgreeInTheMean) {
    const FilterScene s;
    const RenderOutput mip = s.render(true, 4), exact = s.render(false, 4);
    EXPECT_FALSE(same_pixels(mip, exact));  // the levels are read
    const dvec3 a = mean(mip), b = mean(exact);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], b[c], 0.01 * b[c]) << "channel " << c;
}

TEST(TextureFilter, DeterministicAndBatchedEqualsOnePath) {
    const FilterScene s;
    const RenderOutput one = s.render(true, 4, 1);
    EXPECT_TRUE(same_pixels(one, s.render(true, 4, 2)));
    RenderSettings st = settings(24, 24, 8, 4);
    st.threads = 1;
    const Renderer r(s.scene, s.env);
    for (int y = 0; y < 24; y += 5)
        for (int x = 0; x < 24; x += 5) {
            dvec3 sum(0.0);
            for (int k = 0; k < 8; ++k) sum += dvec3(r.trace_sample(s.cam, st, x, y, k));
            const vec3 expected(sum / 8.0);
            for (int c = 0; c < 3; ++c)
                ASSERT_NEAR(one.rgba[size_t(y) * 24 + size_t(x)][c], expected[c], 1e-6f * std::max(1.0f, expected[c]))
                    << "pixel " << x << "," << y;
        }
}

}  // namespace
}  // namespace orbitrace::test
