// The warps: the polynomial sin/cos of the concentric map against libm, and the cosine
// hemisphere's points on the unit hemisphere with the density it claims.
#include "core/sampling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace orbitrace {
namespace {

TEST(Sampling, QuarterSinCosMatchesLibm) {
    float worst = 0.0f;
    for (int i = -1000; i <= 1000; ++i) {
        const float t = (kPi / 4.0f) * float(i) / 1000.0f;
        float s, c;
        sincos_quarter(t, s, c);
        worst = std::max({worst, std::abs(s - std::sin(t)), std::abs(c - std::cos(t))});
    }
    EXPECT_LT(worst, 5e-7f);
}

TEST(Sampling, ConcentricDiskMatchesTheTrigonometricMap) {
    for (int j = 0; j < 64; ++j)
        for (int i = 0; i < 64; ++i) {
            const vec2 u((i + 0.37f) / 64.0f, (j + 0.61f) / 64.0f);
            const float a = 2.0f * u.x - 1.0f, b = 2.0f * u.y - 1.0f;
            const bool first = a * a > b * b;
            const float r = first ? a : b;
            const float phi = first ? (kPi / 4.0f) * (b / a) : kPi / 2.0f - (kPi / 4.0f) * (a / b);
            const vec2 d = sample_concentric_disk(u);
            EXPECT_NEAR(d.x, r * std::cos(phi), 1e-6f) << i << "," << j;
            EXPECT_NEAR(d.y, r * std::sin(phi), 1e-6f) << i << "," << j;
        }
    EXPECT_EQ(sample_concentric_disk(vec2(0.5f)), vec2(0.0f));
}

TEST(Sampling, CosineHemisphereIsCosineDistributed) {
    // E[cos theta] under p = cos/pi is 2/3; every point is a unit vector above the plane.
    double sum = 0.0;
    const int n = 256;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const vec3 w = sample_cosine_hemisphere(vec2((i + 0.5f) / n, (j + 0.5f) / n));
            ASSERT_NEAR(glm::length(w), 1.0f, 1e-5f);
            ASSERT_GE(w.z, 0.0f);
            sum += w.z;
        }
    EXPECT_NEAR(sum / (n * n), 2.0 / 3.0, 1e-3);
}

TEST(Sampling, AliasTableReturnsEachBinWithItsProbability) {
    const std::vector<float> w = {5.0f, 0.0f, 1.0f, 0.25f, 3.75f, 0.0f, 10.0f};
    AliasTable t;
    t.build(w);
    ASSERT_EQ(t.size(), w.size());
    std::vector<double> count(w.size(), 0.0);
    const int n = 1 << 20;
    for (int k = 0; k < n; ++k) ++count[t.sample((k + 0.5f) / float(n))];
    for (size_t i = 0; i < w.size(); ++i) {
        EXPECT_NEAR(t.probability(i), w[i] / 20.0f, 1e-6f) << i;
        EXPECT_NEAR(count[i] / n, w[i] / 20.0, 1e-4) << i;  // stratified u: exact up to bin edges
        if (w[i] == 0.0f) {
            EXPECT_EQ(count[i], 0.0) << "a zero-weight bin was chosen: " << i;
        }
    }
    AliasTable none;
    none.build(std::vector<float>{0.0f, 0.0f});
    EXPECT_TRUE(none.empty());
}

}  // namespace
}  // namespace orbitrace
