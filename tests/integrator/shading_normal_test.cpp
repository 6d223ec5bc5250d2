// The shading-normal correction (integrator/shading_normal.h): on random configurations the
// corrected normal reflects the view above the real surface, and leaves valid normals alone;
// in a white furnace a glossy metal plane with a strongly tilted normal map has no black
// pixels (every path that left it upwards sees the white sky) and creates no energy.
#include "integrator/shading_normal.h"
#include "render_util.h"
#include "scratch.h"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>

namespace orbitrace::test {
namespace {

vec3 random_unit(std::mt19937& rng) {
    std::normal_distribution<float> g;
    return glm::normalize(vec3(g(rng), g(rng), g(rng)));
}

TEST(ShadingNormal, CorrectedNormalsReflectAboveTheSurfaceAndValidOnesAreKept) {
    std::mt19937 rng(7);
    const vec3 ng(0, 0, 1);
    int bent = 0, kept = 0;
    for (int i = 0; i < 20000; ++i) {
        vec3 wo = random_unit(rng), n = random_unit(rng);
        if (wo.z < 0.0f) wo.z = -wo.z;
        if (n.z < 0.0f) n.z = -n.z;
        if (wo.z < 1e-3f || glm::dot(n, wo) <= 0.0f) continue;
        const vec3 r = glm::reflect(-wo, n);
        const float threshold = std::min(0.9f * wo.z, 0.01f);
        const vec3 c = ensure_valid_reflection(ng, wo, n);
        ASSERT_NEAR(glm::length(c), 1.0f, 1e-5f);
        if (r.z >= threshold) {
            ASSERT_EQ(c, n);
            ++kept;
            continue;
        }
        ++bent;
        const vec3 rc = glm::reflect(-wo, c);
        ASSERT_GT(rc.z, 0.4f * threshold) << "wo " << wo.x << "," << wo.y << "," << wo.z << " n " << n.x << "," << n.y << "," << n.z;
        // Bent towards ng in the plane of ng and n, not past it.
        ASSERT_GE(c.z, n.z - 1e-5f);
        ASSERT_NEAR(glm::dot(glm::cross(ng, n), c), 0.0f, 1e-4f);
    }
    std::printf("%d normals bent, %d kept\n", bent, kept);
    EXPECT_GT(bent, 1000);
    EXPECT_GT(kept, 1000);
}

// A 4 x 4 m plane (y = 0, base colour white) whose normal map (2 x 2 texels, NEAREST, repeated
// 4 times) tilts the normal 60 degrees to +T, -T, +B and -B; `pbr` is its pbrMetallicRoughness.
std::string write_bumpy_plane(const std::string& name, const std::string& pbr) {
    const std::filesystem::path dir = scratch_dir("bumpy_plane_" + name);
    const float f[] = {-2, 0, 2, 2, 0, 2, 2, 0, -2, -2, 0, -2,  // POSITION
                       0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0,      // NORMAL
                       0, 4, 4, 4, 4, 0, 0, 0};                 // TEXCOORD_0
    const uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
    std::string bin(sizeof f + sizeof idx, '\0');
    std::memcpy(bin.data(), f, sizeof f);
    std::memcpy(bin.data() + sizeof f, idx, sizeof idx);
    std::ofstream(dir / "plane.bin", std::ios::binary) << bin;
    const std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3, "material": 0}]}],
      "materials": [{"pbrMetallicRoughness": )" + pbr + R"(, "normalTexture": {"index": 0}}],
      "textures": [{"source": 0, "sampler": 0}], "samplers": [{"magFilter": 9728}],
      "images": [{"uri": "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAIAAAACCAIAAAD91JpzAAAAFklEQVR4nGN417BfsGE/Q8O7/Q2C+wEyfgb7qvHYFQAAAABJRU5ErkJggg=="}],
      "buffers": [{"byteLength": )" + std::to_string(bin.size()) + R"(, "uri": "plane.bin"}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 48},
                      {"buffer": 0, "byteOffset": 96, "byteLength": 32}, {"buffer": 0, "byteOffset": 128, "byteLength": 12}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-2, 0, -2], "max": [2, 0, 2]},
                    {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
                    {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
                    {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}]})";
    std::ofstream(dir / "plane.gltf") << json;
    return (dir / "plane.gltf").string();
}

struct FurnaceResult {
    int covered = 0, black = 0;
    double mean = 0.0, darkest = 1.0, brightest = 0.0;
};

FurnaceResult white_furnace(const std::string& file) {
    const Scene scene = load_quiet(file);
    const Environment env = Environment::constant(vec3(1.0f));
    const Renderer r(scene, env);
    FrameCamera cam;
    const dvec3 eye(0.0, 1.0, 3.0);
    cam.pose = {eye, look_at(eye, dvec3(0.0, 0.0, 0.0), dvec3(0, 1, 0))};
    cam.projection = {radians(30.0), 48, 32};
    const RenderOutput out = r.render(cam, settings(48, 32, 64, 8));
    FurnaceResult f;
    for (const vec4& p : out.rgba) {
        if (p.a < 1.0f) continue;  // sky, and the plane's far edge
        ++f.covered;
        f.black += p.x < 0.1f;
        f.mean += p.x;
        f.brightest = std::max(f.brightest, double(max_component(vec3(p))));
        f.darkest = std::min(f.darkest, double(p.x));
    }
    f.mean /= std::max(f.covered, 1);
    std::printf("%d px, %.2f %% black (< 0.1), mean %.4f, darkest %.4f, brightest %.4f\n", f.covered,
                100.0 * f.black / std::max(f.covered, 1), f.mean, f.darkest, f.brightest);
    return f;
}

TEST(ShadingNormal, NormalMappedGlossyPlaneInAWhiteFurnaceHasNoBlackPixels) {
    // White metal, roughness 0.1. Before the correction 28.5 % of the plane was black (mean
    // 0.633); with the normal bent alone the texels tilted away from the view kept 0.72 (the
    // part of the lobe below the surface was lost); with the lobe folded too, nothing is lost
    // but GGX's own single-scattering loss.
    const FurnaceResult f = white_furnace(write_bumpy_plane("metal", R"({"metallicFactor": 1, "roughnessFactor": 0.1})"));
    ASSERT_GT(f.covered, 600);
    EXPECT_EQ(f.black, 0);
    EXPECT_LE(f.mean, 1.0);       // a white metal under a white sky reflects at most what falls on it
    EXPECT_LT(f.brightest, 1.05);  // (per-pixel noise of 64 samples)
    EXPECT_GT(f.darkest, 0.95);
    EXPECT_GT(f.mean, 0.99);
}

TEST(ShadingNormal, NormalMappedRougherMetalInAWhiteFurnaceCreatesNoEnergy) {
    // Roughness 0.4: GGX's single scattering keeps 0.87-0.97 of the light depending on the
    // angle, so the plane must stay below 1 and above that. (Metals only: glTF's dielectric,
    // Lambert and GGX mixed by the half-vector Fresnel, reflects more than it receives at
    // grazing views, up to 1.7 at roughness 0.1, whether or not it is normal-mapped.)
    const FurnaceResult f = white_furnace(write_bumpy_plane("rough", R"({"metallicFactor": 1, "roughnessFactor": 0.4})"));
    ASSERT_GT(f.covered, 600);
    EXPECT_EQ(f.black, 0);
    EXPECT_LE(f.mean, 1.0);
    EXPECT_GT(f.mean, 0.85);
    EXPECT_LT(f.brightest, 1.05);
}

}  // namespace
}  // namespace orbitrace::test
