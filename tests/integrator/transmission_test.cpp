// KHR_materials_transmission + _volume and KHR_materials_sheen through the whole renderer: light
// through a glass slab with Beer-Lambert absorption, a thin-walled pane, and a sheen sphere under a
// uniform sky. Before these lobes the slab was an opaque white box (the emitter behind it
// invisible, the pixels black) and the sheen sphere black.
#include "imageio/image.h"
#include "integrator/ggx_albedo.h"
#include "render_util.h"
#include "scratch.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

namespace orbitrace::test {
namespace {

using nlohmann::json;

// Khronos's BoxVertexColors cube ([0,1]^3, outward normals) without its colours, placed twice: a
// slab of `glass` in z [1, 1 + depth] and, behind it, an emitter of radiance 1 facing the camera.
Scene glass_slab_scene(const std::string& name, const json& glass, float depth, const json& emitter_translation = {-2.0, -2.0, -1.1},
                       const json& emitter_scale = {5.0, 5.0, 0.1}) {
    const std::filesystem::path dir = scratch_dir(name);
    std::filesystem::copy_file(model_path("BoxVertexColors/buffer.bin"), dir / "buffer.bin");
    json doc = json::parse(std::ifstream(model_path("BoxVertexColors/BoxVertexColors.gltf")));
    json mesh = doc["meshes"][0];
    mesh["primitives"][0]["attributes"].erase("COLOR_0");
    mesh["primitives"][0]["material"] = 0;
    json emitter_mesh = mesh;
    emitter_mesh["primitives"][0]["material"] = 1;
    doc["meshes"] = json::array({mesh, emitter_mesh});
    doc["materials"] = json::array({glass, {{"pbrMetallicRoughness", {{"baseColorFactor", {0, 0, 0, 1}}, {"metallicFactor", 0.0}}},
                                            {"emissiveFactor", {1, 1, 1}}}});
    doc["nodes"] = json::array({{{"mesh", 0}, {"translation", {-1.0, -1.0, 1.0}}, {"scale", {3.0, 3.0, depth}}},
                                {{"mesh", 1}, {"translation", emitter_translation}, {"scale", emitter_scale}}});
    doc["scenes"] = json::array({{{"nodes", {0, 1}}}});
    doc["scene"] = 0;
    doc["extensionsUsed"] = {"KHR_materials_transmission", "KHR_materials_volume"};
    std::ofstream(dir / "slab.gltf") << doc.dump();
    return load_quiet((dir / "slab.gltf").string());
}

json glass_material(bool volume, vec3 attenuation, float distance, float thickness) {
    json ext = {{"KHR_materials_transmission", {{"transmissionFactor", 1.0}}}};
    if (volume)
        ext["KHR_materials_volume"] = {{"thicknessFactor", thickness},
                                       {"attenuationColor", {attenuation.x, attenuation.y, attenuation.z}},
                                       {"attenuationDistance", distance}};
    return {{"pbrMetallicRoughness", {{"baseColorFactor", {1, 1, 1, 1}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.0}}},
            {"extensions", ext}};
}

// The mean colour of a small frame looking straight at the emitter through the slab.
vec3 through_slab(const Scene& scene) {
    const Environment env = Environment::constant(vec3(0.0f));
    const Renderer r(scene, env);
    FrameCamera cam;
    const dvec3 eye(0.5, 0.5, 6.0);
    cam.pose = {eye, look_at(eye, dvec3(0.5, 0.5, 0.0), dvec3(0, 1, 0))};
    cam.projection = {radians(4.0), 8, 8};
    const RenderOutput out = r.render(cam, settings(8, 8, 512));
    dvec3 sum(0.0);
    for (const vec4& p : out.rgba) sum += dvec3(vec3(p));
    return vec3(sum / double(out.rgba.size()));
}

// Light crosses two smooth interfaces (Fresnel F = 0.04 each at normal incidence, ior 1.5) and a
// depth equal to attenuationDistance, so each channel keeps attenuationColor of it:
// T = (1 - F)^2 c / (1 - F^2 c^2), the geometric series of the inter-reflections included.
TEST(Transmission, GlassSlabTransmitsWithBeerLambertAbsorption) {
    const vec3 c(0.5f, 0.25f, 0.8f);
    const float depth = 0.5f;
    const Scene scene = glass_slab_scene("glass_slab", glass_material(true, c, depth, 0.5f), depth);
    ASSERT_TRUE(scene.materials[0].layered);
    const vec3 got = through_slab(scene);
    const float f = 0.04f;
    for (int ch = 0; ch < 3; ++ch) {
        const float expected = (1.0f - f) * (1.0f - f) * c[ch] / (1.0f - f * f * c[ch] * c[ch]);
        EXPECT_NEAR(got[ch], expected, 0.01f) << "channel " << ch;
    }
}

// Twice as deep: each channel keeps c^2 (Beer-Lambert is exponential in the path length).
TEST(Transmission, AbsorptionGrowsExponentiallyWithDepth) {
    const vec3 c(0.5f, 0.25f, 0.8f);
    const Scene scene = glass_slab_scene("glass_slab_deep", glass_material(true, c, 0.5f, 1.0f), 1.0f);
    const vec3 got = through_slab(scene);
    const float f = 0.04f;
    for (int ch = 0; ch < 3; ++ch) {
        const float t = c[ch] * c[ch];
        EXPECT_NEAR(got[ch], (1.0f - f) * (1.0f - f) * t / (1.0f - f * f * t * t), 0.01f) << "channel " << ch;
    }
}

// An emitter inside the glass (z 1.2-1.3 in a slab z 1-2) is seen through one interface and
// 0.7 of glass: (1 - F) c^(0.7 / 0.5). Lights inside glass are reached by the path (and NEE from
// the glass surface towards its inside), not blocked.
TEST(Transmission, EmitterInsideGlassIsSeenThroughIt) {
    const vec3 c(0.5f, 0.25f, 0.8f);
    const Scene scene = glass_slab_scene("glass_inside", glass_material(true, c, 0.5f, 1.0f), 1.0f, {-1.0, -1.0, 1.2},
                                         {3.0, 3.0, 0.1});
    const vec3 got = through_slab(scene);
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(got[ch], 0.96f * std::pow(c[ch], 1.4f), 0.01f) << "channel " << ch;
}

// Without KHR_materials_volume the surface is thin-walled: no absorption inside (attenuation
// belongs to the volume extension), each wall passes 1 - F.
TEST(Transmission, ThinWalledSlabPassesLightStraightThrough) {
    const Scene scene = glass_slab_scene("glass_thin", glass_material(false, vec3(1.0f), 1.0f, 0.0f), 0.5f);
    const vec3 got = through_slab(scene);
    const float f = 0.04f;
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(got[ch], (1.0f - f) * (1.0f - f) / (1.0f - f * f), 0.01f) << "channel " << ch;
}

// A black sphere with a red sheen (roughness 0.5) under a white sky reflects red: the sheen
// lobe's albedo, about 0.1-0.5 depending on the view, where it was black.
TEST(Sheen, SheenSphereUnderAUniformSkyIsNotBlack) {
    const std::filesystem::path dir = scratch_dir("sheen_sphere");
    json doc = json::parse(std::ifstream(source_path("scenes/test/unlit_sphere.gltf")));
    doc["materials"] = json::array({{{"pbrMetallicRoughness", {{"baseColorFactor", {0, 0, 0, 1}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.6}}},
                                     {"extensions", {{"KHR_materials_sheen", {{"sheenColorFactor", {1.0, 0.0, 0.0}}, {"sheenRoughnessFactor", 0.5}}}}}}});
    doc["extensionsUsed"] = {"KHR_materials_sheen"};
    doc.erase("extensionsRequired");
    std::ofstream(dir / "sphere.gltf") << doc.dump();
    const Scene scene = load_quiet((dir / "sphere.gltf").string());
    const Environment env = Environment::constant(vec3(1.0f));
    const Renderer r(scene, env);
    const RenderOutput out = r.render(scene_camera(scene, 32, 32), settings(32, 32, 32));
    dvec3 sum(0.0);
    int covered = 0;
    for (const vec4& p : out.rgba) {
        if (p.a < 1.0f) continue;
        sum += dvec3(vec3(p));
        ++covered;
    }
    ASSERT_GT(covered, 200);
    const dvec3 mean = sum / double(covered);
    EXPECT_GT(mean.x, 0.15) << "sheen red";
    EXPECT_LT(mean.x, 1.0);
    EXPECT_GT(mean.x, 2.0 * mean.y) << "the sheen colour, not the base's specular grey";
}

// A black sphere that reflects nothing itself (KHR_materials_specular factor 0) under a smooth
// clearcoat, in a white sky: each pixel shows the coat's directional albedo at its view angle,
// E(mu) = 0.04 A(mu) + 0.96 B(mu) of the GGX albedo table (0.04 facing the camera, rising at
// the rim). It was black.
TEST(Clearcoat, CoatOverABlackBaseReflectsTheCoatAlbedo) {
    const std::filesystem::path dir = scratch_dir("clearcoat_sphere");
    json doc = json::parse(std::ifstream(source_path("scenes/test/unlit_sphere.gltf")));
    doc["materials"] = json::array({{{"pbrMetallicRoughness", {{"baseColorFactor", {0, 0, 0, 1}}, {"metallicFactor", 0.0}}},
                                     {"extensions", {{"KHR_materials_specular", {{"specularFactor", 0.0}}},
                                                     {"KHR_materials_clearcoat", {{"clearcoatFactor", 1.0}, {"clearcoatRoughnessFactor", 0.0}}}}}}});
    doc["extensionsUsed"] = {"KHR_materials_specular", "KHR_materials_clearcoat"};
    doc.erase("extensionsRequired");
    std::ofstream(dir / "sphere.gltf") << doc.dump();
    const Scene scene = load_quiet((dir / "sphere.gltf").string());
    const Environment env = Environment::constant(vec3(1.0f));
    const Renderer r(scene, env);
    const FrameCamera cam = scene_camera(scene, 32, 32);
    RenderSettings st = settings(32, 32, 256);
    st.aovs = true;
    const RenderOutput out = r.render(cam, st);
    const ggx_albedo::Row row = ggx_albedo::row(0.0f);
    // Per band of view angles (pixels are noisy: a sample sees the sky through the coat or nothing).
    double got[3]{}, expected[3]{};
    int count[3]{};
    for (size_t i = 0; i < out.rgba.size(); ++i) {
        if (out.rgba[i].a < 1.0f) continue;
        const float mu = glm::dot(out.normal[i], glm::normalize(vec3(cam.pose.position) - out.position[i]));
        // Towards the rim E(mu) curves fast, and a pixel's mean normal no longer gives its mean albedo.
        if (mu < 0.4f) continue;
        const ggx_albedo::Entry e = ggx_albedo::at(row, mu);
        const int band = std::min(int((mu - 0.4f) / 0.2f), 2);
        got[band] += out.rgba[i].y;
        expected[band] += 0.04f * e.a + 0.96f * e.b;
        ++count[band];
    }
    for (int b = 0; b < 3; ++b) {
        ASSERT_GT(count[b], 20) << "band " << b;
        const double g = got[b] / count[b], x = expected[b] / count[b];
        EXPECT_NEAR(g, x, 0.003 + 0.05 * x) << "cos theta_o in [" << 0.4 + 0.2 * b << ", " << 0.6 + 0.2 * b << ")";
    }
}

// Khronos's TransmissionRoughnessTest (rough glass over a tiled backdrop) side by side with
// Blender 3.4 Cycles (tests/data/cycles/, rendered by the peer script's principled mode, 256
// spp, uniform sky 1, from the pose of `--camera auto`): on the pixels the model covers, each
// channel's mean within 20 % and the 8 x 8 block colours correlated >= 0.95. Measured 0.95 and
// 0.996; before transmission the glass was opaque: means 1.23-1.34 times Cycles's, correlation 0.17.
TEST(Transmission, TransmissionRoughnessTestMatchesCycles) {
    const Scene scene = load_quiet(model_path("TransmissionRoughnessTest/TransmissionRoughnessTest.glb"));
    const Image ref = read_image(source_path("tests/data/cycles/TransmissionRoughnessTest_160x120_env1.exr"));
    ASSERT_EQ(ref.width, 160);
    ASSERT_EQ(ref.height, 120);
    ASSERT_GE(ref.channels, 3);
    const Environment env = Environment::constant(vec3(1.0f));
    const Renderer r(scene, env);
    FrameCamera cam;
    cam.pose = {dvec3(1.54383, 1.08068, 3.18766), glm::normalize(dquat(0.962073, -0.147069, 0.227115, 0.0347183))};
    cam.projection = {radians(40.0), 160, 120};
    const RenderOutput out = r.render(cam, settings(160, 120, 32));
    constexpr int B = 8;
    dvec3 mean_t(0.0), mean_r(0.0);
    int covered = 0;
    std::vector<double> bt, br;
    for (int by = 0; by + B <= 120; by += B)
        for (int bx = 0; bx + B <= 160; bx += B) {
            dvec3 st(0.0), sr(0.0);
            int n = 0;
            for (int y = by; y < by + B; ++y)
                for (int x = bx; x < bx + B; ++x) {
                    const vec4 t = out.rgba[size_t(y) * 160 + x];
                    if (t.a < 0.99f) continue;
                    const dvec3 rr(ref.at(x, y, 0), ref.at(x, y, 1), ref.at(x, y, 2));
                    st += dvec3(vec3(t));
                    sr += rr;
                    ++n;
                }
            mean_t += st;
            mean_r += sr;
            covered += n;
            if (2 * n < B * B) continue;
            for (int c = 0; c < 3; ++c) {
                bt.push_back(st[c] / n);
                br.push_back(sr[c] / n);
            }
        }
    ASSERT_GT(covered, 3000);
    ASSERT_GT(bt.size(), 3u * 40u);
    for (int c = 0; c < 3; ++c) {
        const double ratio = mean_t[c] / mean_r[c];
        EXPECT_GT(ratio, 0.8) << "channel " << c;
        EXPECT_LT(ratio, 1.2) << "channel " << c;
    }
    double mt = 0.0, mr = 0.0;
    for (size_t i = 0; i < bt.size(); ++i) {
        mt += bt[i];
        mr += br[i];
    }
    mt /= double(bt.size());
    mr /= double(br.size());
    double sxy = 0.0, sxx = 0.0, syy = 0.0;
    for (size_t i = 0; i < bt.size(); ++i) {
        sxy += (bt[i] - mt) * (br[i] - mr);
        sxx += (bt[i] - mt) * (bt[i] - mt);
        syy += (br[i] - mr) * (br[i] - mr);
    }
    EXPECT_GE(sxy / std::sqrt(sxx * syy), 0.95) << "block colour correlation with Cycles";
}

}  // namespace
}  // namespace orbitrace::test
