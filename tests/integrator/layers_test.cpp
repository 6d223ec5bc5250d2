// The extension lobes (integrator/layers.h: transmission thin-walled and into / out of a volume,
// clearcoat, sheen, and all of them at once), tested as bsdf_test.cpp tests the base: over the
// whole sphere of directions (transmission goes below the surface), the albedo by sample() never
// exceeds 1 (the loss is printed), agrees with eval() integrated independently, the sampled
// directions follow pdf() by a chi-square test and pdf() integrates to the sampled mass, and
// eval() is reciprocal (for refraction, in the form a BTDF without radiance's 1/eta^2 is).
#include "integrator/layers.h"

#include "integrator/chi2.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace orbitrace::test {
namespace {

vec3 view_at(float cos_o) { return {std::sqrt(std::max(0.0f, 1.0f - cos_o * cos_o)), 0.0f, cos_o}; }

struct Config {
    std::string name;
    float roughness = 0.5f;
    float metallic = 0.0f;
    LayerParams p;
};

LayeredBsdf make(const Config& c, vec3 base = vec3(1.0f)) {
    return LayeredBsdf(base, c.metallic, c.roughness, 1.5f, 1.0f, vec3(1.0f), c.p);
}

Config transmission(float roughness, bool thin, bool entering) {
    Config c;
    c.name = std::string(thin ? "thin" : entering ? "entering" : "leaving") + " transmission r=" + std::to_string(roughness);
    c.roughness = roughness;
    c.p.transmission = 1.0f;
    c.p.thin = thin;
    c.p.eta = thin || entering ? 1.5f : 1.0f / 1.5f;
    return c;
}
Config clearcoat(float roughness, float coat_roughness) {
    Config c;
    c.name = "clearcoat r=" + std::to_string(roughness) + " coat r=" + std::to_string(coat_roughness);
    c.roughness = roughness;
    c.p.clearcoat = 1.0f;
    c.p.clearcoat_roughness = coat_roughness;
    return c;
}
Config sheen(float roughness, float sheen_roughness) {
    Config c;
    c.name = "sheen r=" + std::to_string(roughness) + " sheen r=" + std::to_string(sheen_roughness);
    c.roughness = roughness;
    c.p.sheen_color = vec3(1.0f);
    c.p.sheen_roughness = sheen_roughness;
    return c;
}
Config everything(float roughness) {
    Config c = transmission(roughness, false, true);
    c.name = "coat + sheen + half transmission r=" + std::to_string(roughness);
    c.p.transmission = 0.5f;
    c.p.clearcoat = 0.7f;
    c.p.clearcoat_roughness = 0.3f;
    c.p.sheen_color = vec3(0.8f);
    c.p.sheen_roughness = 0.5f;
    c.metallic = 0.2f;
    return c;
}

struct Estimate {
    double mean = 0.0, sigma = 0.0;
};

Estimate albedo_by_sampling(const LayeredBsdf& b, const vec3& wo, int n, uint32_t seed, double* transmitted = nullptr) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    double sum = 0.0, sum2 = 0.0, below = 0.0;
    for (int i = 0; i < n; ++i) {
        const float u_lobe = u01(rng);
        const vec2 u(u01(rng), u01(rng));
        BsdfSample s;
        if (!b.sample(wo, u_lobe, u, sample_cosine_hemisphere(u), s)) continue;
        const double v = s.weight.y;
        sum += v;
        sum2 += v * v;
        if (s.wi.z < 0.0f) below += v;
    }
    if (transmitted) *transmitted = below / n;
    const double m = sum / n;
    return {m, std::sqrt(std::max(0.0, sum2 / n - m * m) / n)};
}

// eval() integrated over the sphere with uniform directions (nothing of sample()): rough lobes only.
Estimate albedo_by_evaluation(const LayeredBsdf& b, const vec3& wo, int n, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    double sum = 0.0, sum2 = 0.0;
    for (int i = 0; i < n; ++i) {
        const float z = 2.0f * u01(rng) - 1.0f, phi = 2.0f * kPi * u01(rng), r = std::sqrt(std::max(0.0f, 1.0f - z * z));
        const vec3 wi(r * std::cos(phi), r * std::sin(phi), z);
        const double v = double(b.eval(wo, wi).y) * std::abs(z) * 4.0 * kPiD;
        sum += v;
        sum2 += v * v;
    }
    const double m = sum / n;
    return {m, std::sqrt(std::max(0.0, sum2 / n - m * m) / n)};
}

std::vector<Config> furnace_configs() {
    std::vector<Config> out;
    for (float r : {0.05f, 0.2f, 0.5f, 1.0f}) {
        out.push_back(transmission(r, true, true));
        out.push_back(transmission(r, false, true));
        out.push_back(transmission(r, false, false));
        out.push_back(clearcoat(r, 0.05f));
        out.push_back(clearcoat(r, 0.6f));
        out.push_back(sheen(r, 0.1f));
        out.push_back(sheen(r, 0.6f));
        out.push_back(sheen(r, 1.0f));
        out.push_back(everything(r));
    }
    return out;
}

// White furnace: albedo (reflected + transmitted) by sample() <= 1 for every configuration and
// view; eval() integrated with uniform directions agrees where the lobe is rough enough for it.
TEST(Layers, WhiteFurnaceNeverCreatesEnergyAndSamplingAgreesWithEval) {
    constexpr int n = 1 << 16;
    const float views[] = {0.05f, 0.2f, 0.5f, 0.8f, 1.0f};
    uint32_t seed = 1;
    std::printf("albedo by sample() (transmitted part in brackets), columns cos theta_o:");
    for (float c : views) std::printf("%14.2f", c);
    std::printf("\n");
    for (const Config& c : furnace_configs()) {
        std::printf("%-45s", c.name.c_str());
        const LayeredBsdf b = make(c);
        for (float cos_o : views) {
            const vec3 wo = view_at(cos_o);
            double t = 0.0;
            const Estimate s = albedo_by_sampling(b, wo, n, seed++, &t);
            std::printf("  %5.3f [%5.3f]", s.mean, t);
            const std::string where = c.name + " cos_o " + std::to_string(cos_o);
            EXPECT_LE(s.mean, 1.0 + 5.0 * s.sigma + 3e-3) << where << ": energy created";
            EXPECT_GT(s.mean, 0.2) << where << ": implausibly dark";
            const bool rough = c.roughness >= 0.5f && c.p.clearcoat_roughness != 0.05f;
            if (rough) {
                const Estimate e = albedo_by_evaluation(b, wo, 1 << 18, seed++);
                EXPECT_NEAR(s.mean, e.mean, 5.0 * std::hypot(s.sigma, e.sigma) + 3e-3) << where << ": sample() and eval() disagree";
            }
        }
        std::printf("\n");
    }
}

// Coloured, partly metallic random layered materials: no channel above 1.
TEST(Layers, NoRandomLayeredMaterialReflectsOrTransmitsMoreThanItReceives) {
    constexpr int n = 1 << 13;
    std::mt19937 rng(17);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    for (int i = 0; i < 200; ++i) {
        Config c;
        c.roughness = 0.05f + 0.95f * u01(rng);
        c.metallic = i % 3 == 0 ? 0.0f : u01(rng);
        c.p.transmission = u01(rng);
        c.p.thin = i % 2 == 0;
        c.p.eta = c.p.thin ? 1.0f + 1.5f * u01(rng) : (i % 4 == 1 ? 1.5f : 1.0f / 1.5f);
        c.p.clearcoat = u01(rng);
        c.p.clearcoat_roughness = u01(rng);
        c.p.sheen_color = vec3(u01(rng), u01(rng), u01(rng));
        c.p.sheen_roughness = u01(rng);
        const vec3 base(u01(rng), u01(rng), u01(rng));
        const LayeredBsdf b = make(c, base);
        const vec3 wo = view_at(0.02f + 0.98f * u01(rng));
        std::mt19937 srng(500 + i);
        dvec3 sum(0.0), sum2(0.0);
        for (int k = 0; k < n; ++k) {
            const float u_lobe = u01(srng);
            const vec2 u(u01(srng), u01(srng));
            BsdfSample bs;
            if (!b.sample(wo, u_lobe, u, sample_cosine_hemisphere(u), bs)) continue;
            ASSERT_TRUE(all_finite(bs.weight)) << "case " << i;
            sum += dvec3(bs.weight);
            sum2 += dvec3(bs.weight) * dvec3(bs.weight);
        }
        for (int ch = 0; ch < 3; ++ch) {
            const double m = sum[ch] / n, sigma = std::sqrt(std::max(0.0, sum2[ch] / n - m * m) / n);
            EXPECT_LE(m, 1.0 + 5.0 * sigma + 3e-3) << "case " << i << " channel " << ch << ": roughness " << c.roughness
                << " metallic " << c.metallic << " transmission " << c.p.transmission << " thin " << c.p.thin << " eta "
                << c.p.eta << " clearcoat " << c.p.clearcoat << " coat roughness " << c.p.clearcoat_roughness
                << " sheen " << c.p.sheen_color[ch] << " sheen roughness " << c.p.sheen_roughness << " cos_o " << wo.z;
        }
    }
}

// Chi-square of sample()'s directions against pdf() over the sphere (64 cos theta bins from -1 to
// 1, 64 phi bins), as bsdf_test.cpp does for the hemisphere; sample() returns pdf() and eval() of
// what it draws, and pdf() integrates to the fraction of samples that succeed.
TEST(Layers, SampledDirectionsFollowPdfByChiSquare) {
    constexpr int n_cos = 64, n_phi = 64, sub = 10, n = 400000;
    std::vector<Config> configs = {transmission(0.3f, true, true),  transmission(0.3f, false, true),
                                   transmission(0.6f, false, false), transmission(0.5f, false, true),
                                   clearcoat(0.6f, 0.3f),            sheen(0.5f, 0.5f),
                                   sheen(0.3f, 1.0f),                everything(0.5f)};
    Config tilted = clearcoat(0.7f, 0.4f);
    tilted.name += " tilted coat normal";
    tilted.p.coat_normal = glm::normalize(vec3(0.3f, -0.2f, 1.0f));
    configs.push_back(tilted);
    const float views[] = {0.2f, 0.7f};
    const int tests = int(configs.size() * std::size(views));
    const double significance = 1.0 - std::pow(1.0 - 0.01, 1.0 / tests);
    uint32_t seed = 300;
    for (const Config& c : configs) {
        for (float cos_o : views) {
            const LayeredBsdf b = make(c);
            const vec3 wo = view_at(cos_o);
            const std::string where = c.name + " cos_o " + std::to_string(cos_o);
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
                ASSERT_NEAR(s.pdf, b.pdf(wo, s.wi), 1e-4f * s.pdf) << where;
                const vec3 w = b.eval(wo, s.wi) * std::abs(s.wi.z) / s.pdf;
                ASSERT_NEAR(s.weight.y, w.y, 1e-4f * w.y + 1e-6f) << where;
                const int ic = std::clamp(int((s.wi.z + 1.0f) * 0.5f * n_cos), 0, n_cos - 1);
                float phi = std::atan2(s.wi.y, s.wi.x);
                if (phi < 0.0f) phi += 2.0f * kPi;
                const int ip = std::min(int(phi / (2.0f * kPi) * n_phi), n_phi - 1);
                observed[ic * n_phi + ip] += 1.0;
            }
            double integral = 0.0;
            const double dc = 2.0 / (n_cos * sub), dp = 2.0 * kPiD / (n_phi * sub);
            for (int ic = 0; ic < n_cos; ++ic) {
                for (int ip = 0; ip < n_phi; ++ip) {
                    double sum = 0.0;
                    for (int a = 0; a < sub; ++a) {
                        const double z = -1.0 + (ic * sub + a + 0.5) * dc, st = std::sqrt(1.0 - z * z);
                        for (int k = 0; k < sub; ++k) {
                            const double phi = (ip * sub + k + 0.5) * dp;
                            sum += b.pdf(wo, vec3(float(st * std::cos(phi)), float(st * std::sin(phi)), float(z)));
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

// Reflection is reciprocal: f(wo, wi) = f(wi, wo) for coat, sheen and the dielectric's
// reflection. Refraction without radiance's 1/eta^2 obeys f(wo, wi; eta) = eta^2 f(wi, wo; 1/eta)
// (eta = n on wi's side / n on wo's): radiance's BTDF f / eta^2 is then the symmetric one.
TEST(Layers, EvalIsReciprocal) {
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    const auto direction = [&] {
        const vec2 u(u01(rng), u01(rng));
        const float z = std::max(u.x, 1e-2f), r = std::sqrt(1.0f - z * z), phi = 2.0f * kPi * u.y;
        return vec3(r * std::cos(phi), r * std::sin(phi), z);
    };
    int refractions = 0;
    for (int i = 0; i < 20000; ++i) {
        Config c;
        c.roughness = 0.1f + 0.9f * u01(rng);
        c.metallic = i % 3 == 0 ? 0.0f : u01(rng);
        c.p.transmission = u01(rng);
        c.p.thin = false;
        const float eta = 1.2f + u01(rng);
        c.p.eta = eta;
        c.p.clearcoat = u01(rng);
        c.p.clearcoat_roughness = u01(rng);
        c.p.sheen_color = vec3(u01(rng), u01(rng), u01(rng));
        c.p.sheen_roughness = u01(rng);
        const vec3 base(u01(rng), u01(rng), u01(rng));
        const vec3 wo = direction(), wi = direction();
        const LayeredBsdf b = make(c, base);
        const vec3 f = b.eval(wo, wi), g = b.eval(wi, wo);
        for (int ch = 0; ch < 3; ++ch)
            ASSERT_NEAR(f[ch], g[ch], 1e-4f * std::max(f[ch], g[ch]) + 1e-7f) << "reflection, case " << i << " channel " << ch;
        // Refraction: wi below, seen from the other side with the inverse eta.
        const vec3 wt(wi.x, wi.y, -wi.z);
        Config back = c;
        back.p.eta = 1.0f / eta;
        const LayeredBsdf bb = make(back, base);
        const vec3 t = b.eval(wo, wt);
        // Seen from below, the frame flips: wo below the interface becomes -wo's reflection.
        const vec3 u = bb.eval(vec3(wt.x, wt.y, -wt.z), vec3(wo.x, wo.y, -wo.z));
        if (max_component(t) > 1e-4f) ++refractions;
        for (int ch = 0; ch < 3; ++ch)
            ASSERT_NEAR(t[ch], eta * eta * u[ch], 2e-4f * std::max(t[ch], eta * eta * u[ch]) + 1e-5f)
                << "refraction, case " << i << " channel " << ch;
    }
    EXPECT_GT(refractions, 2000);
}

// KHR_materials_transmission defines a partly metallic transmitter as mix(dielectric, metal,
// metallic): the metal lobe (F0 = base colour) keeps its full weight, only the dielectric part
// transmits. IridescenceLamp's glass is that case (base white, metallic 0.5, roughness 0.05,
// transmission 1): lossless up to single-scatter GGX's small loss, half of it a white mirror.
// Blender 3.4's Principled BSDF (what its importer builds) weights its one specular lobe by
// 1 - (1 - metallic) T and also mixes F0 = mix(0.04, base, metallic): metallic twice, about 0.26
// reflected and 0.24 absorbed at normal incidence (docs/rendering.md, the IridescenceLamp note).
// What sample() reflects within 10 degrees of the mirror direction of wo.
double mirror_part(const LayeredBsdf& b, const vec3& wo, int n, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    const vec3 mirror(-wo.x, -wo.y, wo.z);
    const float cos_cone = std::cos(10.0f * kPi / 180.0f);
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
        const float u_lobe = u01(rng);
        const vec2 u(u01(rng), u01(rng));
        BsdfSample s;
        if (b.sample(wo, u_lobe, u, sample_cosine_hemisphere(u), s) && glm::dot(s.wi, mirror) > cos_cone) sum += s.weight.y;
    }
    return sum / n;
}

TEST(Layers, PartlyMetallicTransmissionIsTheExtensionsMixOfGlassAndMetal) {
    constexpr int n = 1 << 16;
    uint32_t seed = 900;
    for (const bool entering : {true, false}) {
        Config glass = transmission(0.05f, false, entering);
        Config metal;
        metal.roughness = 0.05f;
        metal.metallic = 1.0f;
        metal.p.eta = glass.p.eta;
        Config half = glass;
        half.metallic = 0.5f;
        for (float cos_o : {0.2f, 0.5f, 0.8f, 1.0f}) {
            const vec3 wo = view_at(cos_o);
            double t_glass = 0.0, t_metal = 0.0, t_half = 0.0;
            const Estimate g = albedo_by_sampling(make(glass), wo, n, seed++, &t_glass);
            const Estimate m = albedo_by_sampling(make(metal), wo, n, seed++, &t_metal);
            const Estimate h = albedo_by_sampling(make(half), wo, n, seed++, &t_half);
            const std::string where = std::string(entering ? "entering" : "leaving") + " cos_o " + std::to_string(cos_o);
            const double tol = 5.0 * std::hypot(h.sigma, 0.5 * std::hypot(g.sigma, m.sigma)) + 2e-3;
            EXPECT_NEAR(h.mean, 0.5 * (g.mean + m.mean), tol) << where << ": total is not the mix";
            // The split into reflected and transmitted is a choice per sample: binomial noise on top.
            const auto split_sigma = [](double t) { return std::sqrt(std::max(0.0, t * (1.0 - t)) / n); };
            const double split_tol = tol + 5.0 * std::hypot(split_sigma(t_half), 0.5 * split_sigma(t_glass));
            EXPECT_NEAR(t_half, 0.5 * t_glass, split_tol) << where << ": transmitted part is not half the glass's";
            EXPECT_DOUBLE_EQ(t_metal, 0.0) << where;
            // Reflected: half a white mirror and half the glass's Fresnel reflection, all of it
            // near the mirror direction (a diffuse lobe in its place would keep the energy, not this).
            const double r_half = mirror_part(make(half), wo, n, seed++);
            const double r_glass = mirror_part(make(glass), wo, n, seed++);
            const double r_metal = mirror_part(make(metal), wo, n, seed++);
            EXPECT_NEAR(h.mean - t_half, 0.5 * (g.mean - t_glass) + 0.5 * m.mean, split_tol) << where << ": reflected part";
            EXPECT_NEAR(r_half, 0.5 * (r_glass + r_metal), split_tol + 0.01) << where << ": reflected near the mirror direction";
            EXPECT_GT(r_half, 0.5) << where << ": the metal half is not a white mirror";
            // A white furnace keeps nearly all of it (Principled BSDF v1 would keep about 0.76).
            EXPECT_GT(h.mean, 0.97) << where << ": energy lost";
        }
    }
}

// The baked sheen albedo table (integrator/sheen_albedo_table.h) is the integration the renderer
// used to run at its first sheen shade, bit for bit: baking it changes no pixel. Regenerate it with
// tools/make_sheen_albedo_table.cpp when sheen::brdf changes.
TEST(Layers, SheenAlbedoTableIsTheIntegral) {
    const sheen::AlbedoTable integrated = sheen::integrate_albedo_table();
    for (int i = 0; i < sheen::kRoughnessNodes; ++i)
        for (int j = 0; j < sheen::kMuNodes; ++j) {
            uint32_t baked_bits, integrated_bits;
            std::memcpy(&baked_bits, &sheen_albedo::kTable[i][j], 4);
            std::memcpy(&integrated_bits, &integrated[i][j], 4);
            ASSERT_EQ(baked_bits, integrated_bits) << "node " << i << ", " << j << ": " << sheen_albedo::kTable[i][j]
                                                   << " baked, " << integrated[i][j] << " integrated";
        }
}

// The sheen lobe's albedo table is what sheen::brdf integrates to (by sampling here); albedo() <= 1.
TEST(Layers, SheenAlbedoTableMatchesTheLobe) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    std::printf("sheen albedo E(mu), rows sheen roughness\n");
    for (float r : {0.0f, 0.25f, 0.5f, 0.75f, 1.0f}) {
        std::printf("%5.2f", r);
        for (float mu : {0.05f, 0.2f, 0.5f, 0.8f, 1.0f}) {
            const vec3 wo = view_at(mu);
            double sum = 0.0;
            constexpr int n = 1 << 18;
            for (int i = 0; i < n; ++i) {
                const vec3 wi = sample_cosine_hemisphere(vec2(u01(rng), u01(rng)));
                sum += sheen::brdf(r, wo, wi) * kPi;  // f cos / (cos / pi)
            }
            const double e = sum / n;
            std::printf("  %.3f", sheen::raw_albedo(r, mu));
            EXPECT_NEAR(sheen::raw_albedo(r, mu), e, 0.01 + 0.05 * e) << "roughness " << r << " mu " << mu;
            EXPECT_LE(sheen::albedo(r, mu), 1.0f);
        }
        std::printf("\n");
    }
}

// The albedo AOV (the denoiser's divisor) is the directional albedo toward the view: what the
// BSDF reflects of a uniform white sky, per channel, by its own sampling. A dielectric's exactly
// (base (1 - E) + E: the coupled diffuse lobe integrates to base (1 - E(wo))), specular included,
// so a pure green paint's red channel is its specular layer's E, not 0 (ToyCar's paint, whose 0
// made the denoiser's bright dots: docs/denoising.md); the layers' within a few per cent (the
// coat's attenuation is taken at the view only). A metal's albedo is its colour.
template <class B>
vec3 reflected_by_sampling(const B& b, const vec3& wo, int n, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    dvec3 sum(0.0);
    for (int i = 0; i < n; ++i) {
        const float u_lobe = u01(rng);
        const vec2 u(u01(rng), u01(rng));
        BsdfSample s;
        if (b.sample(wo, u_lobe, u, sample_cosine_hemisphere(u), s) && s.wi.z > 0.0f) sum += dvec3(s.weight);
    }
    return vec3(sum / double(n));
}

TEST(AlbedoAov, IsTheDirectionalAlbedoTowardTheView) {
    constexpr int n = 1 << 16;
    uint32_t seed = 7;
    const vec3 green(0.0f, 0.6f, 0.05f);
    float worst = 0.0f, worst_layered = 0.0f;
    for (float roughness : {0.2f, 0.5f, 1.0f})
        for (float cos_o : {0.3f, 0.7f, 1.0f}) {
            const vec3 wo(std::sqrt(1.0f - cos_o * cos_o), 0.0f, cos_o);
            const std::string where = "roughness " + std::to_string(roughness) + " cos_o " + std::to_string(cos_o);
            const GltfBsdf paint(green, 0.0f, roughness, 1.5f, 1.0f, vec3(1.0f));
            const vec3 a = paint.albedo(wo), e = reflected_by_sampling(paint, wo, n, seed++);
            EXPECT_GT(e.r, 0.01f) << where;  // the specular layer's reflectance, which the AOV must have
            for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], e[c], 0.002f + 0.02f * e[c]) << where << " channel " << c;
            worst = std::max(worst, max_component(glm::abs(a - e)));
            EXPECT_EQ(GltfBsdf(green, 1.0f, roughness, 1.5f, 1.0f, vec3(1.0f)).albedo(wo), green) << where;

            LayerParams p;
            p.clearcoat = 1.0f;
            p.clearcoat_roughness = 0.1f;
            const LayeredBsdf coated(green, 0.0f, roughness, 1.5f, 1.0f, vec3(1.0f), p);
            p.clearcoat = 0.0f;
            p.sheen_color = vec3(0.9f, 0.2f, 0.1f);
            p.sheen_roughness = 0.6f;
            const LayeredBsdf sheen(green, 0.0f, roughness, 1.5f, 1.0f, vec3(1.0f), p);
            for (const LayeredBsdf* b : {&coated, &sheen}) {
                const vec3 la = b->albedo(wo), le = reflected_by_sampling(*b, wo, n, seed++);
                EXPECT_GT(la.r, a.r + 0.01f) << where << ": the coat's or sheen's reflectance is missing";
                for (int c = 0; c < 3; ++c) EXPECT_NEAR(la[c], le[c], 0.01f + 0.08f * le[c]) << where << " channel " << c;
                worst_layered = std::max(worst_layered, max_component(glm::abs(la - le) / (le + vec3(0.01f))));
            }
        }
    std::printf("albedo AOV against sample(): dielectric largest |difference| %.4f, layered largest relative %.3f\n", worst,
                worst_layered);
}

}  // namespace
}  // namespace orbitrace::test
