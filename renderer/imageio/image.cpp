#include "imageio/image.h"
#include "imageio/oiio_plugin.h"
#include "imageio/texture_image.h"

#include "core/error.h"

namespace orbitrace {

// Decoding itself is OpenImageIO's, in the plugin (imageio/oiio/oiio_plugin.cpp); what needs no
// codec is checked here, so that a missing file is reported without loading it.
Image read_image(const std::filesystem::path& file) {
    const std::string where = file.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        throw input_error(where, std::filesystem::exists(file, ec) ? "not a regular file"
                                                                  : "image file does not exist");
    Image image;
    oiio_call(oiio_plugin().read_image, file, image);
    return image;
}

Image read_image_memory(std::span<const uint8_t> bytes, const std::string& name) {
    if (bytes.empty()) throw input_error(name, "cannot decode image: the data is empty");
    Image image;
    oiio_call(oiio_plugin().read_image_memory, bytes, name, image);
    return image;
}

TextureImage read_texture_memory(std::span<const uint8_t> bytes, const std::string& name) {
    if (bytes.empty()) throw input_error(name, "cannot decode image: the data is empty");
    TextureImage image;
    oiio_call(oiio_plugin().read_texture_memory, bytes, name, image);
    return image;
}

}  // namespace orbitrace
