// LDR-FLIP against properties the paper states and values worked out by hand from its formulas.
#include "imageio/flip.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace orbitrace {
namespace {

Image uniform(int w, int h, float r, float g, float b) {
    Image img{w, h, 3, {}};
    for (int p = 0; p < w * h; ++p) img.pixels.insert(img.pixels.end(), {r, g, b});
    return img;
}

Image noise(int w, int h, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    Image img{w, h, 3, std::vector<float>(size_t(w) * h * 3)};
    for (float& v : img.pixels) v = u(rng);
    return img;
}

TEST(Flip, AnImageWithItselfIsExactlyZero) {
    const Image a = noise(40, 30, 7);
    const FlipResult r = flip_ldr(a, a);
    EXPECT_EQ(r.mean, 0.0);
    EXPECT_EQ(r.max, 0.0);
    ASSERT_EQ(r.map.size(), 40u * 30u);
}

TEST(Flip, BlackAgainstWhiteIsNearlyTheLargestError) {
    // Uniform images have no features, so the error is the colour term alone: HyAB(white, black)
    // = 100 (L* only; Hunt-adjusted a*, b* are 0 for greys), 100^0.7 = 25.1189, above pc * cmax
    // with cmax = HyAB(green, blue)^0.7 = 203.0^0.7 = 41.2755, so 0.95 + (25.1189 - 16.5102) /
    // (41.2755 - 16.5102) * 0.05 = 0.967381.
    const FlipResult r = flip_ldr(uniform(16, 16, 0, 0, 0), uniform(16, 16, 1, 1, 1));
    EXPECT_NEAR(r.mean, 0.967381, 1e-5);
    EXPECT_NEAR(r.max, 0.967381, 1e-5);
    // Green against blue is the largest difference there is: exactly 1.
    EXPECT_NEAR(flip_ldr(uniform(8, 8, 0, 1, 0), uniform(8, 8, 0, 0, 1)).mean, 1.0, 1e-6);
}

TEST(Flip, ValuesAreClampedToTheDisplay) {
    // LDR-FLIP sees tone-mapped values: everything above 1 is white.
    EXPECT_EQ(flip_ldr(uniform(8, 8, 5, 5, 5), uniform(8, 8, 1, 1, 1)).mean, 0.0);
}

TEST(Flip, GrowsWithAGreyOffset) {
    const Image ref = uniform(24, 24, 0.2f, 0.2f, 0.2f);
    double last = 0.0;
    for (float offset : {0.01f, 0.05f, 0.1f, 0.2f, 0.4f, 0.8f}) {
        const double e = flip_ldr(uniform(24, 24, 0.2f + offset, 0.2f + offset, 0.2f + offset), ref).mean;
        EXPECT_GT(e, last) << "offset " << offset;
        EXPECT_LE(e, 1.0);
        last = e;
    }
}

TEST(Flip, IsSymmetricAndSeesAnEdge) {
    const Image a = noise(32, 32, 1), b = noise(32, 32, 2);
    EXPECT_NEAR(flip_ldr(a, b).mean, flip_ldr(b, a).mean, 1e-12);
    // A thin dark line on grey: colour error is small once filtered, the feature term raises it.
    Image line = uniform(32, 32, 0.5f, 0.5f, 0.5f);
    for (int y = 0; y < 32; ++y)
        for (int c = 0; c < 3; ++c) line.pixels[(size_t(y) * 32 + 16) * 3 + c] = 0.0f;
    const FlipResult r = flip_ldr(line, uniform(32, 32, 0.5f, 0.5f, 0.5f));
    EXPECT_GT(r.map[16 * 32 + 16], 0.3f);
    EXPECT_EQ(r.map[16 * 32 + 0], 0.0f) << "far from the line nothing differs";
}

TEST(Flip, ShapeMismatchThrows) {
    EXPECT_THROW(flip_ldr(uniform(2, 2, 0, 0, 0), uniform(2, 3, 0, 0, 0)), std::invalid_argument);
    EXPECT_THROW(flip_ldr(Image{1, 1, 1, {0}}, Image{1, 1, 1, {0}}), std::invalid_argument);
}

}  // namespace
}  // namespace orbitrace
