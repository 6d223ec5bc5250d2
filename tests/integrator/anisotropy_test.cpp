// KHR_materials_anisotropy: the base's specular lobe as anisotropic GGX (integrator/ggx.h
// AnisoGgx, integrator/bsdf.h) in a white furnace (energy never created), reciprocal, sampled
// as pdf() says (chi-square over the hemisphere, as bsdf_test.cpp), the highlight stretched
// along the given direction, and the direction read from a generated glTF in its tangent frame.
#include "integrator/bsdf.h"
#include "integrator/surface.h"
#include "scene/gltf_loader.h"

#include "integrator/chi2.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <span>
#include <string>
#include <vector>

namespace orbitrace::test {
namespace {

vec3 view_at(float cos_o, float phi = 0.0f) {
    const float s = std::sqrt(std::max(0.0f, 1.0f - cos_o * cos_o));
    return {s * std::cos(phi), s * std::sin(phi), cos_o};
}

struct Config {
    float roughness, metallic, strength, angle;  // angle: the direction's, in the local frame
    vec3 base{1.0f};
};
GltfBsdf make(const Config& c) {
    return GltfBsdf(c.base, c.metallic, c.roughness, 1.5f, 1.0f, vec3(1.0f), {},
                    {c.strength, vec2(std::cos(c.angle), std::sin(c.angle))});
}

TEST(Anisotropy, WhiteFurnaceNeverCreatesEnergy) {
    constexpr int n = 1 << 16;
    uint32_t seed = 1;
    std::printf("albedo by sample(), columns cos theta_o 0.05 0.3 0.7 1.0 (view azimuth 0.6 rad)\n");
    for (float r : {0.05f, 0.3f, 0.7f})
        for (float m : {0.0f, 1.0f})
            for (float st : {0.5f, 1.0f}) {
                const Config c{r, m, st, 0.4f};
                const GltfBsdf b = make(c);
                std::printf("roughness %.2f metallic %.0f strength %.1f:", r, m, st);
                for (float cos_o : {0.05f, 0.3f, 0.7f, 1.0f}) {
                    const vec3 wo = view_at(cos_o, 0.6f);
                    std::mt19937 rng(seed++);
                    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
                    double sum = 0.0, sum2 = 0.0;
                    for (int i = 0; i < n; ++i) {
                        const float u_lobe = u01(rng);
                        const vec2 u(u01(rng), u01(rng));
                        BsdfSample s;
                        if (!b.sample(wo, u_lobe, u, sample_cosine_hemisphere(u), s)) continue;
                        ASSERT_TRUE(all_finite(s.weight));
                        sum += s.weight.y;
                        sum2 += double(s.weight.y) * s.weight.y;
                    }
                    const double mean = sum / n, sigma = std::sqrt(std::max(0.0, sum2 / n - mean * mean) / n);
                    std::printf("  %.3f", mean);
                    EXPECT_LE(mean, 1.0 + 5.0 * sigma + 3e-3) << "roughness " << r << " metallic " << m << " strength " << st
                                                              << " cos_o " << cos_o;
                    // The loss: the diffuse coupling's isotropic table bounds the stretched lobe
                    // from above; a smooth dielectric stretched fully (alpha 1 along) loses most
                    // at grazing views, where the table leaves the diffuse lobe little.
                    EXPECT_GT(mean, 0.25) << "implausibly dark";
                }
                std::printf("\n");
            }
}

TEST(Anisotropy, EvalIsReciprocal) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    const auto direction = [&] {
        const float z = std::max(u01(rng), 1e-2f), r = std::sqrt(1.0f - z * z), phi = 2.0f * kPi * u01(rng);
        return vec3(r * std::cos(phi), r * std::sin(phi), z);
    };
    for (int i = 0; i < 5000; ++i) {
        const Config c{0.05f + 0.95f * u01(rng), i % 3 == 0 ? 0.0f : u01(rng), u01(rng), 2.0f * kPi * u01(rng),
                       vec3(u01(rng), u01(rng), u01(rng))};
        const GltfBsdf b = make(c);
        const vec3 wo = direction(), wi = direction();
        const vec3 f = b.eval(wo, wi), g = b.eval(wi, wo);
        for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(f[ch], g[ch], 1e-4f * std::max(f[ch], g[ch]) + 1e-7f) << "case " << i;
    }
}

TEST(Anisotropy, SampledDirectionsFollowPdfByChiSquare) {
    constexpr int n_theta = 32, n_phi = 64, sub = 8, n = 300000;
    const std::vector<Config> cs = {{0.3f, 0.0f, 0.8f, 0.3f}, {0.5f, 1.0f, 1.0f, 1.2f}};
    const float views[] = {0.25f, 0.8f};
    const double significance = 1.0 - std::pow(1.0 - 0.01, 1.0 / (cs.size() * std::size(views)));
    uint32_t seed = 70;
    for (const Config& c : cs) {
        const GltfBsdf b = make(c);
        for (float cos_o : views) {
            const vec3 wo = view_at(cos_o, 0.5f);
            const HemisphereChiSquare h = hemisphere_chi_square(b, wo, seed++, n, n_theta, n_phi, sub);
            EXPECT_EQ(h.pdf_mismatches, 0) << "sampled pdf differs from pdf()";
            EXPECT_NEAR(h.pdf_integral, h.sampled_mass, 5e-3) << "pdf() does not integrate to the sampled mass";
            const ChiSquare& t = h.chi;
            ASSERT_EQ(t.impossible_bin, -1);
            EXPECT_GT(t.p, significance) << "roughness " << c.roughness << " cos_o " << cos_o << ": chi2 " << t.chi2 << " dof " << t.dof;
        }
    }
}

// The highlight of a normal view widens along the direction (alpha mix(a, 1, s^2) there) and
// keeps the material's profile across it (relative to its peak, which is lower: the same
// microfacets spread over a wider lobe); strength 0 is the isotropic BSDF bit for bit.
TEST(Anisotropy, TheLobeStretchesAlongTheDirection) {
    const float angle = 0.7f;
    const GltfBsdf b = make({0.2f, 1.0f, 0.9f, angle});
    const GltfBsdf iso(vec3(1.0f), 1.0f, 0.2f, 1.5f, 1.0f, vec3(1.0f));
    const vec3 wo(0.0f, 0.0f, 1.0f);
    // wi 30 degrees off the mirror direction, along and across the anisotropy direction.
    const vec3 along = view_at(std::cos(0.5f), angle), across = view_at(std::cos(0.5f), angle + 0.5f * kPi);
    EXPECT_GT(b.eval(wo, along).y, 10.0f * b.eval(wo, across).y);
    const float profile = b.eval(wo, across).y / b.eval(wo, wo).y, iso_profile = iso.eval(wo, across).y / iso.eval(wo, wo).y;
    EXPECT_NEAR(profile, iso_profile, 1e-3f * iso_profile);
    EXPECT_NEAR(b.eval(wo, wo).y / iso.eval(wo, wo).y, 0.04f / (0.04f + 0.96f * 0.81f), 1e-3f);  // peak: alpha / alpha_along
    const GltfBsdf none = make({0.2f, 1.0f, 0.0f, angle});
    EXPECT_EQ(none.eval(wo, along), iso.eval(wo, along));
    EXPECT_EQ(none.pdf(view_at(0.6f, 0.3f), along), iso.pdf(view_at(0.6f, 0.3f), along));
}

// A generated glTF: one triangle (0,0,0) (1,0,0) (0,1,0) with UVs (0,0) (1,0) (0,1) and no
// TANGENT: tangents are generated (their u direction is +X), and the direction is the tangent
// rotated by anisotropyRotation counter-clockwise towards the bitangent.
Scene triangle(float rotation) {
    const std::string json = R"({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_materials_anisotropy"],
      "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
      "materials": [{"pbrMetallicRoughness": {"metallicFactor": 1, "roughnessFactor": 0.3},
                     "extensions": {"KHR_materials_anisotropy": {"anisotropyStrength": 0.6, "anisotropyRotation": )" +
                             std::to_string(rotation) + R"(}}}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
      "buffers": [{"byteLength": 68, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAAAAIA/AAAAAAAAAAAAAIA/AAABAAIAAAA="}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24},
                      {"buffer": 0, "byteOffset": 60, "byteLength": 6}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                    {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"},
                    {"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}]})";
    LoadOptions opt;
    opt.warn = [](const std::string& w) { ADD_FAILURE() << w; };
    const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(json.data()), json.size());
    return load_gltf_memory(bytes, {}, "aniso.gltf", opt);
}

TEST(Anisotropy, TheDirectionIsReadInTheTangentFrame) {
    for (float rotation : {0.0f, 0.5f * kPi, 0.3f}) {
        const Scene scene = triangle(rotation);
        ASSERT_FALSE(scene.meshes[0].tangents.empty()) << "no tangents generated for the anisotropic material";
        const SurfaceHit s = make_surface_point(scene, 0, 0, 0.25f, 0.25f);
        const ShadingPoint sp = eval_material(scene, s);
        EXPECT_FLOAT_EQ(sp.anisotropy, 0.6f);
        const vec3 d = sp.anisotropy_direction;
        EXPECT_NEAR(std::abs(d.x), std::abs(std::cos(rotation)), 1e-4f) << rotation;
        EXPECT_NEAR(std::abs(d.y), std::abs(std::sin(rotation)), 1e-4f) << rotation;
        EXPECT_NEAR(d.z, 0.0f, 1e-5f);
        if (rotation == 0.0f) {
            EXPECT_GT(d.x, 0.99f);  // the tangent: increasing u
        }
    }
}

}  // namespace
}  // namespace orbitrace::test
