#include "imageio/preview.h"

#include "core/error.h"
#include "imageio/exr.h"
#include "imageio/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace orbitrace {
namespace {

Image constant(int w, int h, int channels, float v) {
    return Image{w, h, channels, std::vector<float>(size_t(w) * h * channels, v)};
}

TEST(TonemapSrgb, ExposureClampAndTransferCurve) {
    const Image linear{5, 1, 3, {0, 0, 0, 1, 1, 1, 0.18f, 0.18f, 0.18f, 4, 4, 4, 0.002f, 0.5f, 0.09f}};
    const Image d = tonemap_srgb(linear, 0.0);
    ASSERT_EQ(d.channels, 3);
    EXPECT_EQ(d.at(0, 0, 0), 0.0f);
    EXPECT_NEAR(d.at(1, 0, 0), 1.0f, 1e-6f);
    EXPECT_NEAR(d.at(2, 0, 0), 0.4614f, 1e-4f);  // middle grey
    EXPECT_NEAR(d.at(3, 0, 0), 1.0f, 1e-6f);     // clipped
    EXPECT_NEAR(d.at(4, 0, 0), 0.002f * 12.92f, 1e-6f);  // linear toe
    // +1 EV doubles the linear value first: 0.09 shows like 0.18.
    EXPECT_NEAR(tonemap_srgb(linear, 1.0).at(4, 0, 2), d.at(2, 0, 0), 1e-6f);
    EXPECT_NEAR(tonemap_srgb(linear, -2.0).at(3, 0, 1), 1.0f, 1e-6f);  // 4 * 2^-2 = 1
}

TEST(TonemapSrgb, GreyAlphaAndNan) {
    const Image grey_alpha{1, 1, 2, {0.18f, 0.5f}};
    const Image d = tonemap_srgb(grey_alpha, 0.0);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(d.at(0, 0, c), 0.4614f, 1e-4f);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const Image n = tonemap_srgb(Image{1, 1, 4, {0.5f, nan, 0.5f, 1.0f}}, 0.0);
    EXPECT_EQ(n.at(0, 0, 0), 1.0f);
    EXPECT_EQ(n.at(0, 0, 1), 0.0f);
    EXPECT_EQ(n.at(0, 0, 2), 1.0f);
}

TEST(ResizeToWidth, KeepsAspectAndConstantValues) {
    const Image small = resize_to_width(constant(8, 4, 3, 0.25f), 4);
    EXPECT_EQ(small.width, 4);
    EXPECT_EQ(small.height, 2);
    for (float v : small.pixels) EXPECT_NEAR(v, 0.25f, 1e-6f);
    EXPECT_EQ(resize_to_width(constant(100, 1, 1, 1.0f), 10).height, 1);
}

TEST(ContactSheet, GridSizeCellsAndLabels) {
    std::vector<ContactSheetCell> cells;
    for (int i = 0; i < 5; ++i) cells.push_back({i * 10, constant(4, 2, 3, 0.2f * i)});
    const Image sheet = make_contact_sheet(cells, {});
    // ceil(sqrt(5)) = 3 columns, 2 rows; padding 4; labels add 14 pixels below each row.
    EXPECT_EQ(sheet.width, 3 * 4 + 4 * 4);
    EXPECT_EQ(sheet.height, 2 * (2 + 14) + 3 * 4);
    EXPECT_FLOAT_EQ(sheet.at(0, 0, 0), 0.1f);  // background
    EXPECT_FLOAT_EQ(sheet.at(4, 4, 0), 0.0f);  // cell 0
    EXPECT_FLOAT_EQ(sheet.at(4 + 2 * 8, 4, 0), 0.4f);  // cell 2, first row
    EXPECT_FLOAT_EQ(sheet.at(4 + 8, 4 + 2 + 14 + 4, 0), 0.8f);  // cell 4, second row
    int label_pixels = 0;
    for (int y = 4 + 2; y < 4 + 2 + 14; ++y)
        for (int x = 4; x < 8 + 4; ++x) label_pixels += sheet.at(x, y, 0) == 0.9f;
    EXPECT_GT(label_pixels, 0) << "frame number 0 drawn under the first cell";

    const Image plain = make_contact_sheet(cells, {.columns = 5, .padding = 0, .labels = false});
    EXPECT_EQ(plain.width, 20);
    EXPECT_EQ(plain.height, 2);
}

TEST(WritePng, ReadableAnd8Bit) {
    test::ScratchDir dir;
    write_png(dir / "p.png", Image{2, 1, 3, {0, 0.5f, 1, 1, 1, 1}});
    auto in = OIIO::ImageInput::open((dir / "p.png").string());
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().format, OIIO::TypeDesc::UINT8);
    const Image back = read_image(dir / "p.png");
    EXPECT_NEAR(back.at(0, 0, 1), 128.0f / 255.0f, 1e-6f);
    EXPECT_THROW(write_png("/nonexistent/dir/p.png", back), InputError);
}

TEST(GifWriter, FramesAndRate) {
    test::ScratchDir dir;
    GifWriter gif(dir / "a.gif", 8, 4, 3, 10.0);
    for (int i = 0; i < 3; ++i) gif.add_frame(constant(8, 4, 3, 0.5f * i));
    gif.close();
    auto in = OIIO::ImageInput::open((dir / "a.gif").string());
    ASSERT_TRUE(in) << OIIO::geterror();
    int subimages = 1;
    while (in->seek_subimage(subimages, 0)) ++subimages;
    EXPECT_EQ(subimages, 3);
    in->seek_subimage(0, 0);
    EXPECT_EQ(in->spec().width, 8);
    const OIIO::ParamValue* fps = in->spec().find_attribute("FramesPerSecond");
    ASSERT_NE(fps, nullptr);
    ASSERT_EQ(fps->type(), OIIO::TypeRational);
    const int* rate = static_cast<const int*>(fps->data());
    EXPECT_NEAR(double(rate[0]) / rate[1], 10.0, 1e-9);
    // The last frame is white.
    in->seek_subimage(2, 0);
    std::vector<uint8_t> px(size_t(in->spec().image_pixels()) * in->spec().nchannels);
    ASSERT_TRUE(in->read_image(2, 0, 0, in->spec().nchannels, OIIO::TypeDesc::UINT8, px.data()));
    EXPECT_EQ(px[0], 255);
}

TEST(ReadPreviewFrame, ExrMainLayerAndGreyPng) {
    test::ScratchDir dir;
    ExrImage exr;
    exr.width = 1;
    exr.height = 1;
    exr.layers.push_back({"albedo", {"R", "G", "B"}, {9, 9, 9}});
    exr.layers.push_back({"", {"R", "G", "B", "A"}, {0.1f, 0.2f, 0.3f, 1}});
    write_exr(dir / "f.exr", exr, ExrPixelType::float32, ExrCompression::zip);
    const Image rgb = read_preview_frame(dir / "f.exr");
    EXPECT_EQ(rgb.channels, 3);
    EXPECT_EQ(rgb.pixels, (std::vector<float>{0.1f, 0.2f, 0.3f}));

    test::write_with_oiio(dir / "g.png", 1, 1, 1, {1.0f});
    EXPECT_EQ(read_preview_frame(dir / "g.png").pixels, (std::vector<float>{1, 1, 1}));
    EXPECT_THROW(read_preview_frame(dir / "missing.exr"), InputError);
}

// A 1 x 16384 frame scaled to a 4096-wide thumbnail would be 67 M pixels high (issue 21): the
// thumbnail keeps the aspect within the 16384 px side limit instead.
TEST(ResizeToWidth, TallFramesStayWithinTheSideLimit) {
    const Image tall{1, 16384, 3, std::vector<float>(16384 * 3, 0.5f)};
    const Image t = resize_to_width(tall, 4096);
    EXPECT_EQ(t.height, 16384);
    EXPECT_EQ(t.width, 1);
    const Image wide{64, 32, 3, std::vector<float>(64 * 32 * 3, 0.5f)};
    const Image w = resize_to_width(wide, 16);
    EXPECT_EQ(w.width, 16);
    EXPECT_EQ(w.height, 8);
}

}  // namespace
}  // namespace orbitrace
