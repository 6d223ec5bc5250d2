// The Cornell box against Blender Cycles (4096 spp), determinism, and every third-party sample
// model rendering to something finite and visible.
#include "imageio/image.h"
#include "render_util.h"

#include <algorithm>
#include <cstring>
#include <filesystem>

namespace orbitrace::test {

namespace fs = std::filesystem;

TEST(CornellBox, MatchesTheCyclesReference) {
    const Image ref = read_image(source_path("bench/data/reference_cornell_128_4096spp.exr"));
    ASSERT_EQ(ref.width, 128);
    const Scene scene = load_quiet(source_path("scenes/cornell_box.gltf"));
    const Environment env = Environment::constant(vec3(0.0f));
    const Renderer r(scene, env);
    const RenderOutput out = r.render(scene_camera(scene, 128, 128), settings(128, 128, 64, 8));
    // Channel means within 2% (measured: within 0.2%).
    for (int c = 0; c < 3; ++c) {
        double a = 0.0, b = 0.0;
        for (int i = 0; i < 128 * 128; ++i) {
            a += out.rgba[i][c];
            b += ref.pixels[size_t(i) * ref.channels + c];
        }
        EXPECT_NEAR(a / b, 1.0, 0.02) << "channel " << c;
    }
    // No structure in the error: every 16x16 block (walls, blocks, shadows, light) agrees in
    // luminance within 6% (+0.002 absolute for the darkest blocks). At 64 spp the block noise
    // measured here is under 2%; a misplaced shadow or a wrong wall colour is 10% or more.
    int bad = 0;
    double worst = 0.0;
    for (int by = 0; by < 8; ++by)
        for (int bx = 0; bx < 8; ++bx) {
            double a = 0.0, b = 0.0;
            for (int y = by * 16; y < by * 16 + 16; ++y)
                for (int x = bx * 16; x < bx * 16 + 16; ++x) {
                    const size_t i = size_t(y) * 128 + x;
                    a += luminance(vec3(out.rgba[i]));
                    b += luminance(vec3(ref.at(x, y, 0), ref.at(x, y, 1), ref.at(x, y, 2)));
                }
            a /= 256.0;
            b /= 256.0;
            const double err = std::abs(a - b) / (b + 0.002 / 0.06);
            worst = std::max(worst, err);
            if (err > 0.06) {
                ++bad;
                ADD_FAILURE() << "block " << bx << "," << by << ": orbitrace " << a << ", Cycles " << b;
            }
        }
    RecordProperty("worst_block_error", std::to_string(worst));
    EXPECT_EQ(bad, 0);
}

TEST(Determinism, BitIdenticalForAnyThreadCount) {
    const Scene scene = load_quiet(source_path("scenes/blog_scene.gltf"));
    const Environment env = Environment::constant(vec3(0.1f, 0.2f, 0.3f));
    const Renderer r(scene, env);
    RenderSettings st = settings(48, 36, 8, 4);
    st.threads = 1;
    const RenderOutput one = r.render(scene_camera(scene, 48, 36), st);
    st.threads = 2;
    st.tile_size = 7;  // a different tiling must not change a pixel either
    const RenderOutput two = r.render(scene_camera(scene, 48, 36), st);
    ASSERT_EQ(one.rgba.size(), two.rgba.size());
    EXPECT_EQ(0, std::memcmp(one.rgba.data(), two.rgba.data(), one.rgba.size() * sizeof(vec4)));
    st.seed = 1;
    const RenderOutput other_seed = r.render(scene_camera(scene, 48, 36), st);
    EXPECT_NE(0, std::memcmp(one.rgba.data(), other_seed.rgba.data(), one.rgba.size() * sizeof(vec4)));
}

TEST(Samples, EveryThirdPartyModelLoadsAndRendersSomethingFinite) {
    int models = 0;
    std::vector<fs::path> files;
    for (const fs::path& root : {fs::path(ORBITRACE_TEST_MODELS_DIR), fs::path(source_path("tests/golden/models"))}) {
        ASSERT_TRUE(fs::is_directory(root)) << root;
        for (const auto& entry : fs::recursive_directory_iterator(root)) files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
    for (const fs::path& file : files) {
        const std::string ext = file.extension().string();
        if (ext != ".gltf" && ext != ".glb") continue;
        SCOPED_TRACE(file.string());
        ++models;
        const Scene scene = load_quiet(file.string());
        ASSERT_FALSE(scene.bounds.empty());
        // A framing camera from the front-right-above, with a grey sky so unlit models show.
        const Environment env = Environment::constant(vec3(0.5f));
        const Renderer r(scene, env);
        FrameCamera cam;
        cam.projection = {radians(40.0), 32, 24};
        const dvec3 c(scene.bounds.centre());
        const dvec3 eye = c + 2.5 * double(scene.bounds.radius()) * glm::normalize(dvec3(0.5, 0.35, 1.0));
        cam.pose = {eye, look_at(eye, c, dvec3(0.0, 1.0, 0.0))};
        const RenderOutput out = r.render(cam, settings(32, 24, 4, 3));
        double sum = 0.0, covered = 0.0;
        for (const vec4& p : out.rgba) {
            ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
            sum += p.x + p.y + p.z;
            covered += p.a;
        }
        EXPECT_GT(sum, 0.0);
        EXPECT_GT(covered, 1.0) << "the model is not in view";
    }
    EXPECT_GE(models, 12);
}

}  // namespace orbitrace::test
