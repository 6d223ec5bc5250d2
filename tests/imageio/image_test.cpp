#include "imageio/image.h"
#include "imageio/texture_image.h"

#include "core/error.h"
#include "imageio/test_util.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

namespace orbitrace {
namespace {

using test::ScratchDir;
using test::write_with_oiio;
using ::testing::HasSubstr;

// A 4x3 gradient whose 8-bit values are all distinct and exactly representable as v / 255.
std::vector<float> gradient(int width, int height, int channels) {
    std::vector<float> px(size_t(width) * height * channels);
    for (size_t i = 0; i < px.size(); ++i) px[i] = float((i * 37 + 11) % 256) / 255.0f;
    return px;
}

void expect_pixels_near(const Image& image, const std::vector<float>& expected, float tolerance) {
    ASSERT_EQ(image.pixels.size(), expected.size());
    for (size_t i = 0; i < expected.size(); ++i)
        ASSERT_NEAR(image.pixels[i], expected[i], tolerance) << "at value " << i;
}

TEST(ReadImage, Png8BitIsValueOver255AndAlphaIsNotPremultiplied) {
    ScratchDir dir;
    const auto px = gradient(4, 3, 4);
    write_with_oiio(dir / "t.png", 4, 3, 4, px);
    const Image image = read_image(dir / "t.png");
    EXPECT_EQ(image.width, 4);
    EXPECT_EQ(image.height, 3);
    EXPECT_EQ(image.channels, 4);
    // 1e-6: OIIO scales by a rounded 1/255; premultiplied alpha would be off by up to 0.5.
    expect_pixels_near(image, px, 1e-6f);
}

TEST(ReadImage, Png16BitIsValueOver65535) {
    ScratchDir dir;
    std::vector<float> px = {0.0f, 1.0f, 1234.0f / 65535.0f, 40000.0f / 65535.0f};
    write_with_oiio(dir / "t16.png", 2, 2, 1, px, OIIO::TypeDesc::UINT16);
    const Image image = read_image(dir / "t16.png");
    EXPECT_EQ(image.channels, 1);
    expect_pixels_near(image, px, 1e-7f);
}

TEST(ReadImage, TopRowFirst) {
    ScratchDir dir;
    // Top row black, bottom row white.
    write_with_oiio(dir / "rows.png", 2, 2, 1, {0, 0, 1, 1});
    const Image image = read_image(dir / "rows.png");
    EXPECT_EQ(image.at(1, 0, 0), 0.0f);
    EXPECT_EQ(image.at(0, 1, 0), 1.0f);
}

TEST(ReadImage, JpegIsCloseToWhatWasWritten) {
    ScratchDir dir;
    // Flat colour: JPEG is lossy but reproduces a constant 8x8 block almost exactly.
    std::vector<float> px;
    for (int i = 0; i < 16 * 16; ++i) px.insert(px.end(), {200 / 255.f, 100 / 255.f, 50 / 255.f});
    write_with_oiio(dir / "t.jpg", 16, 16, 3, px);
    const Image image = read_image(dir / "t.jpg");
    EXPECT_EQ(image.width, 16);
    EXPECT_EQ(image.channels, 3);
    expect_pixels_near(image, px, 3.0f / 255.0f);
}

TEST(ReadImage, ExrFloatIsExactAndHdrWithinRgbePrecision) {
    ScratchDir dir;
    const std::vector<float> px = {0.0f, 0.125f, 3.5f, 1e-3f, 17.25f, 0.75f};
    write_with_oiio(dir / "t.exr", 2, 1, 3, px, OIIO::TypeDesc::FLOAT);
    expect_pixels_near(read_image(dir / "t.exr"), px, 0.0f);

    // RGBE shares one exponent per pixel: 8 mantissa bits relative to the largest channel.
    write_with_oiio(dir / "t.hdr", 2, 1, 3, px, OIIO::TypeDesc::FLOAT);
    const Image hdr = read_image(dir / "t.hdr");
    ASSERT_EQ(hdr.pixels.size(), px.size());
    for (int p = 0; p < 2; ++p) {
        const float largest = std::max({px[p * 3], px[p * 3 + 1], px[p * 3 + 2]});
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(hdr.pixels[p * 3 + c], px[p * 3 + c], largest / 128.0f);
    }
}

TEST(ReadImageMemory, PngJpegExrHdrMatchTheFileReader) {
    ScratchDir dir;
    const auto px = gradient(8, 8, 3);
    for (const char* ext : {"png", "jpg", "exr", "hdr", "tif", "webp"}) {
        SCOPED_TRACE(ext);
        const auto file = dir / (std::string("m.") + ext);
        write_with_oiio(file, 8, 8, 3, px,
                        std::string(ext) == "exr" ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::UINT8);
        const Image from_file = read_image(file);
        // Named like a glTF buffer view: no extension, so the format comes from the bytes.
        const Image from_memory = read_image_memory(test::file_bytes(file), "scene.gltf:/images/0");
        EXPECT_EQ(from_memory.width, from_file.width);
        EXPECT_EQ(from_memory.height, from_file.height);
        EXPECT_EQ(from_memory.channels, from_file.channels);
        EXPECT_EQ(from_memory.pixels, from_file.pixels);
    }
}

// 8-bit textures (read_texture_memory: RGBA8 in 4 x 4 blocks, decoded a strip of native rows at
// a time) hold exactly what the float reader gives, times 255, expanded to RGBA: every channel
// count, formats with and without an IOProxy (SGI goes through a temporary file), a tiled TIFF
// (no native scanlines), sizes with partial blocks and more rows than one strip.
TEST(ReadTextureMemory, EightBitTexelsAreTheImageReadersInTheirBlocks) {
    ScratchDir dir;
    struct Case { const char* ext; int channels; int tile; };
    for (const Case c : {Case{"png", 1, 0}, {"png", 2, 0}, {"png", 3, 0}, {"png", 4, 0}, {"jpg", 1, 0}, {"jpg", 3, 0},
                         {"tif", 3, 0}, {"tif", 4, 16}, {"sgi", 3, 0}, {"bmp", 3, 0}, {"tga", 4, 0}}) {
        const int w = 37, h = 70;
        std::string name = "t";  // built piecewise: GCC 12's false -Wrestrict on "literal" + std::string
        name += std::to_string(c.channels) + "_" + std::to_string(c.tile) + "." + c.ext;
        SCOPED_TRACE(name);
        const auto file = dir / name;
        const auto px = gradient(w, h, c.channels);
        if (c.tile) {
            auto out = OIIO::ImageOutput::create(file.string());
            ASSERT_TRUE(out);
            OIIO::ImageSpec spec(w, h, c.channels, OIIO::TypeDesc::UINT8);
            spec.tile_width = spec.tile_height = c.tile;
            spec.attribute("oiio:UnassociatedAlpha", 1);
            ASSERT_TRUE(out->open(file.string(), spec)) << out->geterror();
            ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px.data())) << out->geterror();
            ASSERT_TRUE(out->close());
        } else {
            write_with_oiio(file, w, h, c.channels, px);
        }
        const Image image = read_image(file);
        const TextureImage texture = read_texture_memory(test::file_bytes(file), name);  // formats without a magic number go by the name
        ASSERT_TRUE(texture.rgba8) << "an 8-bit source stays 8-bit";
        ASSERT_EQ(texture.width, w);
        ASSERT_EQ(texture.height, h);
        ASSERT_EQ(texture.source_channels, image.channels);
        const int nc = image.channels;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const float* v = image.pixels.data() + (size_t(y) * w + x) * size_t(nc);
                const auto code = [&](int ch) { return int(std::lround(v[ch] * 255.0f)); };
                const int want[4] = {code(0), code(nc >= 3 ? 1 : 0), code(nc >= 3 ? 2 : 0),
                                     nc == 2 ? code(1) : nc == 4 ? code(3) : 255};
                const uint8_t* got = texture.rgba8.get() + 4 * tiled_texel_index(x, y, w);
                for (int ch = 0; ch < 4; ++ch) ASSERT_EQ(int(got[ch]), want[ch]) << x << "," << y << " channel " << ch;
            }
    }
}

// EXR files are read through OpenEXR (no plugin load for `--env map.exr`) when the main layer is
// R, G, B (A) or Y; other channel sets go to OpenImageIO. Either way the pixels are OpenImageIO's.
TEST(ReadImage, ExrThroughOpenExrGivesOpenImageIosPixels) {
    ScratchDir dir;
    for (const int channels : {1, 2, 3, 4})
        for (const OIIO::TypeDesc type : {OIIO::TypeDesc::HALF, OIIO::TypeDesc::FLOAT}) {
            SCOPED_TRACE(std::to_string(channels) + " channels, " + type.c_str());
            std::string name = "c";  // built piecewise: GCC 12's false -Wrestrict on "literal" + std::string
            name += std::to_string(channels) + type.c_str() + ".exr";
            const auto file = dir / name;
            const auto px = gradient(5, 3, channels);
            write_with_oiio(file, 5, 3, channels, px, type);
            const Image from_file = read_image(file);
            const Image through_oiio = read_image_memory(test::file_bytes(file), "scene.gltf:/images/0");
            EXPECT_EQ(from_file.width, 5);
            EXPECT_EQ(from_file.height, 3);
            EXPECT_EQ(from_file.channels, channels);
            EXPECT_EQ(from_file.channels, through_oiio.channels);
            EXPECT_EQ(from_file.pixels, through_oiio.pixels);
            if (type == OIIO::TypeDesc::FLOAT) expect_pixels_near(from_file, px, 0.0f);
        }
    // A damaged EXR names the file.
    const auto bytes = test::file_bytes(dir / "c3float.exr");
    std::ofstream(dir / "cut.exr", std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), 40);
    EXPECT_THAT([&] { read_image(dir / "cut.exr"); },
                ::testing::ThrowsMessage<InputError>(HasSubstr((dir / "cut.exr").string())));
}

TEST(ReadImageMemory, FormatWithoutIoProxyGoesThroughARemovedTempFile) {
    ScratchDir dir;
    ScratchDir tmp;  // TMPDIR for the code under test, to see what it leaves behind
    const auto px = gradient(5, 4, 3);
    write_with_oiio(dir / "t.sgi", 5, 4, 3, px);  // OIIO 2.4's SGI reader has no IOProxy
    const auto bytes = test::file_bytes(dir / "t.sgi");

    const char* old_tmpdir = std::getenv("TMPDIR");
    const std::string saved = old_tmpdir ? old_tmpdir : "";
    setenv("TMPDIR", tmp.path().c_str(), 1);
    Image image;
    EXPECT_NO_THROW(image = read_image_memory(bytes, "texture.sgi"));
    EXPECT_TRUE(test::list_dir(tmp.path()).empty());
    EXPECT_THROW(read_image_memory(std::vector<uint8_t>(100, 7), "junk.sgi"), InputError);
    EXPECT_TRUE(test::list_dir(tmp.path()).empty());
    if (old_tmpdir) setenv("TMPDIR", saved.c_str(), 1); else unsetenv("TMPDIR");

    expect_pixels_near(image, px, 1e-6f);
}

TEST(ReadImage, RealGltfTextures) {
    const std::filesystem::path samples = std::filesystem::path(ORBITRACE_TEST_MODELS_DIR);
    const auto png = samples / "AnimatedCube/AnimatedCube_BaseColor.png";
    const auto jpg = samples / "AlphaBlendModeTest/MatBed_occlusionRoughnessMetallic.jpg";
    for (const auto& file : {png, jpg}) {
        SCOPED_TRACE(file.string());
        auto in = OIIO::ImageInput::open(file.string());
        ASSERT_TRUE(in);
        const Image image = read_image(file);
        EXPECT_EQ(image.width, in->spec().width);
        EXPECT_EQ(image.height, in->spec().height);
        EXPECT_EQ(image.channels, in->spec().nchannels);
        const auto [lo, hi] = std::minmax_element(image.pixels.begin(), image.pixels.end());
        EXPECT_GE(*lo, 0.0f);
        EXPECT_LE(*hi, 1.0f);
        EXPECT_LT(*lo, *hi);
        EXPECT_EQ(read_image_memory(test::file_bytes(file), file.filename().string()).pixels,
                  image.pixels);
    }
}

TEST(ReadImageErrors, MissingFileIsNamed) {
    try {
        read_image("/nonexistent/dir/brick.png");
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_STREQ(e.what(), "/nonexistent/dir/brick.png: image file does not exist");
    }
}

TEST(ReadImageErrors, UndecodableFileAndBufferAreNamed) {
    ScratchDir dir;
    { std::ofstream(dir / "bad.png") << "this is not a png"; }
    try {
        read_image(dir / "bad.png");
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_THAT(e.what(), HasSubstr((dir / "bad.png").string() + ": cannot read image"));
    }
    // Truncated PNG: right magic, missing body.
    std::vector<uint8_t> truncated = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0};
    try {
        read_image_memory(truncated, "scene.gltf:/images/3");
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_THAT(e.what(), HasSubstr("scene.gltf:/images/3: cannot decode image"));
    }
    EXPECT_THROW(read_image_memory({}, "empty"), InputError);
    EXPECT_THROW(read_image(dir.path()), InputError);  // a folder
}

}  // namespace
}  // namespace orbitrace
