// Image files through OpenImageIO (the only module that includes it): reading textures and
// environment maps, writing and reading multi-layer OpenEXR frames atomically.
// Pixels are float, row-major, top row first, channels interleaved. No colour conversion is done
// here: callers decide what the numbers mean (sRGB textures are linearised by the scene module).
#pragma once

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

// Throws InputError naming the file on a missing / unreadable / undecodable image.
Image read_image(const std::filesystem::path& file);
// Decodes an encoded image (PNG, JPEG, ...) held in memory, e.g. a glTF bufferView or data URI.
// `name` is used in error messages.
Image read_image_memory(std::span<const uint8_t> bytes, const std::string& name);

}  // namespace orbitrace
