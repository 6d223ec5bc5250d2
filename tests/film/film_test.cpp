// The film on its own: known samples in, means out; the non-finite report; merge order.
#include "film/film.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>

namespace orbitrace {
namespace {

FirstHit hit_at(const vec3& albedo, const vec3& normal, const vec3& position, float depth, const vec3& emitted = vec3(0.0f)) {
    FirstHit h;
    h.hit = true;
    h.albedo = h.feature_albedo = albedo;  // no sharp first bounce: the denoiser's features are the AOVs
    h.normal = h.feature_normal = normal;
    h.position = position;
    h.depth = depth;
    h.emitted = emitted;
    return h;
}

// Byte-for-byte equality of every buffer of two developed frames.
template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}
void expect_identical(const RenderOutput& a, const RenderOutput& b) {
    EXPECT_TRUE(same_bytes(a.rgba, b.rgba));
    EXPECT_TRUE(same_bytes(a.albedo, b.albedo));
    EXPECT_TRUE(same_bytes(a.normal, b.normal));
    EXPECT_TRUE(same_bytes(a.position, b.position));
    EXPECT_TRUE(same_bytes(a.depth, b.depth));
    EXPECT_TRUE(same_bytes(a.half[0], b.half[0]));
    EXPECT_TRUE(same_bytes(a.half[1], b.half[1]));
    EXPECT_TRUE(same_bytes(a.emitted, b.emitted));
    EXPECT_TRUE(same_bytes(a.spp, b.spp));
    EXPECT_TRUE(same_bytes(a.split, b.split));
    for (int g = 0; g < 2; ++g) {
        EXPECT_TRUE(same_bytes(a.split_albedo[size_t(g)], b.split_albedo[size_t(g)]));
        EXPECT_TRUE(same_bytes(a.split_normal[size_t(g)], b.split_normal[size_t(g)]));
        EXPECT_TRUE(same_bytes(a.split_position[size_t(g)], b.split_position[size_t(g)]));
        EXPECT_TRUE(same_bytes(a.split_reflected[size_t(g)], b.split_reflected[size_t(g)]));
    }
    EXPECT_EQ(a.stats.camera_rays, b.stats.camera_rays);
    EXPECT_EQ(a.stats.nonfinite_samples, b.stats.nonfinite_samples);
    EXPECT_EQ(a.stats.first_nonfinite_x, b.stats.first_nonfinite_x);
    EXPECT_EQ(a.stats.first_nonfinite_y, b.stats.first_nonfinite_y);
    EXPECT_EQ(a.stats.first_nonfinite_sample, b.stats.first_nonfinite_sample);
}

TEST(Film, PixelIsTheMeanOfItsSamplesWithCoverageAndAovMeans) {
    Film film({.width = 2, .height = 1, .aovs = true});
    FilmTile tile = film.make_tile(0, 0, 2, 1);
    // Pixel 0: two hits and two misses.
    tile.add_sample(0, 0, 0, vec3(1.0f, 2.0f, 3.0f), hit_at(vec3(0.2f), vec3(0, 0, 1), vec3(1, 0, 0), 2.0f));
    tile.add_sample(0, 0, 1, vec3(3.0f, 2.0f, 1.0f), FirstHit{});
    tile.add_sample(0, 0, 2, vec3(0.0f), hit_at(vec3(0.6f), vec3(0, 1, 0), vec3(3, 0, 0), 4.0f));
    tile.add_sample(0, 0, 3, vec3(4.0f), FirstHit{});
    // Pixel 1 stays unsampled.
    film.merge(tile);
    const RenderOutput out = film.develop();
    ASSERT_EQ(out.rgba.size(), 2u);
    EXPECT_FLOAT_EQ(out.rgba[0].r, 2.0f);
    EXPECT_FLOAT_EQ(out.rgba[0].g, 2.0f);
    EXPECT_FLOAT_EQ(out.rgba[0].b, 2.0f);
    EXPECT_FLOAT_EQ(out.rgba[0].a, 0.5f);  // half the samples hit
    // AOVs are means over the samples that hit; the normal is their normalised sum.
    EXPECT_FLOAT_EQ(out.albedo[0].r, 0.4f);
    EXPECT_NEAR(out.normal[0].y, std::sqrt(0.5f), 1e-6f);
    EXPECT_NEAR(out.normal[0].z, std::sqrt(0.5f), 1e-6f);
    EXPECT_FLOAT_EQ(out.position[0].x, 2.0f);
    EXPECT_FLOAT_EQ(out.depth[0], 3.0f);
    // Nothing reached pixel 1: black, no coverage, infinite depth.
    EXPECT_EQ(out.rgba[1], vec4(0.0f));
    EXPECT_TRUE(std::isinf(out.depth[1]));
    EXPECT_EQ(out.stats.camera_rays, 4u);
    EXPECT_DOUBLE_EQ(out.stats.spp_mean, 2.0);
    EXPECT_TRUE(out.spp.empty());  // not adaptive
    EXPECT_TRUE(out.half[0].empty());
}

TEST(Film, WithoutAovsOnlyBeautyAndCoverage) {
    Film film({.width = 1, .height = 1});
    FilmTile tile = film.make_tile(0, 0, 1, 1);
    tile.add_sample(0, 0, 0, vec3(1.0f), hit_at(vec3(0.5f), vec3(0, 0, 1), vec3(0.0f), 1.0f));
    film.merge(tile);
    const RenderOutput out = film.develop();
    EXPECT_EQ(out.rgba[0], vec4(1.0f));
    EXPECT_TRUE(out.albedo.empty());
    EXPECT_TRUE(out.depth.empty());
}

TEST(Film, HalfBuffersSplitEvenAndOddSamplesAndKeepEmissionApart) {
    Film film({.width = 2, .height = 1, .half_buffers = true});
    FilmTile tile = film.make_tile(0, 0, 2, 1);
    const vec3 sky(0.5f);
    tile.add_sample(0, 0, 0, vec3(1.5f), hit_at(vec3(0.0f), vec3(0, 0, 1), vec3(0.0f), 1.0f, sky));  // reflected 1
    tile.add_sample(0, 0, 1, vec3(3.5f), hit_at(vec3(0.0f), vec3(0, 0, 1), vec3(0.0f), 1.0f, sky));  // reflected 3
    tile.add_sample(0, 0, 2, vec3(2.5f), hit_at(vec3(0.0f), vec3(0, 0, 1), vec3(0.0f), 1.0f, sky));  // reflected 2
    tile.add_sample(1, 0, 0, vec3(7.0f), FirstHit{});  // one sample: both halves are it
    film.merge(tile);
    const RenderOutput out = film.develop();
    EXPECT_FLOAT_EQ(out.half[0][0].r, 1.5f);  // (1 + 2) / 2
    EXPECT_FLOAT_EQ(out.half[1][0].r, 3.0f);
    EXPECT_FLOAT_EQ(out.emitted[0].r, 0.5f);
    EXPECT_FLOAT_EQ(out.half[0][1].r, 7.0f);
    EXPECT_FLOAT_EQ(out.half[1][1].r, 7.0f);
}

TEST(Film, NonFiniteSamplesAreDroppedCountedAndTheFirstInScanOrderReported) {
    Film film({.width = 4, .height = 4});
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    // The right tile (merged first) has a NaN at (3, 0); the left tile an Inf at (1, 2) sample
    // 5 and a NaN at (0, 3): the first in scan order is (3, 0), whichever tile came first.
    FilmTile right = film.make_tile(2, 0, 4, 4), left = film.make_tile(0, 0, 2, 4);
    right.add_sample(3, 0, 0, vec3(1.0f), FirstHit{});
    right.add_sample(3, 0, 1, vec3(nan, 0.0f, 0.0f), FirstHit{});
    right.add_sample(3, 0, 2, vec3(3.0f), FirstHit{});
    for (int s = 0; s < 5; ++s) left.add_sample(1, 2, s, vec3(2.0f), FirstHit{});
    left.add_sample(1, 2, 5, vec3(0.0f, inf, 0.0f), FirstHit{});
    left.add_sample(0, 3, 0, vec3(nan), FirstHit{});
    EXPECT_EQ(left.nonfinite_samples(), 2u);
    film.merge(left);
    film.merge(right);
    const RenderOutput out = film.develop();
    EXPECT_EQ(out.stats.nonfinite_samples, 3u);
    EXPECT_EQ(out.stats.first_nonfinite_x, 3);
    EXPECT_EQ(out.stats.first_nonfinite_y, 0);
    EXPECT_EQ(out.stats.first_nonfinite_sample, 1);
    EXPECT_FLOAT_EQ(out.rgba[3].r, 2.0f);  // the mean of the finite samples 1 and 3
    EXPECT_FLOAT_EQ(out.rgba[2 * 4 + 1].g, 2.0f);
    EXPECT_EQ(out.rgba[3 * 4 + 0], vec4(0.0f));  // no finite sample
    EXPECT_EQ(out.stats.camera_rays, 10u);  // dropped samples were still taken
}

TEST(Film, NoNonFiniteSampleReportsNone) {
    Film film({.width = 1, .height = 1});
    FilmTile tile = film.make_tile(0, 0, 1, 1);
    tile.add_sample(0, 0, 0, vec3(1.0f), FirstHit{});
    film.merge(tile);
    const RenderOutput out = film.develop();
    EXPECT_EQ(out.stats.nonfinite_samples, 0u);
    EXPECT_EQ(out.stats.first_nonfinite_x, -1);
    EXPECT_EQ(out.stats.first_nonfinite_sample, -1);
}

TEST(Film, TilesAreClippedToTheFilm) {
    Film film({.width = 5, .height = 3});
    const FilmTile tile = film.make_tile(4, 2, 12, 10);
    EXPECT_EQ(tile.x0(), 4);
    EXPECT_EQ(tile.x1(), 5);
    EXPECT_EQ(tile.y1(), 3);
}

// The same samples, in 3x3 tiles merged in shuffled orders and from several threads' worth of
// tiles made at once: bit-identical frames, non-finite report included.
RenderOutput render_in_tiles(std::vector<int> order, bool adaptive) {
    const int w = 10, h = 7, ts = 3, tiles_x = (w + ts - 1) / ts, tiles_y = (h + ts - 1) / ts;
    Film film({.width = w, .height = h, .aovs = true, .half_buffers = true, .adaptive = adaptive});
    std::vector<FilmTile> tiles;
    for (int t = 0; t < tiles_x * tiles_y; ++t) tiles.push_back(film.make_tile((t % tiles_x) * ts, (t / tiles_x) * ts, (t % tiles_x) * ts + ts, (t / tiles_x) * ts + ts));
    for (int t : order) {  // samples are added in tile order `order`, as workers finish in any order
        FilmTile& tile = tiles[size_t(t)];
        for (int y = tile.y0(); y < tile.y1(); ++y)
            for (int x = tile.x0(); x < tile.x1(); ++x)
                for (int s = 0; s < 9; ++s) {
                    // Values whose double sums depend on the order they are added in.
                    const float v = 1.0f / float(1 + x + 3 * y + s) + 1e-7f * float(s * s);
                    const bool bad = (x == 7 && y == 5 && s == 4) || (x == 2 && y == 6 && s == 0);
                    const vec3 l = bad ? vec3(std::numeric_limits<float>::quiet_NaN()) : vec3(v, 2.0f * v, 0.1f + v);
                    tile.add_sample(x, y, s, l, s % 3 ? hit_at(vec3(v), vec3(v, 1.0f, 0.0f), vec3(float(x), float(y), v), v, vec3(0.1f * v)) : FirstHit{});
                }
        film.merge(tile);
    }
    return film.develop();
}

TEST(Film, MergeOrderDoesNotChangeTheFrame) {
    for (bool adaptive : {false, true}) {
        std::vector<int> order(12);
        std::iota(order.begin(), order.end(), 0);
        const RenderOutput in_order = render_in_tiles(order, adaptive);
        EXPECT_EQ(in_order.stats.nonfinite_samples, 2u);
        EXPECT_EQ(in_order.stats.first_nonfinite_x, 7);  // (7, 5) comes before (2, 6) in scan order
        EXPECT_EQ(in_order.stats.first_nonfinite_y, 5);
        EXPECT_EQ(in_order.spp.size(), adaptive ? 70u : 0u);
        std::mt19937 rng(7);
        for (int round = 0; round < 4; ++round) {
            std::shuffle(order.begin(), order.end(), rng);
            expect_identical(render_in_tiles(order, adaptive), in_order);
        }
        std::reverse(order.begin(), order.end());
        expect_identical(render_in_tiles(order, adaptive), in_order);
    }
}

// Adaptive sampling: a pixel's sums carry over from pass to pass, so samples 0-3 then 4-7 give
// the frame samples 0-7 in one pass give.
TEST(Film, AdaptivePassesSumWhatOnePassSums) {
    auto sample = [](int x, int s) { return vec3(0.3f + 0.7f * float((x * 7 + s * 3) % 5), 1.0f, 0.25f * float(s)); };
    Film one({.width = 3, .height = 1, .aovs = true, .half_buffers = true, .adaptive = true});
    FilmTile t1 = one.make_tile(0, 0, 3, 1);
    for (int x = 0; x < 3; ++x)
        for (int s = 0; s < 8; ++s) t1.add_sample(x, 0, s, sample(x, s), FirstHit{});
    one.merge(t1);

    Film two({.width = 3, .height = 1, .aovs = true, .half_buffers = true, .adaptive = true});
    FilmTile pass0 = two.make_tile(0, 0, 3, 1);
    for (int x = 0; x < 3; ++x)
        for (int s = 0; s < 4; ++s) pass0.add_sample(x, 0, s, sample(x, s), FirstHit{});
    two.merge(pass0);
    FilmTile pass1 = two.make_tile(0, 0, 3, 1);
    for (int x = 0; x < 3; ++x) {
        EXPECT_EQ(pass1.samples(x, 0), 4);  // the next sample's number
        if (x == 1) continue;               // pixel 1 is done after pass 0
        for (int s = 4; s < 8; ++s) pass1.add_sample(x, 0, s, sample(x, s), FirstHit{});
    }
    two.merge(pass1);
    const RenderOutput a = one.develop(), b = two.develop();
    EXPECT_EQ(a.rgba[0], b.rgba[0]);
    EXPECT_EQ(a.rgba[2], b.rgba[2]);
    EXPECT_EQ(b.spp, (std::vector<float>{8.0f, 4.0f, 8.0f}));
    EXPECT_EQ(b.stats.camera_rays, 20u);
}

// The surface split: a pixel whose hits fall on two surfaces (a wall facing +Z, a floor facing +Y)
// keeps each part's share and means, across adaptive passes as in one; without the half-buffers
// there is none.
TEST(Film, SurfaceSplitKeepsEachPartAcrossAdaptivePasses) {
    auto hit = [](int s) {
        return s % 3 == 1 ? hit_at(vec3(0.8f), vec3(0.0f, 1.0f, 0.0f), vec3(0.0f, -1.0f, -2.0f), 2.0f)   // the floor
                          : hit_at(vec3(0.2f), vec3(0.0f, 0.0f, 1.0f), vec3(0.0f, 0.0f, -2.0f), 2.0f);  // the wall
    };
    auto light = [](int s) { return s % 3 == 1 ? vec3(0.5f) : vec3(0.1f * float(s)); };
    Film one({.width = 1, .height = 1, .aovs = true, .half_buffers = true, .adaptive = true});
    FilmTile t = one.make_tile(0, 0, 1, 1);
    for (int s = 0; s < 9; ++s) t.add_sample(0, 0, s, light(s), hit(s));
    one.merge(t);
    Film two({.width = 1, .height = 1, .aovs = true, .half_buffers = true, .adaptive = true});
    for (const auto& [s0, s1] : {std::pair{0, 4}, std::pair{4, 9}}) {
        FilmTile pass = two.make_tile(0, 0, 1, 1);
        for (int s = s0; s < s1; ++s) pass.add_sample(0, 0, s, light(s), hit(s));
        two.merge(pass);
    }
    const RenderOutput a = one.develop(), b = two.develop();
    expect_identical(a, b);
    ASSERT_EQ(a.split.size(), 1u);
    EXPECT_FLOAT_EQ(a.split[0], 3.0f / 9.0f);  // samples 1, 4, 7 on the floor
    EXPECT_EQ(a.split_albedo[1][0], vec3(0.8f));
    EXPECT_EQ(a.split_normal[1][0], vec3(0.0f, 1.0f, 0.0f));
    EXPECT_NEAR(a.split_albedo[0][0].x, 0.2f, 1e-6f);
    EXPECT_NEAR(a.split_reflected[1][0].x, 0.5f, 1e-6f);
    EXPECT_NEAR(a.split_reflected[0][0].x, 0.1f * (0 + 2 + 3 + 5 + 6 + 8) / 6.0f, 1e-6f);
    Film plain({.width = 1, .height = 1, .aovs = true});
    FilmTile p = plain.make_tile(0, 0, 1, 1);
    for (int s = 0; s < 9; ++s) p.add_sample(0, 0, s, light(s), hit(s));
    plain.merge(p);
    EXPECT_TRUE(plain.develop().split.empty());
}

// The stopping rule: a flat region is converged, a noisy pixel keeps itself and its 3x3
// neighbours active, a pixel with only non-finite samples keeps sampling.
TEST(Film, AdaptiveRuleKeepsNoisyPixelsAndTheirNeighbours) {
    Film film({.width = 6, .height = 3, .adaptive = true});
    FilmTile tile = film.make_tile(0, 0, 6, 3);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 6; ++x)
            for (int s = 0; s < 4; ++s) {
                vec3 l(1.0f);
                if (x == 0 && y == 1) l = vec3(s % 2 ? 5.0f : 0.1f);  // even and odd samples disagree
                if (x == 5 && y == 1) l = vec3(std::numeric_limits<float>::quiet_NaN());
                tile.add_sample(x, y, s, l, FirstHit{});
            }
    film.merge(tile);
    const std::vector<uint8_t> active = film.pixels_above_noise(0.05);
    const auto at = [&](int x, int y) { return int(active[size_t(y) * 6 + x]); };
    for (int y = 0; y < 3; ++y) {
        EXPECT_EQ(at(0, y), 1) << y;
        EXPECT_EQ(at(1, y), 1) << y;  // the noisy pixel's neighbours
        EXPECT_EQ(at(2, y), 0) << y;  // flat and converged
        EXPECT_EQ(at(5, y), 1) << y;  // next to the pixel without a finite sample
    }
}

}  // namespace
}  // namespace orbitrace
