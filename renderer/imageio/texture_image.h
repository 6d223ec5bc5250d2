// Texture pixels as the scene keeps them: always RGBA, 8-bit sources kept at 8 bits a channel
// (4 bytes a texel), every other source (16-bit, half, float) as float (16 bytes a texel).
// Decoded straight into that storage, without a float copy in between and without zero-filling
// it first. No colour conversion: the scene decides what the numbers mean.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>

namespace orbitrace {

// RGBA8 texels in blocks of 4 x 4 (64 bytes, one cache line), blocks row-major, the image padded
// to whole blocks: the four texels of a bilinear lookup share one cache line 9 times in 16 and
// never span more than four, where rows a whole image width apart always take two lines.
inline size_t tiled_texel_index(int x, int y, int width) {
    const size_t blocks_x = size_t(width + 3) / 4;
    return ((size_t(y) >> 2) * blocks_x + (size_t(x) >> 2)) * 16 + (size_t(y) & 3) * 4 + (size_t(x) & 3);
}
inline size_t tiled_rgba8_bytes(int width, int height) { return size_t(width + 3) / 4 * (size_t(height + 3) / 4) * 64; }

// Copies up to 4 rows of RGBA8 texels (row-major, top row first: image rows y0, y0 + 1, ...) into
// their blocks of `tiled`; y0 is a multiple of 4. The padding texels of a partial block are zero.
inline void tile_rgba8_rows(const uint8_t* rows, int y0, int row_count, int width, uint8_t* tiled) {
    const size_t blocks_x = size_t(width + 3) / 4, full_blocks_x = size_t(width) / 4, row_bytes = size_t(width) * 4;
    uint8_t* out = tiled + size_t(y0 / 4) * blocks_x * 64;
    for (size_t bx = 0; bx < blocks_x; ++bx, out += 64)
        for (int r = 0; r < 4; ++r) {
            uint8_t* dst = out + r * 16;
            const uint8_t* src = rows + size_t(r) * row_bytes + bx * 16;
            if (r < row_count && bx < full_blocks_x) {
                std::memcpy(dst, src, 16);  // a fixed size: one vector move
            } else {
                const size_t n = r < row_count ? row_bytes - bx * 16 : 0;
                std::memcpy(dst, src, n);
                std::fill(dst + n, dst + 16, uint8_t(0));
            }
        }
}

// A row-major RGBA8 image re-laid out in blocks.
inline std::shared_ptr<uint8_t[]> make_tiled_rgba8(const uint8_t* rows, int width, int height) {
    std::shared_ptr<uint8_t[]> tiled(new uint8_t[tiled_rgba8_bytes(width, height)]);
    for (int y = 0; y < height; y += 4)
        tile_rgba8_rows(rows + size_t(y) * size_t(width) * 4, y, std::min(4, height - y), width, tiled.get());
    return tiled;
}

struct TextureImage {
    int width = 0;
    int height = 0;
    int source_channels = 0;  // before the expansion to RGBA
    // Exactly one is set: RGBA, top row first; rgba8 in 4 x 4 blocks (tiled_texel_index, padded
    // with zero texels to whole blocks), rgba32f row-major. Grey sources are replicated into RGB,
    // grey-alpha into RGB and A; a missing alpha is opaque (255 or 1.0).
    std::shared_ptr<uint8_t[]> rgba8;
    std::shared_ptr<float[]> rgba32f;
};

// As read_image_memory (imageio/image.h): InputError naming `name` on undecodable data,
// ImageTooLarge over the limits there, checked before any pixel is decoded.
TextureImage read_texture_memory(std::span<const uint8_t> bytes, const std::string& name);

}  // namespace orbitrace
