// The chi-square test the BSDF tests run (as pbrt-v4 and Mitsuba 3 test their BSDFs): sampled
// directions binned, against the counts pdf() predicts for each bin.
#pragma once

#include "core/math.h"
#include "core/sampling.h"
#include "integrator/bsdf.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace orbitrace::test {

struct ChiSquare {
    double chi2 = 0.0;
    int dof = -1;
    double p = 1.0;         // the probability of a chi2 this large if sample() follows pdf()
    int impossible_bin = -1;  // a bin with samples where pdf() is 0 (-1: none)
};

// `expected` are counts (probability x samples). Bins expecting fewer than 5 samples are pooled
// into one, as the test requires; p from Wilson-Hilferty: (chi2 / k)^(1/3) is nearly normal with
// mean 1 - 2/(9k) and variance 2/(9k).
inline ChiSquare chi_square(const std::vector<double>& observed, const std::vector<double>& expected) {
    ChiSquare r;
    double pooled_o = 0.0, pooled_e = 0.0;
    for (size_t i = 0; i < observed.size(); ++i) {
        const double e = expected[i];
        if (e == 0.0) {
            if (observed[i] != 0.0 && r.impossible_bin < 0) r.impossible_bin = int(i);
        } else if (e < 5.0) {
            pooled_o += observed[i];
            pooled_e += e;
        } else {
            r.chi2 += (observed[i] - e) * (observed[i] - e) / e;
            ++r.dof;
        }
    }
    if (pooled_e > 0.0) {
        r.chi2 += (pooled_o - pooled_e) * (pooled_o - pooled_e) / pooled_e;
        ++r.dof;
    }
    if (r.dof > 0) {
        const double k = r.dof, z = (std::cbrt(r.chi2 / k) - (1.0 - 2.0 / (9.0 * k))) / std::sqrt(2.0 / (9.0 * k));
        r.p = 0.5 * std::erfc(z / std::sqrt(2.0));
    }
    return r;
}

// The hemisphere form of the test for a BSDF that only reflects (wi.z > 0): n directions sampled
// from wo, binned in n_theta bands of cos(theta) x n_phi sectors, against pdf() integrated over
// each cell by sub x sub midpoints. Also checks that every sample's pdf is what pdf() says.
struct HemisphereChiSquare {
    ChiSquare chi;
    double pdf_integral = 0.0;  // pdf() over the hemisphere: the mass sample() should reach
    double sampled_mass = 0.0;  // the fraction of the n draws sample() accepted
    int pdf_mismatches = 0;     // samples whose pdf differs from pdf() by more than 1e-4 relative
};

template <class Bsdf>
HemisphereChiSquare hemisphere_chi_square(const Bsdf& b, const vec3& wo, uint32_t seed, int n = 300000,
                                          int n_theta = 32, int n_phi = 64, int sub = 8) {
    HemisphereChiSquare r;
    std::vector<double> observed(size_t(n_theta) * n_phi, 0.0), expected(size_t(n_theta) * n_phi, 0.0);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    int succeeded = 0;
    for (int i = 0; i < n; ++i) {
        const float u_lobe = u01(rng);
        const vec2 u(u01(rng), u01(rng));
        BsdfSample s;
        if (!b.sample(wo, u_lobe, u, sample_cosine_hemisphere(u), s)) continue;
        ++succeeded;
        if (!(std::abs(s.pdf - b.pdf(wo, s.wi)) <= 1e-4f * s.pdf)) ++r.pdf_mismatches;
        const int it = std::clamp(int(s.wi.z * float(n_theta)), 0, n_theta - 1);
        float phi = std::atan2(s.wi.y, s.wi.x);
        if (phi < 0.0f) phi += 2.0f * kPi;
        observed[size_t(it) * n_phi + std::min(int(phi / (2.0f * kPi) * float(n_phi)), n_phi - 1)] += 1.0;
    }
    const double dz = 1.0 / (n_theta * sub), dp = 2.0 * kPiD / (n_phi * sub);
    for (int it = 0; it < n_theta; ++it)
        for (int ip = 0; ip < n_phi; ++ip) {
            double sum = 0.0;
            for (int a = 0; a < sub; ++a) {
                const double z = (it * sub + a + 0.5) * dz, st = std::sqrt(1.0 - z * z);
                for (int k = 0; k < sub; ++k) {
                    const double phi = (ip * sub + k + 0.5) * dp;
                    sum += b.pdf(wo, vec3(float(st * std::cos(phi)), float(st * std::sin(phi)), float(z)));
                }
            }
            expected[size_t(it) * n_phi + ip] = sum * dz * dp * n;
            r.pdf_integral += sum * dz * dp;
        }
    r.sampled_mass = double(succeeded) / n;
    r.chi = chi_square(observed, expected);
    return r;
}

}  // namespace orbitrace::test
