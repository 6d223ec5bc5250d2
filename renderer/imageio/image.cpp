#include "imageio/image.h"
#include "imageio/exr.h"
#include "imageio/oiio_plugin.h"
#include "imageio/texture_image.h"

#include "core/error.h"

#include <array>
#include <fstream>
#include <optional>

namespace orbitrace {

namespace {

bool starts_with_exr_magic(const std::filesystem::path& file) {
    std::array<char, 4> magic{};
    std::ifstream in(file, std::ios::binary);
    return in.read(magic.data(), magic.size()) && magic == std::array<char, 4>{0x76, 0x2f, 0x31, 0x01};
}

// An OpenEXR image (an environment map, most often) read through OpenEXR, so that `--env map.exr`
// does not load OpenImageIO's plugin and its ~250 libraries. The main layer's R, G, B (and A) or
// Y, as OpenImageIO would return them; anything else (layers only, other channel names) is left
// to OpenImageIO: nullopt.
std::optional<Image> read_exr_image(const std::filesystem::path& file) {
    ExrImage exr = read_exr(file, kMaxImageValues);
    const ExrLayer* main = exr.find_layer("");
    if (!main) return std::nullopt;
    using Names = std::vector<std::string>;
    if (main->channels != Names{"R", "G", "B"} && main->channels != Names{"R", "G", "B", "A"} &&
        main->channels != Names{"Y"})
        return std::nullopt;
    if (exr.width > kMaxImageSide || exr.height > kMaxImageSide ||
        int64_t(exr.width) * exr.height > kMaxImageTexels)
        throw ImageTooLarge(input_error(file.string(), "image too large to decode",
                                        "at most " + std::to_string(kMaxImageSide) +
                                            " pixels a side, 16384 x 8192 pixels and 2^29 values",
                                        std::to_string(exr.width) + " x " + std::to_string(exr.height) + " pixels")
                                .what());
    Image image;
    image.width = exr.width;
    image.height = exr.height;
    image.channels = int(main->channels.size());
    image.pixels = std::move(exr.layers[size_t(main - exr.layers.data())].pixels);
    return image;
}

// OpenImageIO decodes EXR bytes through OpenEXR, which allocates what the headers claim before
// it reads: the same walk read_exr makes first (imageio/exr.h).
void check_exr_memory(std::span<const uint8_t> bytes, const std::string& name) {
    if (bytes.size() >= 4 && bytes[0] == 0x76 && bytes[1] == 0x2f && bytes[2] == 0x31 && bytes[3] == 0x01)
        check_exr_headers(bytes, name);
}

}  // namespace

// Decoding itself is OpenImageIO's, in the plugin (imageio/oiio/oiio_plugin.cpp); what needs no
// codec is checked here, so that a missing file is reported without loading it.
Image read_image(const std::filesystem::path& file) {
    const std::string where = file.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        throw input_error(where, std::filesystem::exists(file, ec) ? "not a regular file"
                                                                  : "image file does not exist");
    if (starts_with_exr_magic(file))
        if (std::optional<Image> exr = read_exr_image(file)) return std::move(*exr);
    Image image;
    oiio_call(oiio_plugin().read_image, file, image);
    return image;
}

Image read_image_memory(std::span<const uint8_t> bytes, const std::string& name) {
    if (bytes.empty()) throw input_error(name, "cannot decode image: the data is empty");
    check_exr_memory(bytes, name);
    Image image;
    oiio_call(oiio_plugin().read_image_memory, bytes, name, image);
    return image;
}

TextureImage read_texture_memory(std::span<const uint8_t> bytes, const std::string& name) {
    if (bytes.empty()) throw input_error(name, "cannot decode image: the data is empty");
    check_exr_memory(bytes, name);
    TextureImage image;
    oiio_call(oiio_plugin().read_texture_memory, bytes, name, image);
    return image;
}

}  // namespace orbitrace
