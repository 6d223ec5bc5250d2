// Image files through OpenImageIO, loaded on first use from the liborbitrace_oiio.so plugin
// (imageio/oiio_plugin.h): reading textures and environment maps. EXR frames are read and
// written through OpenEXR (imageio/exr.h).
// Pixels are float, row-major, top row first, channels interleaved. No colour conversion is done
// here: callers decide what the numbers mean (sRGB textures are linearised by the scene module).
#pragma once

#include "core/error.h"
#include "core/math.h"

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <variant>
#include <vector>

namespace orbitrace {

struct Image {
    int width = 0;
    int height = 0;
    int channels = 0;
    std::vector<float> pixels;  // width * height * channels

    float at(int x, int y, int c) const { return pixels[(size_t(y) * width + x) * channels + c]; }
};

// Limits on what an image's header may declare, checked before any pixel is decoded: a PNG of
// a few hundred KB can declare 30000 x 30000 pixels (10 GB as floats). 16384 x 8192 is the
// largest equirectangular map commonly published.
inline constexpr int kMaxImageSide = 16384;
inline constexpr int64_t kMaxImageTexels = int64_t(1) << 27;  // 16384 x 8192
inline constexpr int64_t kMaxImageValues = int64_t(1) << 29;  // texels x channels: 2 GiB as float

// An image whose header exceeds those limits (an InputError, so that callers who recover from
// an undecodable texture can still tell a refused one apart).
class ImageTooLarge : public InputError {
public:
    using InputError::InputError;
};

// Throws InputError naming the file on a missing / unreadable / undecodable image, and
// ImageTooLarge when its header exceeds the limits above.
Image read_image(const std::filesystem::path& file);
// Decodes an encoded image (PNG, JPEG, ...) held in memory, e.g. a glTF bufferView or data URI.
// `name` is used in error messages.
Image read_image_memory(std::span<const uint8_t> bytes, const std::string& name);

}  // namespace orbitrace
