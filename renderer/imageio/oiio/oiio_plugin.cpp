// liborbitrace_oiio.so: every use of OpenImageIO, loaded on first use (imageio/oiio_plugin.h
// says why and how it is found). Decoding of textures and non-EXR images, the filtered resize of
// previews, PNG and animated GIF writing, and the false-colour diff map. Functions report what
// they caught through OiioStatus instead of throwing across the dlopen boundary.
#include "imageio/oiio_plugin.h"

#include "core/error.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string_view>
#include <vector>

namespace orbitrace {
namespace {


// Hints that keep the decoded numbers as stored. OIIO premultiplies PNG / TIFF / GIF alpha by
// default, which would change the colour of every partly transparent texel.
OIIO::ImageSpec read_config() {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    return config;
}

// Throws unless the header declares a 2D image within the limits of image.h.
void check_shape(const OIIO::ImageSpec& spec, const std::string& where) {
    if (spec.width <= 0 || spec.height <= 0 || spec.depth != 1 || spec.nchannels <= 0)
        throw input_error(where, "unsupported image shape", "a 2D image with channels",
                          std::to_string(spec.width) + "x" + std::to_string(spec.height) + "x" +
                              std::to_string(spec.depth) + " with " +
                              std::to_string(spec.nchannels) + " channels");
    const int64_t texels = int64_t(spec.width) * spec.height;
    if (spec.width > kMaxImageSide || spec.height > kMaxImageSide || texels > kMaxImageTexels ||
        texels * spec.nchannels > kMaxImageValues) {
        const std::string found = std::to_string(spec.width) + " x " + std::to_string(spec.height) +
                                  " pixels of " + std::to_string(spec.nchannels) + " channels";
        throw ImageTooLarge(input_error(where, "image too large to decode",
                                        "at most " + std::to_string(kMaxImageSide) +
                                            " pixels a side, 16384 x 8192 pixels and 2^29 values",
                                        found)
                                .what());
    }
}

Image read_opened(OIIO::ImageInput& in, const std::string& where) {
    const OIIO::ImageSpec& spec = in.spec();
    check_shape(spec, where);
    Image image{spec.width, spec.height, spec.nchannels, {}};
    image.pixels.resize(size_t(spec.width) * spec.height * spec.nchannels);
    // Subimage 0, MIP level 0; integer formats are normalised by OIIO (8-bit v -> v / 255).
    if (!in.read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data()))
        throw input_error(where, "cannot decode image: " + in.geterror());
    return image;
}

// The channels a source of nc < 4 channels lacks, filled in n RGBA texels whose first nc
// channels were read.
template <class T>
void expand_to_rgba(T* p, size_t n, int nc, T one) {
    switch (nc) {
        case 1:
            for (size_t i = 0; i < n; ++i, p += 4) p[1] = p[2] = p[0], p[3] = one;
            break;
        case 2:
            for (size_t i = 0; i < n; ++i, p += 4) p[3] = p[1], p[1] = p[2] = p[0];
            break;
        case 3:
            for (size_t i = 0; i < n; ++i, p += 4) p[3] = one;
            break;
        default:
            break;
    }
}

// Channels 0..min(n, 4) read straight into RGBA storage (OIIO writes with a 4-texel stride),
// then the channels the source lacks filled in: every texel is written once, nothing zeroed.
std::shared_ptr<float[]> read_rgba32f(OIIO::ImageInput& in, const std::string& where) {
    const OIIO::ImageSpec& spec = in.spec();
    const size_t n = size_t(spec.width) * size_t(spec.height);
    const std::shared_ptr<uint8_t[]> storage = allocate_texels(n * 4 * sizeof(float));
    std::shared_ptr<float[]> rgba(storage, reinterpret_cast<float*>(storage.get()));
    const int nc = std::min(spec.nchannels, 4);
    if (!in.read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, rgba.get(), OIIO::stride_t(4 * sizeof(float))))
        throw input_error(where, "cannot decode image: " + in.geterror());
    expand_to_rgba(rgba.get(), n, nc, 1.0f);
    return rgba;
}

// 8-bit images decoded a strip of rows at a time, as stored, into a buffer that stays in cache
// and from there expanded to RGBA in their 4 x 4 blocks (texture_image.h) in one pass: no
// whole-image row-major copy to allocate, fault in and re-lay out (a quarter of a textured
// scene's load CPU went to that). The strip is read with read_native_scanlines: OIIO 2.4's
// read_scanlines allocates a 64 MB conversion buffer on every call, even when it converts
// nothing, faults in what it uses of it, copies from it and unmaps it (2,500 times for the
// courtyard of docs/performance.md).
std::shared_ptr<uint8_t[]> read_rgba8_tiled(OIIO::ImageInput& in, const std::string& where) {
    const OIIO::ImageSpec& spec = in.spec();
    const int stride = spec.nchannels, nc = std::min(stride, 4);
    std::shared_ptr<uint8_t[]> tiled = allocate_texels(tiled_rgba8_bytes(spec.width, spec.height));
    const size_t row_bytes = size_t(spec.width) * size_t(stride);
    auto tile = [&](const uint8_t* rows, int y, int count) {
        for (int r = 0; r < count; r += 4)
            tile_rows_to_rgba8(rows + size_t(r) * row_bytes, nc, stride, y + r, std::min(4, count - r), spec.width, tiled.get());
    };
    if (spec.tile_width > 0) {
        // A tiled file (TIFF) has no native scanlines, and OIIO 2.4.7's read_scanlines divides by
        // zero on one (SIGFPE: a texture could kill the process); read_image reads its tiles.
        std::vector<uint8_t> whole(row_bytes * size_t(spec.height));
        if (!in.read_image(0, 0, 0, stride, OIIO::TypeDesc::UINT8, whole.data()))
            throw input_error(where, "cannot decode image: " + in.geterror());
        tile(whole.data(), 0, spec.height);
        return tiled;
    }
    constexpr int kStripRows = 32;  // a multiple of 4; 192 KB at 2048 RGB texels a row
    // Kept between images (no fresh pages to fault in), up to 1 MB: a strip of a stranger's image
    // of many channels may be far larger, and is freed after it.
    constexpr size_t kKeptStrip = size_t(1) << 20;
    thread_local std::vector<uint8_t> kept;
    std::vector<uint8_t> own;
    const size_t strip_bytes = row_bytes * size_t(std::min(kStripRows, spec.height));
    std::vector<uint8_t>& strip = strip_bytes <= kKeptStrip ? kept : own;
    if (strip.size() < strip_bytes) strip.resize(strip_bytes);
    for (int y = 0; y < spec.height; y += kStripRows) {
        const int rows = std::min(kStripRows, spec.height - y);
        if (!in.read_native_scanlines(0, 0, spec.y + y, spec.y + y + rows, 0, strip.data()))
            throw input_error(where, "cannot decode image: " + in.geterror());
        tile(strip.data(), y, rows);
    }
    return tiled;
}

TextureImage read_opened_texture(OIIO::ImageInput& in, const std::string& where) {
    const OIIO::ImageSpec& spec = in.spec();
    check_shape(spec, where);
    TextureImage image{spec.width, spec.height, spec.nchannels, {}, {}};
    // Integer formats are normalised by OIIO (8-bit v -> v / 255, 16-bit v -> v / 65535).
    // Native 8-bit texels, the same type in every channel (read_rgba8_tiled reads them as stored).
    if (spec.format == OIIO::TypeDesc::UINT8 && spec.channelformats.empty())
        image.rgba8 = read_rgba8_tiled(in, where);
    else
        image.rgba32f = read_rgba32f(in, where);
    return image;
}

// Format names OIIO registers, recognised from the first bytes, so that memory buffers named
// after a glTF bufferView (no extension) still find their reader.
std::string sniff_format(std::span<const uint8_t> b) {
    using namespace std::string_view_literals;  // the magic numbers contain NUL bytes
    auto starts = [&](std::string_view magic) {
        return b.size() >= magic.size() &&
               std::memcmp(b.data(), magic.data(), magic.size()) == 0;
    };
    if (starts("\x89PNG\r\n\x1a\n"sv)) return "png";
    if (starts("\xff\xd8\xff"sv)) return "jpeg";
    if (starts("\x76\x2f\x31\x01"sv)) return "openexr";
    if (starts("#?RADIANCE"sv) || starts("#?RGBE"sv)) return "hdr";
    if (starts("II*\0"sv) || starts("MM\0*"sv)) return "tiff";
    if (starts("GIF87a"sv) || starts("GIF89a"sv)) return "gif";
    if (starts("BM"sv)) return "bmp";
    if (starts("DDS "sv)) return "dds";
    if (starts("8BPS"sv)) return "psd";
    if (b.size() >= 12 && starts("RIFF"sv) && std::memcmp(b.data() + 8, "WEBP", 4) == 0)
        return "webp";
    return {};
}

// A private temporary copy of an in-memory image, for readers without IOProxy support.
class TempFile {
public:
    TempFile(std::span<const uint8_t> bytes, const std::string& extension,
             const std::string& where) {
        std::string tmpl = (std::filesystem::temp_directory_path() / "orbitrace-image-XXXXXX")
                               .string() + extension;
        const int fd = mkstemps(tmpl.data(), int(extension.size()));
        if (fd < 0)
            throw input_error(where, std::string("cannot create a temporary file: ") +
                                         std::strerror(errno));
        m_path = tmpl;
        size_t done = 0;
        while (done < bytes.size()) {
            const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) {
                const int err = errno;
                ::close(fd);
                std::filesystem::remove(m_path);
                throw input_error(where, std::string("cannot write a temporary file: ") +
                                             std::strerror(err));
            }
            done += size_t(n);
        }
        ::close(fd);
    }
    ~TempFile() {
        std::error_code ignored;
        std::filesystem::remove(m_path, ignored);
    }
    TempFile(const TempFile&) = delete;
    TempFile& operator=(const TempFile&) = delete;
    const std::filesystem::path& path() const { return m_path; }

private:
    std::filesystem::path m_path;
};

// Opens an encoded image held in memory and returns read(reader, name).
template <class Read>
auto read_memory(std::span<const uint8_t> bytes, const std::string& name, Read read) {
    if (bytes.empty()) throw input_error(name, "cannot decode image: the data is empty");
    std::string format = sniff_format(bytes);
    const std::string extension = std::filesystem::path(name).extension().string();
    if (format.empty() && extension.size() > 1) format = extension.substr(1);

    // Declared before the reader so that it outlives it, even when an exception unwinds both.
    OIIO::Filesystem::IOMemReader memory(bytes.data(), bytes.size());
    std::unique_ptr<OIIO::ImageInput> in;
    if (!format.empty()) in = OIIO::ImageInput::create(format);
    // OIIO 2.4's ImageInput::open(name, config, proxy) ignores the proxy and looks for a file
    // called `name`; creating the reader, handing it the proxy and then opening works.
    if (in && in->supports("ioproxy")) {
        if (!in->set_ioproxy(&memory))
            throw input_error(name, "cannot decode image: " + in->geterror());
        OIIO::ImageSpec spec;
        if (!in->open(name, spec, read_config()))
            throw input_error(name, "cannot decode image: " + in->geterror());
        auto image = read(*in, name);
        in->close();
        return image;
    }
    // Unknown or proxy-less format (SGI, ICO, ...): OIIO opens real files by trying every reader.
    TempFile temp(bytes, extension, name);
    const OIIO::ImageSpec config = read_config();
    in = OIIO::ImageInput::open(temp.path().string(), &config);
    if (!in) {
        // Name the caller's buffer, not our temporary file.
        std::string why = OIIO::geterror();
        for (size_t at; (at = why.find(temp.path().string())) != std::string::npos;)
            why.replace(at, temp.path().string().size(), name);
        throw input_error(name, "cannot decode image: " + why);
    }
    auto image = read(*in, name);
    in->close();
    return image;
}


// Runs body() and records what it threw, most specific type first.
template <class Body>
void guarded(OiioStatus& status, Body body) {
    try {
        body();
    } catch (const ImageTooLarge& e) {
        status = {OiioStatus::kImageTooLarge, e.what()};
    } catch (const InputError& e) {
        status = {OiioStatus::kInputError, e.what()};
    } catch (const std::invalid_argument& e) {
        status = {OiioStatus::kInvalidArgument, e.what()};
    } catch (const std::exception& e) {
        status = {OiioStatus::kRuntimeError, e.what()};
    }
}

// Wraps the pixels without copying; OIIO only reads them here.
OIIO::ImageBuf wrap(const Image& image) {
    const OIIO::ImageSpec spec(image.width, image.height, image.channels, OIIO::TypeDesc::FLOAT);
    return OIIO::ImageBuf(spec, const_cast<float*>(image.pixels.data()));
}

void read_image_file(const std::filesystem::path& file, Image& out, OiioStatus& status) {
    guarded(status, [&] {
        const std::string where = file.string();
        const OIIO::ImageSpec config = read_config();
        std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(where, &config);
        if (!in) throw input_error(where, "cannot read image: " + OIIO::geterror());
        out = read_opened(*in, where);
    });
}

void read_image_bytes(std::span<const uint8_t> bytes, const std::string& name, Image& out,
                      OiioStatus& status) {
    guarded(status, [&] { out = read_memory(bytes, name, read_opened); });
}

void read_texture_bytes(std::span<const uint8_t> bytes, const std::string& name,
                        TextureImage& out, OiioStatus& status) {
    guarded(status, [&] { out = read_memory(bytes, name, read_opened_texture); });
}

void resize(const Image& image, int width, int height, Image& out, OiioStatus& status) {
    guarded(status, [&] {
        const OIIO::ROI roi(0, width, 0, height, 0, 1, 0, image.channels);
        const OIIO::ImageBuf resized = OIIO::ImageBufAlgo::resize(wrap(image), "", 0.0f, roi);
        if (resized.has_error()) throw std::runtime_error("resize_to_width: " + resized.geterror());
        out = Image{width, height, image.channels,
                    std::vector<float>(size_t(width) * height * image.channels)};
        resized.get_pixels(roi, OIIO::TypeDesc::FLOAT, out.pixels.data());
    });
}

void write_png(const std::filesystem::path& file, const Image& display, OiioStatus& status) {
    guarded(status, [&] {
        OIIO::ImageBuf buf = wrap(display);
        buf.specmod().attribute("oiio:ColorSpace", "sRGB");
        if (!buf.write(file.string(), OIIO::TypeDesc::UINT8))
            throw input_error(file.string(), "cannot write PNG: " + buf.geterror());
    });
}

void write_diff_png(const std::filesystem::path& file, const Image& a, const Image& b,
                    double scale, OiioStatus& status) {
    guarded(status, [&] {
        namespace IBA = OIIO::ImageBufAlgo;
        const OIIO::ImageBuf error = IBA::maxchan(IBA::absdiff(wrap(a), wrap(b)));
        if (scale <= 0) {
            const auto s = IBA::computePixelStats(error);
            scale = s.max.empty() ? 0.0 : s.max[0];
        }
        // All-equal images give an all-black map rather than a division by zero.
        const float inv_scale = scale > 0 && std::isfinite(scale) ? float(1.0 / scale) : 0.0f;
        OIIO::ImageBuf normalised = IBA::clamp(IBA::mul(error, inv_scale), 0.0f, 1.0f);
        const OIIO::ImageBuf ramp = IBA::color_map(normalised, 0, "inferno");
        if (ramp.has_error()) throw std::runtime_error("write_diff_png: " + ramp.geterror());
        if (!ramp.write(file.string(), OIIO::TypeDesc::UINT8))
            throw input_error(file.string(), "cannot write diff image: " + ramp.geterror());
    });
}

struct Gif {
    std::filesystem::path file;
    std::unique_ptr<OIIO::ImageOutput> out;
    OIIO::ImageSpec spec;
    int written = 0;
    bool closed = false;

    [[noreturn]] void fail(const std::string& what) {
        const std::string why = out ? out->geterror() : OIIO::geterror();
        throw input_error(file.string(), what + (why.empty() ? "" : ": " + why));
    }
};

void* gif_open(const std::filesystem::path& file, int width, int height, int frame_count,
               double fps, OiioStatus& status) {
    auto g = std::make_unique<Gif>();
    guarded(status, [&] {
        g->file = file;
        g->out = OIIO::ImageOutput::create("gif");
        if (!g->out) g->fail("cannot create a GIF writer");
        g->spec = OIIO::ImageSpec(width, height, 3, OIIO::TypeDesc::UINT8);
        // OIIO turns FramesPerSecond (a rational) into the per-frame delay in centiseconds.
        const int rate[2] = {int(std::lround(fps * 100.0)), 100};
        g->spec.attribute("FramesPerSecond", OIIO::TypeRational, rate);
        g->spec.attribute("oiio:LoopCount", 0);  // loop forever
        const std::vector<OIIO::ImageSpec> specs(size_t(frame_count), g->spec);
        if (!g->out->open(file.string(), frame_count, specs.data())) g->fail("cannot write GIF");
    });
    return status.kind == OiioStatus::kOk ? g.release() : nullptr;
}

void gif_add_frame(void* handle, const Image& display, OiioStatus& status) {
    guarded(status, [&] {
        Gif& g = *static_cast<Gif*>(handle);
        if (g.written > 0 && !g.out->open(g.file.string(), g.spec, OIIO::ImageOutput::AppendSubimage))
            g.fail("cannot append a GIF frame");
        if (!g.out->write_image(OIIO::TypeDesc::FLOAT, display.pixels.data()))
            g.fail("cannot write a GIF frame");
        ++g.written;
    });
}

void gif_close(void* handle, OiioStatus& status) {
    guarded(status, [&] {
        Gif& g = *static_cast<Gif*>(handle);
        g.closed = true;
        if (!g.out->close()) g.fail("cannot finish GIF");
    });
}

void gif_destroy(void* handle) {
    Gif* g = static_cast<Gif*>(handle);
    if (g && g->out && !g->closed) g->out->close();
    delete g;
}

const OiioPluginApi kApi = [] {
    OiioPluginApi api;
    api.read_image = read_image_file;
    api.read_image_memory = read_image_bytes;
    api.read_texture_memory = read_texture_bytes;
    api.resize = resize;
    api.write_png = write_png;
    api.write_diff_png = write_diff_png;
    api.gif_open = gif_open;
    api.gif_add_frame = gif_add_frame;
    api.gif_close = gif_close;
    api.gif_destroy = gif_destroy;
    return api;
}();

}  // namespace
}  // namespace orbitrace

extern "C" __attribute__((visibility("default"))) const orbitrace::OiioPluginApi* orbitrace_oiio_plugin_v1() {
    return &orbitrace::kApi;
}
