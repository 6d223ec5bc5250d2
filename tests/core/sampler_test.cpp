// The sampler: deterministic, in [0,1), and each dimension pair is a (0,2)-sequence: any 2^m
// consecutive-from-zero samples put exactly one point in every elementary interval of area 2^-m,
// which Owen scrambling and the index shuffle must preserve.
#include "core/sampler.h"
#include "core/sampling.h"

#include <gtest/gtest.h>

#include <bit>
#include <set>
#include <vector>

namespace orbitrace {
namespace {

TEST(Sobol, Dimension1MatchesTheDirectionNumbers) {
    for (uint32_t i : {0u, 1u, 2u, 3u, 255u, 256u, 12345u, 0xFFFFFFFFu, 0x80000001u, 0xDEADBEEFu, 0x00010000u}) {
        uint32_t expected = 0;
        for (uint32_t v = 1u << 31, k = i; k; k >>= 1, v ^= v >> 1)
            if (k & 1u) expected ^= v;
        EXPECT_EQ(sobol_dim1(i), expected) << i;
        EXPECT_EQ(sobol_dim1_reversed(i), reverse_bits(expected));
    }
}

TEST(Sampler, EveryDimensionPairIsA02Sequence) {
    const int m = 8, n = 1 << m;
    for (uint32_t pixel = 0; pixel < 4; ++pixel)
        for (int dim = 0; dim < 6; ++dim) {
            std::vector<std::pair<float, float>> pts;
            for (int s = 0; s < n; ++s) {
                Sampler smp(pixel, 7, uint32_t(s), 3, 11);
                float a = 0, b = 0;
                for (int d = 0; d <= dim; ++d) smp.next_2d(a, b);
                ASSERT_GE(a, 0.0f);
                ASSERT_LT(a, 1.0f);
                ASSERT_GE(b, 0.0f);
                ASSERT_LT(b, 1.0f);
                pts.emplace_back(a, b);
            }
            for (int ax = 0; ax <= m; ++ax) {  // intervals of 2^ax x 2^(m-ax) cells
                std::set<std::pair<int, int>> cells;
                for (auto [a, b] : pts) cells.insert({int(a * float(1 << ax)), int(b * float(1 << (m - ax)))});
                EXPECT_EQ(int(cells.size()), n) << "pixel " << pixel << " dim " << dim << " split " << ax;
            }
        }
}

TEST(Sampler, DeterministicAndDecorrelatedAcrossPixelsFramesAndSeeds) {
    auto first = [](uint32_t x, uint32_t y, uint32_t s, uint32_t f, uint32_t seed) {
        Sampler smp(x, y, s, f, seed);
        float a, b;
        smp.next_2d(a, b);
        return std::make_pair(a, b);
    };
    EXPECT_EQ(first(1, 2, 3, 4, 5), first(1, 2, 3, 4, 5));
    EXPECT_NE(first(1, 2, 3, 4, 5), first(2, 2, 3, 4, 5));
    EXPECT_NE(first(1, 2, 3, 4, 5), first(1, 2, 3, 5, 5));
    EXPECT_NE(first(1, 2, 3, 4, 5), first(1, 2, 3, 4, 6));
    // Over many pixels, sample 0's first pair has mean ~1/2 in each coordinate.
    double sa = 0, sb = 0;
    for (uint32_t x = 0; x < 4096; ++x) {
        auto [a, b] = first(x, 0, 0, 0, 0);
        sa += a;
        sb += b;
    }
    EXPECT_NEAR(sa / 4096, 0.5, 0.02);
    EXPECT_NEAR(sb / 4096, 0.5, 0.02);
}

TEST(Sampler, ReverseBitsMirrorsTheWord) {
    for (uint32_t x : {0u, 1u, 0x80000000u, 0x12345678u, 0xFFFFFFFFu, 0x0000FFFFu, 0xA5A5A5A5u}) {
        uint32_t expected = 0;
        for (int k = 0; k < 32; ++k)
            if (x & (1u << k)) expected |= 1u << (31 - k);
        EXPECT_EQ(reverse_bits(x), expected) << x;
    }
}

// The cached seeds, and the batch draws of a pixel's samples, give exactly the one-at-a-time
// sequence (the renderer mixes them: batches for the lock-step group, single draws otherwise).
TEST(Sampler, CachedSeedsAndBatchDrawsGiveTheSameNumbers) {
    const uint32_t x = 5, y = 9, frame = 2, seed = 77;
    PixelSeeds seeds(Sampler::pixel_key(x, y, frame, seed));
    const int n = 37;  // not a multiple of any SIMD width
    std::vector<uint32_t> index(n);
    for (int s = 0; s < n; ++s) index[size_t(s)] = Sampler(uint32_t(100 + s), seeds).index_reversed();
    std::vector<float> a(n), b(n), c(n);
    for (uint32_t dim = 0; dim < PixelSeeds::kDimensions + 6; dim += 5) {  // past the cached dimensions too
        draw_2d(index, seeds.at(dim), a.data(), b.data());
        draw_1d(index, seeds.at(dim + 1), c.data());
        for (int s = 0; s < n; ++s) {
            Sampler plain(x, y, uint32_t(100 + s), frame, seed), cached(uint32_t(100 + s), seeds);
            plain.skip(dim);
            cached.skip(dim);
            float pa, pb, ca, cb;
            plain.next_2d(pa, pb);
            cached.next_2d(ca, cb);
            EXPECT_EQ(pa, ca);
            EXPECT_EQ(pb, cb);
            EXPECT_EQ(pa, a[size_t(s)]) << "dim " << dim << " sample " << s;
            EXPECT_EQ(pb, b[size_t(s)]);
            EXPECT_EQ(plain.next_1d(), c[size_t(s)]);
            EXPECT_EQ(cached.next_1d(), c[size_t(s)]);
        }
    }
}

uint32_t bits(float f) { return std::bit_cast<uint32_t>(f); }

// A vertex's numbers in SIMD lanes are bit for bit the scalar draws and warp the one-path tracer
// uses: three pairs, the hashed coin, the cosine-weighted direction of the third pair.
TEST(Sampler, VertexNumbersInLanesAreTheScalarDrawsBitForBit) {
    const uint32_t x = 3, y = 11, frame = 4, seed = 5;
    PixelSeeds seeds(Sampler::pixel_key(x, y, frame, seed));
    const size_t n = 61;  // not a multiple of any SIMD width
    std::vector<uint32_t> index(n);
    for (size_t s = 0; s < n; ++s) index[s] = Sampler(uint32_t(7 + s), seeds).index_reversed();
    using F = VertexNumbers::Field;
    VertexNumbers v;
    for (uint32_t dim = 2; dim < PixelSeeds::kDimensions + 8; dim += 7) {  // past the cached dimensions too
        draw_vertex_numbers(index, seeds, dim, v);
        for (size_t s = 0; s < n; ++s) {
            Sampler one(x, y, uint32_t(7 + s), frame, seed);
            one.skip(dim);
            float c0, c1, l0, l1, b0, b1;
            one.next_2d(c0, c1);
            one.next_2d(l0, l1);
            one.next_2d(b0, b1);
            const float coin = one.next_hashed();
            const vec3 w = sample_cosine_hemisphere(vec2(b0, b1));
            const float expected[VertexNumbers::kFields] = {c0, c1, l0, l1, b0, b1, coin, w.x, w.y, w.z};
            for (int f = 0; f < F::kFields; ++f)
                ASSERT_EQ(bits(v.field[f][s]), bits(expected[f])) << "dim " << dim << " sample " << s << " field " << f;
        }
    }
}

}  // namespace
}  // namespace orbitrace
