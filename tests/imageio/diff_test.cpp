#include "imageio/diff.h"

#include "core/error.h"
#include "imageio/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace orbitrace {
namespace {

Image make(int width, int height, int channels, std::vector<float> pixels) {
    return Image{width, height, channels, std::move(pixels)};
}

TEST(CompareImages, IdenticalImagesHaveZeroError) {
    const Image a = make(2, 2, 3, std::vector<float>(12, 0.5f));
    const DiffStats s = compare_images(a, a, 0.0);
    EXPECT_EQ(s.rmse, 0.0);
    EXPECT_EQ(s.relmse, 0.0);
    EXPECT_EQ(s.mae, 0.0);
    EXPECT_EQ(s.max_error, 0.0);
    EXPECT_EQ(s.pixels_over, 0u);
    EXPECT_EQ(s.width, 2);
    EXPECT_EQ(s.channels, 3);
}

TEST(CompareImages, MetricsMatchTheirDefinitions) {
    // One channel, 2x2; only the bottom-right pixel differs, by 2.
    const Image a = make(2, 2, 1, {0, 1, 2, 3});
    const Image b = make(2, 2, 1, {0, 1, 2, 5});
    const DiffStats s = compare_images(a, b, 1.0);
    EXPECT_DOUBLE_EQ(s.rmse, 1.0);   // sqrt(4 / 4)
    EXPECT_DOUBLE_EQ(s.mae, 0.5);    // 2 / 4
    EXPECT_NEAR(s.relmse, 4.0 / (25.0 + 0.01) / 4.0, 1e-7);
    EXPECT_DOUBLE_EQ(s.max_error, 2.0);
    EXPECT_EQ(s.max_x, 1);
    EXPECT_EQ(s.max_y, 1);
    EXPECT_EQ(s.max_channel, 0);
    EXPECT_EQ(s.pixels_over, 1u);
    EXPECT_DOUBLE_EQ(s.fraction_over, 0.25);
    EXPECT_EQ(compare_images(a, b, 2.0).pixels_over, 0u) << "the threshold is exclusive";
}

TEST(CompareImages, APixelIsCountedOnceWhateverItsChannels) {
    const Image a = make(2, 1, 3, {0, 0, 0, 0, 0, 0});
    const Image b = make(2, 1, 3, {1, 1, 1, 0, 0, 0.5f});
    const DiffStats s = compare_images(a, b, 0.25);
    EXPECT_EQ(s.pixels_over, 2u);
    EXPECT_DOUBLE_EQ(s.fraction_over, 1.0);
    EXPECT_EQ(compare_images(a, b, 0.75).pixels_over, 1u);
    EXPECT_EQ(s.max_x, 0);
}

TEST(CompareImages, NonFiniteValuesAreCountedAndMakeMetricsInfinite) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    const Image a = make(3, 1, 1, {nan, 1, inf});
    const Image b = make(3, 1, 1, {0, 1, 0});
    const DiffStats s = compare_images(a, b, 0.1);
    EXPECT_EQ(s.nonfinite_a, 2u);
    EXPECT_EQ(s.nonfinite_b, 0u);
    for (double metric : {s.rmse, s.relmse, s.mae, s.max_error})
        EXPECT_TRUE(std::isinf(metric)) << "non-finite values must fail every threshold";
}

TEST(CompareImages, EqualInfinitiesAreEqualAndPsnrFollowsItsDefinition) {
    const float inf = std::numeric_limits<float>::infinity();
    const Image depth = make(2, 1, 1, {inf, 2.0f});
    const DiffStats same = compare_images(depth, depth, 0.0);
    EXPECT_EQ(same.rmse, 0.0);
    EXPECT_EQ(same.max_error, 0.0);
    EXPECT_EQ(same.nonfinite_a, 1u);
    EXPECT_EQ(same.nonfinite_mismatch, 0u);
    EXPECT_TRUE(std::isinf(same.psnr) && same.psnr > 0);
    const DiffStats opposite = compare_images(depth, make(2, 1, 1, {-inf, 2.0f}), 0.0);
    EXPECT_TRUE(std::isinf(opposite.rmse));
    EXPECT_EQ(opposite.nonfinite_mismatch, 1u);
    EXPECT_EQ(opposite.pixels_over, 1u);
    // MSE 0.01 -> PSNR 20 dB.
    EXPECT_NEAR(compare_images(make(1, 1, 1, {0.1f}), make(1, 1, 1, {0.0f}), 0.0).psnr, 20.0, 1e-5);
}

TEST(CompareImages, OneNanAmongManyValuesStillFails) {
    // issue 21: OIIO's compare let a single NaN pass under rmse and mae.
    std::vector<float> px(64 * 3, 0.5f);
    const Image clean = make(8, 8, 3, px);
    px[100] = std::numeric_limits<float>::quiet_NaN();
    const DiffStats s = compare_images(make(8, 8, 3, px), clean, 0.0);
    EXPECT_TRUE(std::isinf(s.rmse));
    EXPECT_TRUE(std::isinf(s.mae));
    EXPECT_EQ(s.pixels_over, 1u);
}

TEST(CompareImages, ShapeMismatchThrows) {
    EXPECT_THROW(compare_images(make(1, 1, 1, {0}), make(1, 1, 3, {0, 0, 0}), 0), std::invalid_argument);
    EXPECT_THROW(compare_images(make(2, 1, 1, {0, 0}), make(1, 2, 1, {0, 0}), 0), std::invalid_argument);
}

TEST(WriteDiffPng, BlackWhereEqualBrightAtTheLargestError) {
    test::ScratchDir dir;
    const Image a = make(3, 1, 3, {0.2f, 0.2f, 0.2f, 0.2f, 0.2f, 0.2f, 0.2f, 0.2f, 0.2f});
    const Image b = make(3, 1, 3, {0.2f, 0.2f, 0.2f, 0.2f, 0.3f, 0.2f, 0.2f, 0.2f, 1.2f});
    write_diff_png(dir / "d.png", a, b);
    const Image png = read_image(dir / "d.png");
    ASSERT_EQ(png.width, 3);
    ASSERT_EQ(png.channels, 3);
    for (int c = 0; c < 3; ++c) EXPECT_LT(png.at(0, 0, c), 0.02f);  // inferno(0) is near black
    EXPECT_GT(luminance({png.at(2, 0, 0), png.at(2, 0, 1), png.at(2, 0, 2)}), 0.9f);  // inferno(1)
    const float middle = luminance({png.at(1, 0, 0), png.at(1, 0, 1), png.at(1, 0, 2)});
    EXPECT_GT(middle, 0.0f);
    EXPECT_LT(middle, 0.5f);

    // A fixed scale saturates everything at or above it.
    write_diff_png(dir / "s.png", a, b, 0.1);
    const Image saturated = read_image(dir / "s.png");
    for (int c = 0; c < 3; ++c) EXPECT_EQ(saturated.at(1, 0, c), saturated.at(2, 0, c));
}

TEST(WriteDiffPng, UnwritableFileIsAnInputError) {
    const Image a = make(1, 1, 1, {0});
    EXPECT_THROW(write_diff_png("/nonexistent/dir/d.png", a, a), InputError);
}

}  // namespace
}  // namespace orbitrace
