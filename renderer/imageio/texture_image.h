// Texture pixels as the scene keeps them: always RGBA, 8-bit sources kept at 8 bits a channel
// (4 bytes a texel), every other source (16-bit, half, float) as float (16 bytes a texel).
// Decoded straight into that storage, without a float copy in between and without zero-filling
// it first. No colour conversion: the scene decides what the numbers mean.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

namespace orbitrace {

struct TextureImage {
    int width = 0;
    int height = 0;
    int source_channels = 0;  // before the expansion to RGBA
    // Exactly one is set: RGBA, row-major, top row first. Grey sources are replicated into RGB,
    // grey-alpha into RGB and A; a missing alpha is opaque (255 or 1.0).
    std::shared_ptr<uint8_t[]> rgba8;
    std::shared_ptr<float[]> rgba32f;
};

// As read_image_memory (imageio/image.h): InputError naming `name` on undecodable data,
// ImageTooLarge over the limits there, checked before any pixel is decoded.
TextureImage read_texture_memory(std::span<const uint8_t> bytes, const std::string& name);

}  // namespace orbitrace
