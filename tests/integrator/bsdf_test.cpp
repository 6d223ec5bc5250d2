// The glTF BSDF on its own (integrator/bsdf.h), tested as pbrt-v4 and Mitsuba 3 test theirs:
// directional albedo by the BSDF's own sampling and by eval() alone must agree and never exceed 1
// (energy is never created; the loss is printed), the sampled directions follow pdf() by a
// chi-square test over (cos theta, phi) bins, and eval() is reciprocal.
#include "integrator/bsdf.h"

#include "integrator/chi2.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace orbitrace::test {
namespace bsdf_tests {  // named: the test files of a module are compiled in batches

struct Lobe {
    float metallic = 0.0f;
    float roughness = 0.5f;
    float specular = 1.0f;  // KHR_materials_specular factor
};

GltfBsdf make_white(const Lobe& l) { return GltfBsdf(vec3(1.0f), l.metallic, l.roughness, 1.5f, l.specular, vec3(1.0f)); }
vec3 view_at(float cos_o) { return {std::sqrt(std::max(0.0f, 1.0f - cos_o * cos_o)), 0.0f, cos_o}; }

struct Estimate {
    double mean = 0.0, sigma = 0.0;  // Monte Carlo mean and its standard error
};

template <class F>
Estimate mean_of(int n, F&& sample) {
    double sum = 0.0, sum2 = 0.0;
    for (int i = 0; i < n; ++i) {
        const double v = sample();
        sum += v;
        sum2 += v * v;
    }
    const double m = sum / n;
    return {m, std::sqrt(std::max(0.0, sum2 / n - m * m) / n)};
}

// E(wo) = integral of f cos over the hemisphere, as the integrator sees it: the mean of sample()'s
// weights (a failed sample, a direction below the horizon, counts as zero).
Estimate albedo_by_sampling(const GltfBsdf& b, const vec3& wo, int n, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    return mean_of(n, [&] {
        const float u_lobe = u01(rng);
        const vec2 u(u01(rng), u01(rng));
        BsdfSample s;
        if (!b.sample(wo, u_lobe, u, sample_cosine_hemisphere(u), s)) return 0.0;
        return double(s.weight.y);
    });
}

// The same integral from eval() alone, sharing no code with sample(): a defensive mixture of
// uniform hemisphere directions and half vectors drawn from D(h) cos(theta_h) (the classic, not
// the visible-normal, GGX sampling), so that rough and near-mirror lobes both converge.
Estimate albedo_by_evaluation(const GltfBsdf& b, const vec3& wo, int n, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    const double a2 = double(b.alpha()) * b.alpha();
    const auto pdf_ndf = [&](const vec3& wi) {  // density of wi = reflect(-wo, h), h ~ D cos
        const vec3 h = glm::normalize(wo + wi);
        const double c2 = double(h.z) * h.z, d = c2 * (a2 - 1.0) + 1.0;
        return a2 / (kPiD * d * d) * h.z / (4.0 * std::max(1e-12, double(glm::dot(wo, h))));
    };
    return mean_of(n, [&] {
        vec3 wi;
        if (u01(rng) < 0.5f) {
            const float z = u01(rng), phi = 2.0f * kPi * u01(rng), r = std::sqrt(std::max(0.0f, 1.0f - z * z));
            wi = vec3(r * std::cos(phi), r * std::sin(phi), z);
        } else {
            const double u = u01(rng), phi = 2.0 * kPiD * u01(rng);
            const double ch = std::sqrt((1.0 - u) / (1.0 + (a2 - 1.0) * u)), sh = std::sqrt(std::max(0.0, 1.0 - ch * ch));
            const vec3 h(float(sh * std::cos(phi)), float(sh * std::sin(phi)), float(ch));
            wi = glm::reflect(-wo, h);
        }
        if (wi.z <= 0.0f) return 0.0;
        const double pdf = 0.5 / (2.0 * kPiD) + 0.5 * pdf_ndf(wi);
        return double(b.eval(wo, wi).y) * wi.z / pdf;
    });
}

constexpr float kRoughness[] = {0.05f, 0.1f, 0.2f, 0.4f, 0.6f, 0.8f, 1.0f};
constexpr float kCosView[] = {0.05f, 0.1f, 0.2f, 0.5f, 0.8f, 1.0f};

// For every lobe of the grid (metal or dielectric, with or without the specular layer) and view
// angle: sampling and evaluation agree within their noise, and neither exceeds 1. The albedo
// table is printed; 1 - albedo is the energy the single-scattering model loses.
TEST(Bsdf, DirectionalAlbedoAgreesBetweenSamplingAndEvalAndNeverExceedsOne) {
    constexpr int n = 1 << 17;
    uint32_t seed = 1;
    for (float metallic : {0.0f, 1.0f}) {
        for (float specular : {1.0f, 0.0f}) {
            std::printf("white %s, specular %.0f: albedo by sample() (rows roughness, columns cos theta_o)\n      ",
                        metallic > 0.0f ? "metal" : "dielectric", specular);
            for (float c : kCosView) std::printf("%7.2f", c);
            std::printf("\n");
            for (float roughness : kRoughness) {
                std::printf("%5.2f ", roughness);
                for (float cos_o : kCosView) {
                    const Lobe lobe{metallic, roughness, specular};
                    const GltfBsdf b = make_white(lobe);
                    const vec3 wo = view_at(cos_o);
                    const Estimate s = albedo_by_sampling(b, wo, n, seed++);
                    const Estimate e = albedo_by_evaluation(b, wo, n, seed++);
                    std::printf("%7.3f", s.mean);
                    const std::string where = "metallic " + std::to_string(metallic) + " roughness " +
                                              std::to_string(roughness) + " specular " + std::to_string(specular) +
                                              " cos_o " + std::to_string(cos_o);
                    const double noise = 5.0 * std::hypot(s.sigma, e.sigma);
                    EXPECT_NEAR(s.mean, e.mean, noise + 2e-3) << where << ": sample() and eval() disagree";
                    EXPECT_LE(s.mean, 1.0 + 5.0 * s.sigma + 2e-3) << where << ": energy created (by sample())";
                    EXPECT_LE(e.mean, 1.0 + 5.0 * e.sigma + 2e-3) << where << ": energy created (by eval())";
                }
                std::printf("\n");
            }
        }
    }
}

// Energy is never created by any material, not only the white grid above: random base and
// specular colours (specularColor up to 4, so f0 reaches its clamp at 1), ior 1-3, any metallic,
// roughness and specular factor, each channel of the albedo by sample() at most 1.
TEST(Bsdf, NoMaterialReflectsMoreThanItReceives) {
    constexpr int n = 1 << 13;
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    for (int i = 0; i < 300; ++i) {
        const vec3 base(u01(rng), u01(rng), u01(rng)), spec_color = 4.0f * vec3(u01(rng), u01(rng), u01(rng));
        const float metallic = i % 4 == 0 ? 0.0f : u01(rng), roughness = 0.05f + 0.95f * u01(rng);
        const float ior = 1.0f + 2.0f * u01(rng), specular = i % 3 == 0 ? 1.0f : u01(rng), cos_o = 0.02f + 0.98f * u01(rng);
        const GltfBsdf b(base, metallic, roughness, ior, specular, spec_color);
        const vec3 wo = view_at(cos_o);
        std::mt19937 srng(1000 + i);
        dvec3 sum(0.0), sum2(0.0);
        for (int k = 0; k < n; ++k) {
            const float u_lobe = u01(srng);
            const vec2 u(u01(srng), u01(srng));
            BsdfSample bs;
            if (!b.sample(wo, u_lobe, u, sample_cosine_hemisphere(u), bs)) continue;
            sum += dvec3(bs.weight);
            sum2 += dvec3(bs.weight) * dvec3(bs.weight);
        }
        for (int c = 0; c < 3; ++c) {
            const double m = sum[c] / n, sigma = std::sqrt(std::max(0.0, sum2[c] / n - m * m) / n);
            EXPECT_LE(m, 1.0 + 5.0 * sigma + 3e-3)
                << "case " << i << " channel " << c << ": base " << base[c] << " metallic " << metallic << " roughness "
                << roughness << " ior " << ior << " specular " << specular << " specular colour " << spec_color[c]
                << " cos_o " << cos_o;
        }
    }
}

// Chi-square test of sample()'s directions against pdf() (pbrt-v4's ChiSquareTest, Mitsuba's
// chi2): a histogram over 32 x 64 bins of (cos theta, phi) against pdf() integrated over each
// bin, bins expecting fewer than 5 samples pooled. The integral of pdf() is the probability that
// a sample succeeds (the rest is visible normals reflecting below the horizon), and sample()
// returns the pdf() and eval() of the direction it draws.
TEST(Bsdf, SampledDirectionsFollowPdfByChiSquare) {
    constexpr int n_cos = 32, n_phi = 64, sub = 12, n = 400000;
    const Lobe lobes[] = {{0.0f, 0.25f, 1.0f}, {0.0f, 0.5f, 1.0f}, {0.0f, 1.0f, 1.0f},
                          {1.0f, 0.25f, 1.0f}, {1.0f, 0.5f, 1.0f}, {1.0f, 1.0f, 1.0f}, {0.5f, 0.4f, 0.5f}};
    const float views[] = {0.15f, 0.5f, 0.95f};
    const int tests = int(std::size(lobes) * std::size(views));
    const double significance = 1.0 - std::pow(1.0 - 0.01, 1.0 / tests);  // Sidak correction
    uint32_t seed = 100;
    for (const Lobe& lobe : lobes) {
        for (float cos_o : views) {
            const GltfBsdf b = make_white(lobe);
            const vec3 wo = view_at(cos_o);
            const std::string where = "metallic " + std::to_string(lobe.metallic) + " roughness " +
                                      std::to_string(lobe.roughness) + " cos_o " + std::to_string(cos_o);
            std::vector<double> observed(n_cos * n_phi, 0.0), expected(n_cos * n_phi, 0.0);
            std::mt19937 rng(seed++);
            std::uniform_real_distribution<float> u01(0.0f, 1.0f);
            int succeeded = 0;
            for (int i = 0; i < n; ++i) {
                const float u_lobe = u01(rng);
                const vec2 u(u01(rng), u01(rng));
                BsdfSample s;
                if (!b.sample(wo, u_lobe, u, sample_cosine_hemisphere(u), s)) continue;
                ++succeeded;
                ASSERT_GT(s.wi.z, 0.0f) << where;
                ASSERT_NEAR(s.pdf, b.pdf(wo, s.wi), 1e-4f * s.pdf) << where;
                const vec3 w = b.eval(wo, s.wi) * s.wi.z / s.pdf;
                ASSERT_NEAR(s.weight.y, w.y, 1e-4f * w.y + 1e-6f) << where;
                const int ic = std::min(int(s.wi.z * n_cos), n_cos - 1);
                float phi = std::atan2(s.wi.y, s.wi.x);
                if (phi < 0.0f) phi += 2.0f * kPi;
                const int ip = std::min(int(phi / (2.0f * kPi) * n_phi), n_phi - 1);
                observed[ic * n_phi + ip] += 1.0;
            }
            // Midpoint rule on a sub x sub grid per bin; d(omega) = d(cos theta) d(phi).
            double integral = 0.0;
            const double dc = 1.0 / (n_cos * sub), dp = 2.0 * kPiD / (n_phi * sub);
            for (int ic = 0; ic < n_cos; ++ic) {
                for (int ip = 0; ip < n_phi; ++ip) {
                    double sum = 0.0;
                    for (int a = 0; a < sub; ++a) {
                        const double c = (ic * sub + a + 0.5) * dc, st = std::sqrt(1.0 - c * c);
                        for (int k = 0; k < sub; ++k) {
                            const double phi = (ip * sub + k + 0.5) * dp;
                            sum += b.pdf(wo, vec3(float(st * std::cos(phi)), float(st * std::sin(phi)), float(c)));
                        }
                    }
                    expected[ic * n_phi + ip] = sum * dc * dp;
                    integral += sum * dc * dp;
                }
            }
            EXPECT_NEAR(integral, double(succeeded) / n, 5e-3) << where << ": pdf() does not integrate to the sampled mass";
            EXPECT_LE(integral, 1.0 + 5e-3) << where;
            std::vector<double> expected_counts(expected.size());
            for (size_t i = 0; i < expected.size(); ++i) expected_counts[i] = expected[i] * n;
            const test::ChiSquare t = test::chi_square(observed, expected_counts);
            ASSERT_EQ(t.impossible_bin, -1) << where << ": samples where pdf() is 0, bin " << t.impossible_bin;
            ASSERT_GT(t.dof, 50) << where;
            EXPECT_GT(t.p, significance) << where << ": chi2 " << t.chi2 << " with " << t.dof << " degrees of freedom";
        }
    }
}

// The albedo table (integrator/ggx_albedo_table.h) is what the GGX code in ggx.h integrates to,
// at nodes and between them: regenerate it with tools/make_ggx_albedo_table.cpp when ggx.h changes.
TEST(Bsdf, AlbedoTableMatchesTheGgxLobe) {
    constexpr int n = 128;
    for (float roughness : {0.0f, 0.1f, 0.25f, 0.5f, 0.77f, 1.0f}) {
        for (float mu : {0.01f, 0.05f, 0.2f, 0.5f, 0.9f, 1.0f}) {
            const Ggx ggx(ggx_alpha(roughness));
            const vec3 wo = view_at(mu);
            double a = 0.0, b = 0.0;
            for (int p = 0; p < n; ++p) {
                for (int q = 0; q < n; ++q) {
                    const vec3 h = ggx.sample_visible_normal(wo, vec2((p + 0.5f) / n, (q + 0.5f) / n));
                    const vec3 wi = glm::reflect(-wo, h);
                    if (wi.z <= 0.0f) continue;
                    const double w = ggx.g2(mu, wi.z) / ggx.g1(mu);
                    a += w;
                    b += w * schlick_weight(glm::dot(wo, h));
                }
            }
            const ggx_albedo::Entry e = ggx_albedo::at(ggx_albedo::row(roughness), mu);
            EXPECT_NEAR(e.a, a / (n * n), 3e-3) << "roughness " << roughness << " mu " << mu;
            EXPECT_NEAR(e.b, b / (n * n), 3e-3) << "roughness " << roughness << " mu " << mu;
        }
    }
}

// eval(wo, wi) == eval(wi, wo): the glTF model (Schlick on the half vector, height-correlated
// Smith) and its diffuse coupling are symmetric in the two directions.
TEST(Bsdf, EvalIsReciprocal) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    const auto direction = [&] {
        const vec2 u(u01(rng), u01(rng));
        const float z = std::max(u.x, 1e-3f), r = std::sqrt(1.0f - z * z), phi = 2.0f * kPi * u.y;
        return vec3(r * std::cos(phi), r * std::sin(phi), z);
    };
    for (int i = 0; i < 20000; ++i) {
        const vec3 base(u01(rng), u01(rng), u01(rng)), spec_color(u01(rng), u01(rng), u01(rng));
        const float metallic = i % 3 == 0 ? 0.0f : u01(rng), specular = i % 5 == 0 ? 1.0f : u01(rng);
        const GltfBsdf b(base, metallic, 0.05f + 0.95f * u01(rng), 1.0f + u01(rng), specular, spec_color);
        const vec3 wo = direction(), wi = direction();
        const vec3 f = b.eval(wo, wi), g = b.eval(wi, wo);
        for (int c = 0; c < 3; ++c)
            ASSERT_NEAR(f[c], g[c], 1e-4f * std::max(f[c], g[c]) + 1e-7f) << "case " << i << " channel " << c;
    }
}

// GltfBsdf keeps what it computes from wo.z for the last view it saw (GltfBsdf::View): one
// object asked about several views in turn answers as a fresh object does for each, bit for bit,
// and a metal's eval is the GGX lobe's formula without the kept terms.
TEST(Bsdf, KeptViewTermsChangeNoAnswer) {
    std::mt19937 rng(17);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    auto direction = [&] { return sample_cosine_hemisphere(vec2(u01(rng), u01(rng))); };
    for (const Lobe& l : {Lobe{0.0f, 0.3f, 1.0f}, Lobe{0.5f, 0.7f, 0.8f}, Lobe{1.0f, 0.2f, 1.0f}}) {
        const vec3 base(0.8f, 0.5f, 0.3f);
        auto make = [&] { return GltfBsdf(base, l.metallic, l.roughness, 1.5f, l.specular, vec3(1.0f)); };
        const GltfBsdf kept = make();
        const vec3 views[3] = {direction(), direction(), direction()};
        for (int i = 0; i < 60; ++i) {
            const vec3& wo = views[i % 3 == 2 ? 0 : i % 3];  // views 0, 1, 0, 0, 1, 0, ...
            const vec3 wi = direction();
            const float u_lobe = u01(rng);
            const vec2 u(u01(rng), u01(rng));
            const GltfBsdf fresh_eval = make(), fresh_pdf = make(), fresh_sample = make();
            EXPECT_EQ(kept.eval(wo, wi), fresh_eval.eval(wo, wi)) << i;
            EXPECT_EQ(kept.pdf(wo, wi), fresh_pdf.pdf(wo, wi)) << i;
            BsdfSample a, b;
            const bool ok_a = kept.sample(wo, u_lobe, u, sample_cosine_hemisphere(u), a);
            const bool ok_b = fresh_sample.sample(wo, u_lobe, u, sample_cosine_hemisphere(u), b);
            ASSERT_EQ(ok_a, ok_b) << i;
            if (ok_a) {
                EXPECT_EQ(a.wi, b.wi) << i;
                EXPECT_EQ(a.weight, b.weight) << i;
                EXPECT_EQ(a.pdf, b.pdf) << i;
            }
            if (l.metallic >= 1.0f) {
                const vec3 h = glm::normalize(wo + wi);
                const float s5 = schlick_weight(std::max(glm::dot(wo, h), 0.0f));
                const vec3 expected = (base + (vec3(1.0f) - base) * s5) * Ggx(ggx_alpha(l.roughness)).brdf(wo, wi, h);
                EXPECT_EQ(kept.eval(wo, wi), expected) << i;
            }
        }
    }
}

}  // namespace bsdf_tests
}  // namespace orbitrace::test
