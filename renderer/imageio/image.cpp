#include "imageio/image.h"
#include "imageio/texture_image.h"

#include "core/error.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string_view>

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

// Channels 0..min(n, 4) read straight into RGBA storage (OIIO writes with a 4-texel stride),
// then the channels the source lacks filled in: every texel is written once, nothing zeroed.
template <class T>
std::shared_ptr<T[]> read_rgba(OIIO::ImageInput& in, OIIO::TypeDesc type, T one, const std::string& where) {
    const OIIO::ImageSpec& spec = in.spec();
    const size_t n = size_t(spec.width) * size_t(spec.height);
    std::shared_ptr<T[]> rgba(new T[n * 4]);  // default-initialised: no zero fill
    const int nc = std::min(spec.nchannels, 4);
    if (!in.read_image(0, 0, 0, nc, type, rgba.get(), OIIO::stride_t(4 * sizeof(T))))
        throw input_error(where, "cannot decode image: " + in.geterror());
    T* p = rgba.get();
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
    return rgba;
}

TextureImage read_opened_texture(OIIO::ImageInput& in, const std::string& where) {
    const OIIO::ImageSpec& spec = in.spec();
    check_shape(spec, where);
    TextureImage image{spec.width, spec.height, spec.nchannels, {}, {}};
    // Integer formats are normalised by OIIO (8-bit v -> v / 255, 16-bit v -> v / 65535).
    if (spec.format.basetype == OIIO::TypeDesc::UINT8)
        image.rgba8 = read_rgba<uint8_t>(in, OIIO::TypeDesc::UINT8, 255, where);
    else
        image.rgba32f = read_rgba<float>(in, OIIO::TypeDesc::FLOAT, 1.0f, where);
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

}  // namespace

Image read_image(const std::filesystem::path& file) {
    const std::string where = file.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        throw input_error(where, std::filesystem::exists(file, ec) ? "not a regular file"
                                                                  : "image file does not exist");
    const OIIO::ImageSpec config = read_config();
    std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(where, &config);
    if (!in) throw input_error(where, "cannot read image: " + OIIO::geterror());
    return read_opened(*in, where);
}

namespace {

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

}  // namespace

Image read_image_memory(std::span<const uint8_t> bytes, const std::string& name) {
    return read_memory(bytes, name, read_opened);
}

TextureImage read_texture_memory(std::span<const uint8_t> bytes, const std::string& name) {
    return read_memory(bytes, name, read_opened_texture);
}

}  // namespace orbitrace
