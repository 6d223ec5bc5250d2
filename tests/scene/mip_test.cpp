// MIP chains of RGBA8 textures (scene/texture.h): level selection from a footprint, level 0
// exactly the unfiltered lookup, levels as linear means (sRGB decoded before averaging), and
// the 8-bit encoding of those means.
#include "scene/texture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace orbitrace {
namespace {

// A width x height RGBA8 texture from a function of the texel giving its four 8-bit codes.
template <class F>
Texture make_texture(int width, int height, bool srgb, F code) {
    std::vector<uint8_t> rows(size_t(width) * size_t(height) * 4);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const std::array<uint8_t, 4> c = code(x, y);
            for (int k = 0; k < 4; ++k) rows[(size_t(y) * size_t(width) + size_t(x)) * 4 + size_t(k)] = c[size_t(k)];
        }
    Texture t;
    t.width = width;
    t.height = height;
    t.srgb = srgb;
    t.rgba8 = make_tiled_rgba8(rows.data(), width, height);
    t.mips = make_mip_chain(t);
    return t;
}

TEST(Mip, LevelFromTheFootprint) {
    const Texture t = make_texture(64, 32, true, [](int, int) { return std::array<uint8_t, 4>{10, 20, 30, 255}; });
    ASSERT_TRUE(t.mips);
    // Levels 2 (16 x 8) .. 6 (1 x 1).
    ASSERT_EQ(t.mips->levels.size(), 5u);
    EXPECT_EQ(t.mips->levels.back().width, 1);
    EXPECT_EQ(t.mips->levels.back().height, 1);
    EXPECT_EQ(t.mips->levels[0].width, 16);
    EXPECT_EQ(t.mips->levels[0].height, 8);
    // blur x max(width, height) texels: below 4 level 0, then floor(log2), at most the last.
    EXPECT_EQ(t.mip_level(0.0f), 0);
    EXPECT_EQ(t.mip_level(3.99f / 64.0f), 0);
    EXPECT_EQ(t.mip_level(4.0f / 64.0f), 2);
    EXPECT_EQ(t.mip_level(7.99f / 64.0f), 2);
    EXPECT_EQ(t.mip_level(8.0f / 64.0f), 3);
    EXPECT_EQ(t.mip_level(1.0f), 6);
    EXPECT_EQ(t.mip_level(1e30f), 6);
    EXPECT_EQ(t.mip_level(std::numeric_limits<float>::infinity()), 6);
    EXPECT_EQ(t.mip_level(std::numeric_limits<float>::quiet_NaN()), 0);
    EXPECT_EQ(t.mip_level(-1.0f), 0);
    Texture nearest = t;  // NEAREST magnification: pixel art stays as drawn
    nearest.nearest = true;
    EXPECT_EQ(nearest.mip_level(1.0f), 0);
}

TEST(Mip, NoChainForFloatOrTinyTextures) {
    const Texture tiny = make_texture(3, 3, false, [](int, int) { return std::array<uint8_t, 4>{1, 2, 3, 4}; });
    EXPECT_FALSE(tiny.mips);
    EXPECT_EQ(tiny.mip_level(1.0f), 0);
    Texture f;
    f.width = f.height = 8;
    f.rgba32f = std::shared_ptr<float[]>(new float[8 * 8 * 4]());
    EXPECT_FALSE(make_mip_chain(f));
}

// A zero footprint is level 0, bit for bit the unfiltered bilinear lookup, with every wrap mode.
TEST(Mip, ZeroBlurIsTheLevelZeroLookup) {
    std::mt19937 rng(5);
    std::uniform_int_distribution<int> byte(0, 255);
    Texture t = make_texture(37, 21, true, [&](int, int) {
        return std::array<uint8_t, 4>{uint8_t(byte(rng)), uint8_t(byte(rng)), uint8_t(byte(rng)), uint8_t(byte(rng))};
    });
    ASSERT_TRUE(t.mips);
    std::uniform_real_distribution<float> uv(-2.0f, 3.0f);
    for (WrapMode w : {WrapMode::repeat, WrapMode::clamp_to_edge, WrapMode::mirrored_repeat}) {
        t.wrap_s = t.wrap_t = w;
        for (int i = 0; i < 2000; ++i) {
            const vec2 p(uv(rng), uv(rng));
            const vec4 a = t.sample(p), b = t.sample(p, 0.0f), c = t.sample(p, 1.0f / 64.0f);  // 0.6 texels: level 0
            ASSERT_EQ(a, b) << p.x << "," << p.y;
            ASSERT_EQ(a, c) << p.x << "," << p.y;
        }
    }
}

// A checker of black and white texels averages to linear 0.5: an sRGB texture's levels hold the
// sRGB code of 0.5 (188), not the code halfway (128, linear 0.216); a data texture's hold 0.5.
TEST(Mip, LevelsAreLinearMeans) {
    auto checker = [](int x, int y) -> std::array<uint8_t, 4> {
        const uint8_t v = (x + y) % 2 ? 255 : 0;
        return {v, v, v, 255};
    };
    for (bool srgb : {true, false}) {
        const Texture t = make_texture(32, 32, srgb, checker);
        ASSERT_TRUE(t.mips);
        ASSERT_EQ(t.mips->levels.size(), 4u);  // 8 x 8 .. 1 x 1
        for (int level = 2; level <= 5; ++level) {
            const vec4 v = t.sample_level(vec2(0.3f, 0.6f), level);
            EXPECT_NEAR(v.r, 0.5f, 0.004f) << "level " << level << (srgb ? " sRGB" : " data");
            EXPECT_EQ(v.r, v.g);
            EXPECT_EQ(v.a, 1.0f);
        }
        EXPECT_EQ(t.sample(vec2(0.3f, 0.6f), 1.0f), t.sample_level(vec2(0.3f, 0.6f), 5));
    }
    // A constant texture is the same constant at every level (the same codes; the bilinear
    // weights' rounding aside).
    const Texture flat = make_texture(40, 24, true, [](int, int) { return std::array<uint8_t, 4>{77, 140, 3, 200}; });
    const vec4 expected(kSrgb8[77], kSrgb8[140], kSrgb8[3], kUnorm8[200]);
    for (int level = 2; level < 2 + int(flat.mips->levels.size()); ++level) {
        const vec4 v = flat.sample_level(vec2(0.71f, 0.13f), level);
        for (int c = 0; c < 4; ++c) EXPECT_NEAR(v[c], expected[c], 1e-6f) << "level " << level << " channel " << c;
    }
}

// Sizes that are no multiple of 4 (or 2 further down): an edge texel averages the texels it
// covers inside the image, not the padding.
TEST(Mip, EdgeTexelsAverageOnlyTheImage) {
    // 5 x 3, data: column 4 is 200, the rest 0. Level 2 is 2 x 1: texel 0 covers columns 0-3
    // (mean 0), texel 1 column 4 alone (mean 200); level 3 (1 x 1) their mean, 100.
    const Texture t = make_texture(5, 3, false, [](int x, int) { return std::array<uint8_t, 4>{uint8_t(x == 4 ? 200 : 0), 0, 0, 255}; });
    ASSERT_TRUE(t.mips);
    ASSERT_EQ(t.mips->levels.size(), 2u);
    EXPECT_EQ(t.mips->levels[0].width, 2);
    EXPECT_EQ(t.mips->levels[0].height, 1);
    Texture clamped = t;
    clamped.wrap_s = clamped.wrap_t = WrapMode::clamp_to_edge;
    EXPECT_EQ(clamped.sample_level(vec2(0.25f, 0.5f), 2).r, 0.0f);  // texel 0's centre
    EXPECT_EQ(clamped.sample_level(vec2(0.75f, 0.5f), 2).r, kUnorm8[200]);
    EXPECT_EQ(clamped.sample_level(vec2(0.5f, 0.5f), 3).r, kUnorm8[100]);
}

TEST(Mip, EncodingGivesTheNearestCode) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-0.1f, 1.1f);
    for (bool srgb : {true, false}) {
        const std::array<float, 256>& values = srgb ? kSrgb8 : kUnorm8;
        for (int c = 0; c < 256; ++c) EXPECT_EQ(encode_unorm8(values[size_t(c)], srgb), c);  // codes round-trip
        for (int i = 0; i < 20000; ++i) {
            const float v = i < 256 ? float(i) / 255.0f * 0.01f : u(rng);  // the steep sRGB start, then anywhere
            const int got = encode_unorm8(v, srgb);
            const float d = std::abs(values[size_t(got)] - v);
            for (int c = 0; c < 256; ++c) ASSERT_LE(d, std::abs(values[size_t(c)] - v)) << "v " << v << " code " << got;
        }
    }
}

}  // namespace
}  // namespace orbitrace
