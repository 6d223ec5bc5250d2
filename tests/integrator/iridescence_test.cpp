// KHR_materials_iridescence (integrator/iridescence.h, its film on GltfBsdf's Fresnel): the
// film's reflectance against an independent evaluation of the thin-film (Airy) sum wavelength
// by wavelength, the hue a known thickness gives, and the BSDF with a film in a white furnace
// (energy never created), reciprocal, and sampled as pdf() says (chi-square, as bsdf_test.cpp).
#include "integrator/bsdf.h"
#include "integrator/iridescence.h"
#include "integrator/layers.h"

#include "integrator/chi2.h"

#include <gtest/gtest.h>

#include <complex>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

namespace orbitrace::test {
namespace iridescence_tests {  // named: the test files of a module are compiled in batches

vec3 view_at(float cos_o) { return {std::sqrt(std::max(0.0f, 1.0f - cos_o * cos_o)), 0.0f, cos_o}; }

// The CIE 1931 colour-matching functions by Wyman, Sloan and Shirley's multi-lobe Gaussian fit
// ("Simple Analytic Approximations to the CIE XYZ Color Matching Functions", JCGT 2013): fitted
// in wavelength, apart from the Fourier-space fit the extension uses.
double lobe(double lambda, double mu, double s1, double s2) {
    const double t = (lambda - mu) / (lambda < mu ? s1 : s2);
    return std::exp(-0.5 * t * t);
}
dvec3 cmf(double l) {
    return {1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7) - 0.065 * lobe(l, 501.1, 20.4, 26.2),
            0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1),
            1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8)};
}

// The film's reflectance at one wavelength, the whole Airy sum in closed form (not its first
// two harmonics): the amplitude r12 + T121 r23 e^{i delta} / (1 - r21 r23 e^{i delta}) with the
// extension's interface model (Schlick reflectances, phases 0 or pi), delta = 2 pi OPD / lambda.
double airy(double film_ior, double base_f0, double thickness, double cos1, double lambda) {
    const auto schlick = [](double f0, double c) { return f0 + (1.0 - f0) * std::pow(1.0 - c, 5.0); };
    const auto f0_of = [](double a, double b) { return ((a - b) / (a + b)) * ((a - b) / (a + b)); };
    const double cos2 = std::sqrt(1.0 - (1.0 - cos1 * cos1) / (film_ior * film_ior));
    const double R12 = schlick(f0_of(film_ior, 1.0), cos1);
    const double sqrt_f0 = std::sqrt(base_f0 + 1e-4);
    const double base_ior = (1.0 + sqrt_f0) / (1.0 - sqrt_f0);
    const double R23 = schlick(f0_of(base_ior, film_ior), cos2);
    const double phi12 = film_ior < 1.0 ? kPiD : 0.0, phi21 = kPiD - phi12, phi23 = base_ior < film_ior ? kPiD : 0.0;
    using C = std::complex<double>;
    const C a12 = std::polar(std::sqrt(R12), phi12), a21 = std::polar(std::sqrt(R12), phi21), a23 = std::polar(std::sqrt(R23), phi23);
    const C z = std::polar(1.0, 2.0 * kPiD * 2.0 * film_ior * thickness * cos2 / lambda);
    const C r = a12 + (1.0 - R12) * a23 * z / (1.0 - a21 * a23 * z);
    return std::norm(r);
}

// The reference colour: the spectrum's mean (over phase, the Airy sum's DC term) as it is, and
// its oscillating rest integrated against the colour-matching functions (360-830 nm, 0.25 nm
// steps), divided by the integral of y-bar, converted to Rec.709 -- the extension's
// definition, whose DC term is white-balanced.
dvec3 reference(double film_ior, double base_f0, double thickness, double cos1) {
    // The mean by the same closed form averaged over a full period of the phase.
    double mean = 0.0;
    constexpr int np = 4096;
    {
        const auto schlick = [](double f0, double c) { return f0 + (1.0 - f0) * std::pow(1.0 - c, 5.0); };
        const auto f0_of = [](double a, double b) { return ((a - b) / (a + b)) * ((a - b) / (a + b)); };
        const double cos2 = std::sqrt(1.0 - (1.0 - cos1 * cos1) / (film_ior * film_ior));
        const double sqrt_f0 = std::sqrt(base_f0 + 1e-4);
        const double base_ior = (1.0 + sqrt_f0) / (1.0 - sqrt_f0);
        const double R12 = schlick(f0_of(film_ior, 1.0), cos1), R23 = schlick(f0_of(base_ior, film_ior), cos2);
        const double phi21 = kPiD, phi23 = base_ior < film_ior ? kPiD : 0.0;
        using C = std::complex<double>;
        for (int k = 0; k < np; ++k) {
            const C z = std::polar(1.0, 2.0 * kPiD * (k + 0.5) / np);
            const C r = std::sqrt(R12) + (1.0 - R12) * std::polar(std::sqrt(R23), phi23) * z /
                                             (1.0 - std::polar(std::sqrt(R12), phi21) * std::polar(std::sqrt(R23), phi23) * z);
            mean += std::norm(r) / np;
        }
    }
    dvec3 xyz(0.0);
    double y_integral = 0.0;
    constexpr double step = 0.25;
    for (double l = 360.0; l <= 830.0; l += step) {
        const dvec3 w = cmf(l);
        xyz += (airy(film_ior, base_f0, thickness, cos1, l) - mean) * w * step;
        y_integral += w.y * step;
    }
    xyz /= y_integral;
    return dvec3(mean) + dvec3(3.2404542 * xyz.x - 1.5371385 * xyz.y - 0.4985314 * xyz.z,
                               -0.9692660 * xyz.x + 1.8760108 * xyz.y + 0.0415560 * xyz.z,
                               0.0556434 * xyz.x - 0.2040259 * xyz.y + 1.0572252 * xyz.z);
}

TEST(Iridescence, ColourMatchingFitIntegratesAsTheCieTable) {
    double y = 0.0;
    for (double l = 360.0; l <= 830.0; l += 0.25) y += cmf(l).y * 0.25;
    EXPECT_NEAR(y, 106.857, 1.0);  // the CIE 1931 y-bar integral, nm (the extension divides by 1.0685e-7 m)
}

// The extension's closed form (two harmonics, Gaussian fits in Fourier space) against the whole
// Airy sum integrated wavelength by wavelength, over thicknesses, film indices, bases and angles.
TEST(Iridescence, FresnelMatchesTheAirySumIntegratedOverWavelengths) {
    std::printf("thickness  film  base_f0  cos   orbitrace RGB            reference RGB\n");
    double worst = 0.0;
    for (double thickness : {100.0, 250.0, 400.0, 700.0, 1200.0}) {
        for (double film : {1.3, 1.8}) {
            for (double f0 : {0.04, 0.5}) {
                for (double c : {1.0, 0.7, 0.3}) {
                    const vec3 f = thin_film::fresnel(float(film), vec3(float(f0)), float(thickness), float(c));
                    const dvec3 r = reference(film, f0, thickness, c);
                    std::printf("%9.0f  %4.1f  %7.2f  %4.1f  %6.3f %6.3f %6.3f    %6.3f %6.3f %6.3f\n", thickness, film, f0, c,
                                f.x, f.y, f.z, r.x, r.y, r.z);
                    for (int ch = 0; ch < 3; ++ch) {
                        const double e = std::abs(double(f[ch]) - std::clamp(r[ch], 0.0, 1.0));
                        worst = std::max(worst, e);
                        // The extension keeps two harmonics of the Airy sum: for a strongly
                        // reflecting base (f0 0.5, r12 r23 large) the third is up to ~0.05.
                        EXPECT_LT(e, f0 < 0.1 ? 0.015 : 0.06) << "thickness " << thickness << " film " << film << " f0 " << f0 << " cos " << c
                                           << " channel " << ch;
                    }
                }
            }
        }
    }
    std::printf("largest difference %.4f\n", worst);
}

// A quarter-wave film of a lower index than the base is an anti-reflection coating for the
// wavelength 4 n d, at normal incidence: n = 1.3, d = 87 nm cancels blue (452 nm), d = 130 nm
// cancels red (676 nm); both reflect less than the bare base's 0.04 in every channel, least in
// the cancelled one. Seen obliquely the optical path shortens (2 n d cos theta_2): the cancelled
// wavelength moves towards blue, so the red film's red comes back relative to its blue.
TEST(Iridescence, QuarterWaveFilmsGiveTheirHue) {
    const vec3 blue_cut = thin_film::fresnel(1.3f, vec3(0.04f), 87.0f, 1.0f);
    const vec3 red_cut = thin_film::fresnel(1.3f, vec3(0.04f), 130.0f, 1.0f);
    std::printf("87 nm: %.4f %.4f %.4f   130 nm: %.4f %.4f %.4f\n", blue_cut.x, blue_cut.y, blue_cut.z, red_cut.x, red_cut.y,
                red_cut.z);
    EXPECT_LT(max_component(blue_cut), 0.02f);
    EXPECT_LT(max_component(red_cut), 0.03f);
    EXPECT_LT(blue_cut.b, blue_cut.g);
    EXPECT_LT(blue_cut.g, blue_cut.r);
    EXPECT_LT(red_cut.r, red_cut.g);
    EXPECT_LT(red_cut.g, red_cut.b);
    EXPECT_LT(red_cut.r, 0.002f);
    const vec3 oblique = thin_film::fresnel(1.3f, vec3(0.04f), 130.0f, 0.5f);
    EXPECT_GT(oblique.r / oblique.b, red_cut.r / red_cut.b + 0.5f);
    // A film of the base's own index is no film: the plain interface (F0 of 1.5 against air,
    // 0.04), up to the extension's clamp of R12 R23 to at least 1e-5 (a ripple of < 0.01).
    const vec3 matched = thin_film::fresnel(1.5f, vec3(0.04f), 300.0f, 1.0f);
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(matched[ch], 0.04f, 1e-2f) << ch;
}

struct Config {
    float roughness, metallic;
    Iridescence film;
    vec3 base{1.0f};
    float specular = 1.0f;
};
GltfBsdf make(const Config& c) { return GltfBsdf(c.base, c.metallic, c.roughness, 1.5f, c.specular, vec3(1.0f), c.film); }

std::vector<Config> configs() {
    std::vector<Config> out;
    for (float r : {0.05f, 0.3f, 0.7f})
        for (float m : {0.0f, 0.5f, 1.0f})
            for (float t : {120.0f, 400.0f, 900.0f}) out.push_back({r, m, {1.0f, 1.3f, t}});
    out.push_back({0.4f, 0.0f, {1.0f, 2.0f, 300.0f}});
    out.push_back({0.4f, 0.0f, {0.5f, 1.8f, 500.0f}, vec3(0.8f, 0.3f, 0.1f), 0.6f});
    return out;
}

// The bound the diffuse coupling uses lies above the film's Fresnel at every angle, not only
// at the 32 it was found at: that is what keeps the furnace <= 1. Below cos 0.03 (half vectors
// at grazing, where both curves go to 1 and which carry almost no energy) within 1e-3.
TEST(Iridescence, SchlickBoundLiesAboveTheFilmAtEveryAngle) {
    for (float film : {1.2f, 1.3f, 1.8f, 2.3f}) {
        for (float t : {50.0f, 150.0f, 400.0f, 800.0f, 1200.0f}) {
            for (float f0 : {0.02f, 0.04f, 0.1f}) {
                vec3 bound(f0);
                for (int k = 0; k < 32; ++k) {
                    const float c = 1.0f - 0.97f * float(k) / 31.0f, s5 = schlick_weight(c);
                    bound = glm::max(bound, (thin_film::fresnel(film, vec3(f0), t, c) - vec3(s5)) / (1.0f - s5));
                }
                bound = glm::min(bound + vec3(0.01f), vec3(1.0f));
                for (int k = 0; k <= 2000; ++k) {
                    const float c = float(k) / 2000.0f, s5 = schlick_weight(c);
                    const vec3 f = thin_film::fresnel(film, vec3(f0), t, c);
                    for (int ch = 0; ch < 3; ++ch)
                        ASSERT_LE(f[ch], bound[ch] + (1.0f - bound[ch]) * s5 + (c >= 0.03f ? 1e-4f : 1e-3f))
                            << "film " << film << " thickness " << t << " f0 " << f0 << " cos " << c << " channel " << ch;
                }
            }
        }
    }
}

// White furnace, per channel: what a white base with a film reflects never exceeds 1.
TEST(Iridescence, WhiteFurnaceNeverCreatesEnergy) {
    constexpr int n = 1 << 16;
    uint32_t seed = 1;
    std::printf("albedo R G B by sample(), columns cos theta_o 0.05 0.3 0.7 1.0\n");
    for (const Config& c : configs()) {
        const GltfBsdf b = make(c);
        std::printf("r %.2f m %.1f film %.1f x %.1f %4.0f nm:", c.roughness, c.metallic, c.film.factor, c.film.ior, c.film.thickness_nm);
        for (float cos_o : {0.05f, 0.3f, 0.7f, 1.0f}) {
            const vec3 wo = view_at(cos_o);
            std::mt19937 rng(seed++);
            std::uniform_real_distribution<float> u01(0.0f, 1.0f);
            dvec3 sum(0.0), sum2(0.0);
            for (int i = 0; i < n; ++i) {
                const float u_lobe = u01(rng);
                const vec2 u(u01(rng), u01(rng));
                BsdfSample s;
                if (!b.sample(wo, u_lobe, u, sample_cosine_hemisphere(u), s)) continue;
                ASSERT_TRUE(all_finite(s.weight));
                sum += dvec3(s.weight);
                sum2 += dvec3(s.weight) * dvec3(s.weight);
            }
            std::printf("  %.3f %.3f %.3f", sum.x / n, sum.y / n, sum.z / n);
            for (int ch = 0; ch < 3; ++ch) {
                const double m = sum[ch] / n, sigma = std::sqrt(std::max(0.0, sum2[ch] / n - m * m) / n);
                EXPECT_LE(m, 1.0 + 5.0 * sigma + 3e-3) << "roughness " << c.roughness << " metallic " << c.metallic
                                                        << " thickness " << c.film.thickness_nm << " cos_o " << cos_o << " channel " << ch;
                if (c.base == vec3(1.0f)) {
                    EXPECT_GT(m, 0.3) << "implausibly dark";
                }
            }
        }
        std::printf("\n");
    }
}

// The film under the other lobes (LayeredBsdf passes it to its base): coat, sheen and half
// transmission over a filmed white base, and anisotropy with it, never reflect or transmit more
// than they receive, per channel.
TEST(Iridescence, UnderTheLayersNoEnergyIsCreated) {
    constexpr int n = 1 << 15;
    uint32_t seed = 900;
    for (float t : {150.0f, 450.0f}) {
        for (int variant = 0; variant < 2; ++variant) {
            LayerParams p;
            p.transmission = 0.5f;
            p.thin = variant == 0;
            p.eta = 1.5f;
            p.clearcoat = 0.6f;
            p.clearcoat_roughness = 0.2f;
            p.sheen_color = vec3(0.5f);
            p.sheen_roughness = 0.5f;
            p.iridescence = {1.0f, 1.4f, t};
            if (variant == 1) p.anisotropy = {0.8f, glm::normalize(vec2(1.0f, 2.0f))};
            const LayeredBsdf b(vec3(1.0f), 0.3f, 0.3f, 1.5f, 1.0f, vec3(1.0f), p);
            for (float cos_o : {0.1f, 0.5f, 1.0f}) {
                const vec3 wo = view_at(cos_o);
                std::mt19937 rng(seed++);
                std::uniform_real_distribution<float> u01(0.0f, 1.0f);
                dvec3 sum(0.0), sum2(0.0);
                for (int i = 0; i < n; ++i) {
                    const float u_lobe = u01(rng);
                    const vec2 u(u01(rng), u01(rng));
                    BsdfSample s;
                    if (!b.sample(wo, u_lobe, u, sample_cosine_hemisphere(u), s)) continue;
                    sum += dvec3(s.weight);
                    sum2 += dvec3(s.weight) * dvec3(s.weight);
                }
                for (int ch = 0; ch < 3; ++ch) {
                    const double m = sum[ch] / n, sigma = std::sqrt(std::max(0.0, sum2[ch] / n - m * m) / n);
                    EXPECT_LE(m, 1.0 + 5.0 * sigma + 3e-3) << "thickness " << t << " variant " << variant << " cos_o " << cos_o << " channel " << ch;
                    EXPECT_GT(m, 0.3) << "implausibly dark";
                }
            }
        }
    }
}

TEST(Iridescence, EvalIsReciprocal) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    const auto direction = [&] {
        const float z = std::max(u01(rng), 1e-2f), r = std::sqrt(1.0f - z * z), phi = 2.0f * kPi * u01(rng);
        return vec3(r * std::cos(phi), r * std::sin(phi), z);
    };
    for (int i = 0; i < 5000; ++i) {
        Config c{0.05f + 0.95f * u01(rng), i % 3 == 0 ? 0.0f : u01(rng),
                 {u01(rng), 1.0f + 1.3f * u01(rng), 1200.0f * u01(rng)}, vec3(u01(rng), u01(rng), u01(rng)), u01(rng)};
        const GltfBsdf b = make(c);
        const vec3 wo = direction(), wi = direction();
        const vec3 f = b.eval(wo, wi), g = b.eval(wi, wo);
        for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(f[ch], g[ch], 1e-4f * std::max(f[ch], g[ch]) + 1e-7f) << "case " << i;
    }
}

// Without a film (factor 0, or thickness 0) the BSDF is the plain one, bit for bit.
TEST(Iridescence, NoFilmIsThePlainBsdf) {
    const GltfBsdf plain(vec3(0.7f, 0.5f, 0.2f), 0.3f, 0.4f, 1.5f, 1.0f, vec3(1.0f));
    const GltfBsdf none(vec3(0.7f, 0.5f, 0.2f), 0.3f, 0.4f, 1.5f, 1.0f, vec3(1.0f), {0.0f, 1.3f, 400.0f});
    const GltfBsdf thin(vec3(0.7f, 0.5f, 0.2f), 0.3f, 0.4f, 1.5f, 1.0f, vec3(1.0f), {1.0f, 1.3f, 0.0f});
    const GltfBsdf film(vec3(0.7f, 0.5f, 0.2f), 0.3f, 0.4f, 1.5f, 1.0f, vec3(1.0f), {1.0f, 1.3f, 400.0f});
    const vec3 wo = glm::normalize(vec3(0.3f, 0.1f, 0.9f)), wi = glm::normalize(vec3(-0.4f, 0.2f, 0.8f));
    EXPECT_EQ(plain.eval(wo, wi), none.eval(wo, wi));
    EXPECT_EQ(plain.eval(wo, wi), thin.eval(wo, wi));
    EXPECT_EQ(plain.pdf(wo, wi), none.pdf(wo, wi));
    EXPECT_NE(plain.eval(wo, wi), film.eval(wo, wi));
}

TEST(Iridescence, SampledDirectionsFollowPdfByChiSquare) {
    constexpr int n_theta = 32, n_phi = 64, sub = 8, n = 300000;
    const std::vector<Config> cs = {{0.3f, 0.0f, {1.0f, 1.3f, 400.0f}}, {0.6f, 0.5f, {0.7f, 1.8f, 250.0f}, vec3(0.9f, 0.6f, 0.2f)}};
    const float views[] = {0.25f, 0.8f};
    const double significance = 1.0 - std::pow(1.0 - 0.01, 1.0 / (cs.size() * std::size(views)));
    uint32_t seed = 50;
    for (const Config& c : cs) {
        const GltfBsdf b = make(c);
        for (float cos_o : views) {
            const vec3 wo = view_at(cos_o);
            const HemisphereChiSquare h = hemisphere_chi_square(b, wo, seed++, n, n_theta, n_phi, sub);
            EXPECT_EQ(h.pdf_mismatches, 0) << "sampled pdf differs from pdf()";
            EXPECT_LE(h.pdf_integral, 1.0 + 5e-3);
            const ChiSquare& t = h.chi;
            ASSERT_EQ(t.impossible_bin, -1);
            EXPECT_GT(t.p, significance) << "roughness " << c.roughness << " cos_o " << cos_o << ": chi2 " << t.chi2 << " dof " << t.dof;
        }
    }
}

}  // namespace iridescence_tests
}  // namespace orbitrace::test
