// make_tiled_rgba8 puts every texel where tiled_texel_index (the lookup's address) says, for sizes
// that fill whole 4 x 4 blocks and ones whose last block column and row are partial (zero padded);
// and lookups wrap as the glTF sampler modes say.
#include "scene/texture.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>
#include <vector>

namespace orbitrace {
namespace {

TEST(TextureTiling, EveryTexelAtItsBlockAddressPaddingZero) {
    for (const auto& [w, h] : {std::pair{1, 1}, {4, 4}, {8, 12}, {7, 5}, {13, 4}, {4, 9}, {130, 67}}) {
        SCOPED_TRACE(std::to_string(w) + " x " + std::to_string(h));
        std::unique_ptr<uint8_t[]> rows(new uint8_t[size_t(w) * h * 4]);
        for (size_t i = 0; i < size_t(w) * h * 4; ++i) rows[i] = uint8_t(1 + (i * 131 + i / 7) % 255);  // never 0
        const std::shared_ptr<uint8_t[]> tiled = make_tiled_rgba8(rows.get(), w, h);
        const size_t blocks = size_t((w + 3) / 4) * size_t((h + 3) / 4);
        std::vector<bool> used(blocks * 16, false);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const size_t t = tiled_texel_index(x, y, w);
                ASSERT_LT(t, blocks * 16);
                used[t] = true;
                for (int c = 0; c < 4; ++c)
                    ASSERT_EQ(tiled[t * 4 + c], rows[(size_t(y) * w + x) * 4 + c]) << x << "," << y << " channel " << c;
            }
        for (size_t t = 0; t < blocks * 16; ++t) {
            if (used[t]) continue;
            for (int c = 0; c < 4; ++c) ASSERT_EQ(tiled[t * 4 + c], 0) << "padding texel " << t;
        }
    }
}

// From a decoder's rows of 1, 2, 3 or 5 channels: each texel's first four at most expanded as
// TextureImage says (grey into RGB, grey-alpha into RGB and A, a missing alpha 255), at its block
// address; padding zero.
TEST(TextureTiling, RowsOfFewerChannelsExpandIntoTheirBlocks) {
    for (int stride : {1, 2, 3, 4, 5})  // 5: a fifth channel, left out
        for (const auto& [w, h] : {std::pair{1, 1}, {4, 4}, {7, 5}, {13, 9}}) {
            SCOPED_TRACE(std::to_string(stride) + " channels, " + std::to_string(w) + " x " + std::to_string(h));
            const int channels = std::min(stride, 4);
            std::vector<uint8_t> rows(size_t(w) * h * stride);
            for (size_t i = 0; i < rows.size(); ++i) rows[i] = uint8_t(1 + (i * 97 + i / 5) % 254);  // never 0 or 255
            std::vector<uint8_t> tiled(tiled_rgba8_bytes(w, h), uint8_t(0xab));
            for (int y = 0; y < h; y += 4)
                tile_rows_to_rgba8(rows.data() + size_t(y) * w * stride, std::min(stride, 4), stride, y, std::min(4, h - y), w,
                                   tiled.data());
            std::vector<bool> used(tiled.size() / 4, false);
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    const uint8_t* src = rows.data() + (size_t(y) * w + x) * stride;
                    const uint8_t grey = src[0];
                    const std::array<uint8_t, 4> want = channels == 1   ? std::array<uint8_t, 4>{grey, grey, grey, 255}
                                                        : channels == 2 ? std::array<uint8_t, 4>{grey, grey, grey, src[1]}
                                                        : channels == 3 ? std::array<uint8_t, 4>{src[0], src[1], src[2], 255}
                                                                        : std::array<uint8_t, 4>{src[0], src[1], src[2], src[3]};
                    const size_t t = tiled_texel_index(x, y, w);
                    used[t] = true;
                    for (int c = 0; c < 4; ++c) ASSERT_EQ(tiled[t * 4 + c], want[size_t(c)]) << x << "," << y << " channel " << c;
                }
            for (size_t t = 0; t < used.size(); ++t) {
                if (used[t]) continue;
                for (int c = 0; c < 4; ++c) ASSERT_EQ(tiled[t * 4 + c], 0) << "padding texel " << t;
            }
        }
}

// The glTF wrap modes, written out without texture.cpp's shortcuts (repeat's power-of-two mask,
// the bilinear pair's single wrap): floor modulo, clamp, and the mirror of a period of 2n.
int reference_wrap(int i, int n, WrapMode mode) {
    const auto floor_mod = [](int a, int m) { return ((a % m) + m) % m; };
    switch (mode) {
        case WrapMode::clamp_to_edge: return i < 0 ? 0 : i >= n ? n - 1 : i;
        case WrapMode::mirrored_repeat: {
            const int m = floor_mod(i, 2 * n);
            return m < n ? m : 2 * n - 1 - m;
        }
        default: return floor_mod(i, n);
    }
}

TEST(TextureWrap, EveryModeAndSizeAsTheDefinition) {
    for (WrapMode mode : {WrapMode::repeat, WrapMode::clamp_to_edge, WrapMode::mirrored_repeat})
        for (int n : {1, 2, 3, 4, 5, 7, 8, 13, 16, 64, 100, 1024})
            for (int i = -3 * n - 5; i <= 3 * n + 5; ++i)
                ASSERT_EQ(wrap_texel(i, n, mode), reference_wrap(i, n, mode)) << "i " << i << " n " << n << " mode " << int(mode);
}

// Bilinear lookups far outside [0, 1), on power-of-two and other sizes, read the four texels the
// definition names (their bilinear mix computed here from Texture::texel), bit for bit.
TEST(TextureWrap, BilinearLookupsReadTheWrappedTexels) {
    for (const auto& [w, h] : {std::pair{16, 8}, {13, 7}, {1, 4}, {32, 5}}) {
        std::unique_ptr<uint8_t[]> rows(new uint8_t[size_t(w) * h * 4]);
        for (size_t i = 0; i < size_t(w) * h * 4; ++i) rows[i] = uint8_t((i * 89 + i / 5) % 256);
        Texture t;
        t.width = w, t.height = h;
        t.rgba8 = make_tiled_rgba8(rows.get(), w, h);
        for (bool srgb : {false, true})
            for (WrapMode mode : {WrapMode::repeat, WrapMode::clamp_to_edge, WrapMode::mirrored_repeat}) {
                t.srgb = srgb;
                t.wrap_s = t.wrap_t = mode;
                for (int k = 0; k < 3000; ++k) {
                    const vec2 uv(-7.3f + 0.00491f * float(k), 9.1f - 0.00377f * float(k));
                    const float x = uv.x * float(w) - 0.5f, y = uv.y * float(h) - 0.5f;
                    const float fx = std::floor(x), fy = std::floor(y);
                    const int ix = int(fx), iy = int(fy);
                    const int x0 = reference_wrap(ix, w, mode), x1 = reference_wrap(ix + 1, w, mode);
                    const int y0 = reference_wrap(iy, h, mode), y1 = reference_wrap(iy + 1, h, mode);
                    const vec4 expected = glm::mix(glm::mix(t.texel(x0, y0), t.texel(x1, y0), x - fx),
                                                   glm::mix(t.texel(x0, y1), t.texel(x1, y1), x - fx), y - fy);
                    ASSERT_EQ(t.sample(uv), expected) << w << " x " << h << " mode " << int(mode) << " uv " << uv.x << "," << uv.y;
                }
            }
    }
}

// sample_uniform(uv, v) is what sample(uv) gives on a texture all of whose texels are v, bit for
// bit, for bilinear and nearest lookups, every wrap mode, 8-bit (sRGB or not) and float texels
// (a bilinear mix of four equal values is often not that value exactly: a test that compared
// with v itself would fail).
TEST(TextureWrap, UniformLookupsAreTheLookupsOfAUniformTexture) {
    int inexact = 0;
    for (const auto& [w, h] : {std::pair{16, 8}, {13, 7}}) {
        for (const uint8_t code : {uint8_t(230), uint8_t(179), uint8_t(255), uint8_t(7)}) {
            std::unique_ptr<uint8_t[]> rows(new uint8_t[size_t(w) * h * 4]);
            for (size_t i = 0; i < size_t(w) * h * 4; ++i) rows[i] = uint8_t(code - uint8_t(i % 4 == 1 ? 40 : 0));
            Texture t8;
            t8.width = w, t8.height = h;
            t8.rgba8 = make_tiled_rgba8(rows.get(), w, h);
            Texture t32;
            t32.width = w, t32.height = h;
            std::shared_ptr<float[]> f(new float[size_t(w) * h * 4]);
            for (size_t i = 0; i < size_t(w) * h * 4; ++i) f[i] = 0.3f + 0.1f * float(i % 4);
            t32.rgba32f = f;
            for (Texture* t : {&t8, &t32})
                for (bool srgb : {false, true})
                    for (bool nearest : {false, true})
                        for (WrapMode mode : {WrapMode::repeat, WrapMode::clamp_to_edge, WrapMode::mirrored_repeat}) {
                            t->srgb = srgb && t->rgba8;
                            t->nearest = nearest;
                            t->wrap_s = t->wrap_t = mode;
                            const vec4 v = t->texel(0, 0);
                            for (int k = 0; k < 2000; ++k) {
                                const vec2 uv(-3.3f + 0.00491f * float(k), 4.1f - 0.00377f * float(k));
                                const vec4 a = t->sample(uv);
                                ASSERT_EQ(t->sample_uniform(uv, v), a) << w << " x " << h << " uv " << uv.x << "," << uv.y;
                                inexact += a != v;
                            }
                        }
        }
    }
    EXPECT_GT(inexact, 0);  // the case the exact arithmetic is for occurs
}

}  // namespace
}  // namespace orbitrace
