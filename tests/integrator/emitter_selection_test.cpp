// Emitter selection by power integrated over the emissive texture (issue 23): of two emissive
// quads with the same material, one over black texels and one over lit texels, only the lit one
// is ever chosen; the next-event estimate of the irradiance stays unbiased (it matches a
// quadrature of the lit quad) and its variance is below that of the previous rule, which chose
// the quads by area times the texture's mean over the whole image (half the samples wasted).
#include "integrator/lights.h"
#include "render_util.h"

#include <random>

namespace orbitrace::test {
namespace {

constexpr float kY = 1.0f;  // the quads' height; they face down at the point (0, 0, 0)

// Two unit quads at y = 1, x in [-1.2, -0.2] (u in [0, 0.25], black texels) and [0.2, 1.2]
// (u in [0.75, 1], white texels), one mesh, both with an emissive texture 16 x 2, clamped.
Scene two_quads() {
    Scene scene;
    Mesh mesh;
    auto quad = [&](float x0, float u0) {
        const uint32_t b = uint32_t(mesh.positions.size());
        for (int k = 0; k < 4; ++k) {
            const float dx = (k == 1 || k == 2) ? 1.0f : 0.0f, dz = k >= 2 ? 1.0f : 0.0f;
            mesh.positions.push_back(vec3(x0 + dx, kY, -0.5f + dz));
            mesh.normals.push_back(vec3(0.0f, -1.0f, 0.0f));
            mesh.uv0.push_back(vec2(u0 + 0.25f * dx, dz));
        }
        // Wound so the geometric normal points down (-Y), towards the shaded point.
        for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) mesh.indices.push_back(b + i);
        mesh.triangle_material.insert(mesh.triangle_material.end(), 2, 0u);
        mesh.triangle_primitive.insert(mesh.triangle_primitive.end(), 2, 0u);
    };
    quad(-1.2f, 0.0f);
    quad(0.2f, 0.75f);
    scene.meshes.push_back(mesh);
    scene.instances.push_back(Instance{});
    Texture t;
    t.width = 16;
    t.height = 2;
    t.wrap_s = t.wrap_t = WrapMode::clamp_to_edge;
    std::shared_ptr<uint8_t[]> px(new uint8_t[16 * 2 * 4]);
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 16; ++x)
            for (int c = 0; c < 4; ++c) px[size_t((y * 16 + x) * 4 + c)] = (x >= 8 || c == 3) ? 255 : 0;
    t.rgba8 = make_tiled_rgba8(px.get(), 16, 2);
    scene.textures.push_back(t);
    Material m;
    m.emissive = vec3(2.0f);
    m.emissive_texture.texture = 0;
    scene.materials.push_back(m);
    for (const vec3& p : mesh.positions) scene.bounds.extend(p);
    return scene;
}

// Irradiance at the origin (normal +Y) from the lit quad, radiance 2: a midpoint quadrature.
double lit_quad_irradiance() {
    const int n = 1024;
    double e = 0.0;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            const double x = 0.2 + (i + 0.5) / n, z = -0.5 + (j + 0.5) / n;
            const double r2 = x * x + kY * kY + z * z;
            e += 2.0 * (kY * kY / r2) / r2 / (double(n) * n);  // L cos_p cos_l / r^2 dA
        }
    return e;
}

TEST(EmitterSelection, TrianglesOverBlackTexelsAreNeverChosenAndTheEstimateStaysUnbiased) {
    const Scene scene = two_quads();
    const LightSampler lights(scene, nullptr);
    EXPECT_EQ(lights.emissive_triangle_count(), 2u);  // the two lit triangles only

    const int n = 1 << 16;
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    double sum = 0.0, sum2 = 0.0;
    int black = 0;
    for (int i = 0; i < n; ++i) {
        LightSample ls;
        double x = 0.0;
        if (lights.sample(vec3(0.0f), u(rng), vec2(u(rng), u(rng)), ls)) {
            if (ls.wi.x < 0.0f) ++black;
            x = double(ls.radiance.x) * std::max(0.0f, ls.wi.y) / double(ls.pdf);
        }
        sum += x;
        sum2 += x * x;
    }
    EXPECT_EQ(black, 0);
    const double mean = sum / n, var = sum2 / n - mean * mean;
    const double reference = lit_quad_irradiance();
    EXPECT_NEAR(mean, reference, 4.0 * std::sqrt(var / n)) << "reference " << reference;

    // The previous rule, reproduced here: each quad with probability 1/2 (equal areas, one
    // texture), a uniform point on it; the black quad's samples contribute nothing.
    double old_sum = 0.0, old_sum2 = 0.0;
    for (int i = 0; i < n; ++i) {
        double x = 0.0;
        if (u(rng) >= 0.5f) {
            const double px = 0.2 + u(rng), pz = -0.5 + u(rng);
            const double r2 = px * px + kY * kY + pz * pz;
            x = 2.0 * (kY * kY / r2) / r2 / 0.5;  // L cos_p cos_l / r^2 / (p_select / area)
        }
        old_sum += x;
        old_sum2 += x * x;
    }
    const double old_mean = old_sum / n, old_var = old_sum2 / n - old_mean * old_mean;
    EXPECT_NEAR(old_mean, reference, 4.0 * std::sqrt(old_var / n));
    EXPECT_LT(var, 0.6 * old_var) << "variance " << var << ", previous rule " << old_var;
}

// A quad whose footprint spans more texels than the direct sum takes (the tiled path): lit
// texels anywhere under it make it a candidate, an all-black texture under it does not.
TEST(EmitterSelection, LargeFootprintsUseTilesAndStayConservative) {
    Scene scene = two_quads();
    Texture big;
    big.width = big.height = 256;
    std::shared_ptr<uint8_t[]> px(new uint8_t[256 * 256 * 4]);
    for (size_t i = 0; i < 256 * 256 * 4; ++i) px[i] = (i % 4 == 3) ? 255 : 0;
    px[(size_t(200) * 256 + 250) * 4 + 1] = 255;  // one green texel, under the right quad only
    big.rgba8 = make_tiled_rgba8(px.get(), 256, 256);
    big.wrap_s = big.wrap_t = WrapMode::clamp_to_edge;
    scene.textures[0] = big;
    // Left quad u in [0, 0.25], right quad u in [0.75, 1]; both v in [0, 1]: 64 x 256 texels each.
    const LightSampler lights(scene, nullptr);
    // Both triangles of the right quad share its bounding box in UV, so both may read the lit
    // texel; the left quad's 65 x 256 texels (tiles 0-4 of 16 across) are black.
    EXPECT_EQ(lights.emissive_triangle_count(), 2u);
}

// A light sample on a textured emitter reads the emission at its UV from the emitter's own copy
// of the vertex UVs (issue 23: no surface reconstruction per light sample); the radiance is what
// eval_emission gives at make_surface_point of the same barycentrics, bit for bit, for either
// texture coordinate set and under a texture transform.
// With a texture of one colour (a bilinear mix of which is not always that colour exactly), the
// sample takes its emission without a texel load (Texture::sample_uniform), bit for bit the same.
TEST(EmitterSelection, LightSampleEmissionIsThePointsEmissionExactly) {
    for (int variant = 0; variant < 4; ++variant) {
        const bool uniform = variant >= 2;
        const uint8_t texcoord = uint8_t(variant % 2);
        Scene scene = two_quads();
        Texture grad;  // a gradient: every UV reads a different value; or one colour
        grad.width = grad.height = 16;
        std::shared_ptr<uint8_t[]> px(new uint8_t[16 * 16 * 4]);
        for (int y = 0; y < 16; ++y)
            for (int x = 0; x < 16; ++x) {
                uint8_t* p = px.get() + (y * 16 + x) * 4;
                if (uniform)
                    p[0] = 230, p[1] = 181, p[2] = 97, p[3] = 255;
                else
                    p[0] = uint8_t(16 * x + 7), p[1] = uint8_t(16 * y + 3), p[2] = uint8_t(255 - 9 * x - 5 * y), p[3] = 255;
            }
        grad.rgba8 = make_tiled_rgba8(px.get(), 16, 16);
        grad.srgb = true;
        scene.textures[0] = grad;
        Mesh& mesh = scene.meshes[0];
        for (const vec2& uv : mesh.uv0) mesh.uv1.push_back(vec2(0.9f - 0.7f * uv.y, 0.1f + 0.8f * uv.x));
        scene.materials[0].emissive_texture.texcoord = texcoord;
        scene.materials[0].emissive_texture.uv_transform =
            mat3(vec3(0.8f, 0.1f, 0.0f), vec3(-0.2f, 0.9f, 0.0f), vec3(0.05f, 0.02f, 1.0f));
        // One emitting triangle (the other three get a material that does not emit) so the test
        // knows which one a sample took.
        Material dark = scene.materials[0];
        dark.emissive = vec3(0.0f);
        scene.materials.push_back(dark);
        mesh.triangle_material = {0u, 1u, 1u, 1u};
        const Material& m = scene.materials[0];
        const LightSampler lights(scene, nullptr);
        ASSERT_EQ(lights.emissive_triangle_count(), 1u);
        std::mt19937 rng(5);
        std::uniform_real_distribution<float> u(0.0f, 1.0f);
        int checked = 0;
        for (int i = 0; i < 2000; ++i) {
            const vec2 uu(u(rng), u(rng));
            LightSample ls;
            if (!lights.sample(vec3(-0.7f, 0.0f, 0.0f), u(rng), uu, ls)) continue;
            const vec2 b = sample_triangle(uu);
            const vec3 expected = eval_emission(scene, m, make_surface_point(scene, 0, 0, b.x, b.y));
            ASSERT_EQ(ls.radiance, expected) << "texcoord " << int(texcoord) << ", u " << uu.x << " " << uu.y;
            ++checked;
        }
        EXPECT_GT(checked, 1000);
    }
}

}  // namespace
}  // namespace orbitrace::test
