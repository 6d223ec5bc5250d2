// The denoiser's features behind a sharp first bounce (FirstHit::feature_albedo, PathState::
// features_behind): a mirror tilted 45 degrees shows a red ceiling to the camera; with the
// half-buffers its pixels' feature albedo is the ceiling's red (times the mirror's reflectance,
// white here) and their feature normal the ceiling's, while the albedo and normal AOVs stay the
// mirror's own. A rough mirror (roughness 0.6, above kSharpRoughness) keeps its own features.
#include "render_util.h"
#include "scratch.h"

#include <cstdio>
#include <fstream>

namespace orbitrace::test {
namespace {

std::string write_mirror_scene(float mirror_roughness) {
    const std::filesystem::path dir = scratch_dir("denoise_features");
    std::string bin;
    auto put = [&](const void* p, size_t n) { bin.append(static_cast<const char*>(p), n); };
    // The mirror: the plane y = -z through the origin (normal (0, 1, 1) / sqrt 2, towards the
    // camera on +z and the ceiling above), 2 x 2.8; the ceiling: y = 3, normal -y, 20 x 20.
    const float mirror[12] = {-1, -1, 1, 1, -1, 1, 1, 1, -1, -1, 1, -1};
    const float ceiling[12] = {-10, 3, -10, 10, 3, -10, 10, 3, 10, -10, 3, 10};
    const float s = 0.70710678f;
    const float mirror_n[12] = {0, s, s, 0, s, s, 0, s, s, 0, s, s};
    const float ceiling_n[12] = {0, -1, 0, 0, -1, 0, 0, -1, 0, 0, -1, 0};
    const uint16_t mirror_idx[6] = {0, 1, 2, 0, 2, 3}, ceiling_idx[6] = {0, 1, 2, 0, 2, 3};  // both facing their normals
    put(mirror, sizeof mirror);        // 0
    put(ceiling, sizeof ceiling);      // 48
    put(mirror_n, sizeof mirror_n);    // 96
    put(ceiling_n, sizeof ceiling_n);  // 144
    put(mirror_idx, sizeof mirror_idx);    // 192
    put(ceiling_idx, sizeof ceiling_idx);  // 204
    std::ofstream(dir / "mirror.bin", std::ios::binary) << bin;
    const std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
      "nodes": [{"mesh": 0}, {"mesh": 1}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 2}, "indices": 4, "material": 0}]},
                 {"primitives": [{"attributes": {"POSITION": 1, "NORMAL": 3}, "indices": 5, "material": 1}]}],
      "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 1, "roughnessFactor": )" +
                             std::to_string(mirror_roughness) + R"(}},
                    {"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.1, 0.1, 1], "metallicFactor": 0, "roughnessFactor": 1}}],
      "buffers": [{"byteLength": )" + std::to_string(bin.size()) + R"(, "uri": "mirror.bin"}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 48},
                      {"buffer": 0, "byteOffset": 96, "byteLength": 48}, {"buffer": 0, "byteOffset": 144, "byteLength": 48},
                      {"buffer": 0, "byteOffset": 192, "byteLength": 12}, {"buffer": 0, "byteOffset": 204, "byteLength": 12}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, -1], "max": [1, 1, 1]},
                    {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-10, 3, -10], "max": [10, 3, 10]},
                    {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC3"},
                    {"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC3"},
                    {"bufferView": 4, "componentType": 5123, "count": 6, "type": "SCALAR"},
                    {"bufferView": 5, "componentType": 5123, "count": 6, "type": "SCALAR"}]})";
    const std::string file = (dir / ("mirror_" + std::to_string(int(mirror_roughness * 100)) + ".gltf")).string();
    std::ofstream(file) << json;
    return file;
}

struct MirrorPixels {
    int count = 0;
    vec3 albedo{0.0f}, normal{0.0f}, feature_albedo{0.0f}, feature_normal{0.0f};  // means over the mirror's pixels
};

MirrorPixels render_mirror(float roughness) {
    const Scene scene = load_quiet(write_mirror_scene(roughness));
    const Environment env = Environment::constant(vec3(0.2f));
    const Renderer r(scene, env);
    FrameCamera cam;
    const dvec3 eye(0, 0, 8);
    cam.pose = {eye, look_at(eye, dvec3(0.0), dvec3(0, 1, 0))};
    cam.projection = {2.0 * std::atan(0.5 / 8.0), 24, 24};  // the mirror's middle, x and y in [-0.5, 0.5]
    RenderSettings st = settings(24, 24, 8, 2);
    st.aovs = true;
    st.half_buffers = true;
    const RenderOutput out = r.render(cam, st);
    MirrorPixels m;
    EXPECT_EQ(out.feature_albedo.size(), out.rgba.size());
    for (size_t i = 0; i < out.rgba.size(); ++i) {
        if (out.rgba[i].a < 1.0f) continue;
        ++m.count;
        m.albedo += out.albedo[i];
        m.normal += out.normal[i];
        m.feature_albedo += out.feature_albedo[i];
        m.feature_normal += out.feature_normal[i];
    }
    const float k = 1.0f / float(std::max(1, m.count));
    m.albedo *= k, m.normal *= k, m.feature_albedo *= k, m.feature_normal *= k;
    std::printf("roughness %.1f, %d px: albedo (%.3f %.3f %.3f) normal (%.3f %.3f %.3f), features (%.3f %.3f %.3f) (%.3f %.3f %.3f)\n",
                roughness, m.count, m.albedo.x, m.albedo.y, m.albedo.z, m.normal.x, m.normal.y, m.normal.z, m.feature_albedo.x,
                m.feature_albedo.y, m.feature_albedo.z, m.feature_normal.x, m.feature_normal.y, m.feature_normal.z);
    return m;
}

TEST(DenoiseFeatures, BehindAMirrorTheyAreWhatItShows) {
    const MirrorPixels sharp = render_mirror(0.0f);
    ASSERT_EQ(sharp.count, 24 * 24);
    // The AOVs: the mirror's white and its normal.
    EXPECT_NEAR(sharp.albedo.x, 1.0f, 1e-3f);
    EXPECT_NEAR(sharp.albedo.y, 1.0f, 1e-3f);
    EXPECT_NEAR(sharp.normal.y, 0.7071f, 1e-3f);
    EXPECT_NEAR(sharp.normal.z, 0.7071f, 1e-3f);
    // The features: the ceiling's red (a white metal's Fresnel at 45 degrees is 1) and its normal.
    EXPECT_NEAR(sharp.feature_albedo.x, 0.8f, 0.02f);
    EXPECT_NEAR(sharp.feature_albedo.y, 0.1f, 0.02f);
    EXPECT_NEAR(sharp.feature_albedo.z, 0.1f, 0.02f);
    EXPECT_NEAR(sharp.feature_normal.y, -1.0f, 1e-3f);

    const MirrorPixels rough = render_mirror(0.6f);
    ASSERT_EQ(rough.count, 24 * 24);
    for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(rough.feature_albedo[c], rough.albedo[c]) << c;
        EXPECT_EQ(rough.feature_normal[c], rough.normal[c]) << c;
    }
}

}  // namespace
}  // namespace orbitrace::test
