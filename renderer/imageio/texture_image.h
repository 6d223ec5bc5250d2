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

#include <sys/mman.h>

namespace orbitrace {

// RGBA8 texels in blocks of 4 x 4 (64 bytes, one cache line), blocks row-major, the image padded
// to whole blocks: the four texels of a bilinear lookup share one cache line 9 times in 16 and
// never span more than four, where rows a whole image width apart always take two lines.
inline size_t tiled_texel_index(int x, int y, int width) {
    const size_t blocks_x = size_t(width + 3) / 4;
    return ((size_t(y) >> 2) * blocks_x + (size_t(x) >> 2)) * 16 + (size_t(y) & 3) * 4 + (size_t(x) & 3);
}
inline size_t tiled_rgba8_bytes(int width, int height) { return size_t(width + 3) / 4 * (size_t(height + 3) / 4) * 64; }

// Copies up to 4 rows of 8-bit texels (row-major, contiguous, `stride` bytes a texel, top row
// first: image rows y0, y0 + 1, ...) into their RGBA blocks of `tiled`, the first `channels` = 1..4
// of each texel expanded as TextureImage says (grey into RGB, grey-alpha into RGB and A, a missing
// alpha 255); y0 is a multiple of 4. The padding texels of a partial block are zero. One pass from
// the decoder's rows: no RGBA copy of them first.
inline void tile_rows_to_rgba8(const uint8_t* rows, int channels, int stride, int y0, int row_count, int width,
                               uint8_t* tiled) {
    const size_t blocks_x = size_t(width + 3) / 4, full_blocks_x = size_t(width) / 4;
    const size_t nc = size_t(stride), row_bytes = size_t(width) * nc;
    uint8_t* out = tiled + size_t(y0 / 4) * blocks_x * 64;
    for (size_t bx = 0; bx < blocks_x; ++bx, out += 64)
        for (int r = 0; r < 4; ++r) {
            uint8_t* dst = out + r * 16;
            const uint8_t* src = rows + size_t(r) * row_bytes + bx * 4 * nc;
            const size_t texels = r >= row_count ? 0 : bx < full_blocks_x ? 4 : size_t(width) - bx * 4;
            if (channels == 4 && stride == 4 && texels == 4) {
                std::memcpy(dst, src, 16);  // a fixed size: one vector move
                continue;
            }
            uint8_t texel[16] = {};
            for (size_t i = 0; i < texels; ++i, src += nc) {
                uint8_t* t = texel + 4 * i;
                switch (channels) {
                    case 1: t[0] = t[1] = t[2] = src[0], t[3] = 255; break;
                    case 2: t[0] = t[1] = t[2] = src[0], t[3] = src[1]; break;
                    case 3: t[0] = src[0], t[1] = src[1], t[2] = src[2], t[3] = 255; break;
                    default: std::memcpy(t, src, 4); break;
                }
            }
            std::memcpy(dst, texel, 16);
        }
}

// Storage for `bytes` of texels that the caller writes wholly before reading (no zero fill):
// from 2 MiB on, an anonymous mapping that starts on a 2 MiB boundary, advised as transparent
// huge pages (its tail past the last whole huge page stays in 4 KiB pages, so no image takes more
// memory than its texels). Decoding a textured scene first-touches hundreds of MB; in 4 KiB pages
// that is a page fault every 4 KiB, which cost a fifth of the courtyard's load CPU (in a VM each
// fault is dearer still; docs/performance.md). Falls back to the heap where mapping fails, and
// where the system has no THP the advice does nothing.
inline std::shared_ptr<uint8_t[]> allocate_texels(size_t bytes) {
    constexpr size_t kHugePage = size_t(2) << 20, kPage = 4096;
    if (bytes < kHugePage) return std::shared_ptr<uint8_t[]>(new uint8_t[bytes]);
    const size_t length = (bytes + kPage - 1) / kPage * kPage;
    void* reserved = mmap(nullptr, length + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (reserved == MAP_FAILED) return std::shared_ptr<uint8_t[]>(new uint8_t[bytes]);
    // Keep [start, start + length), the first 2 MiB boundary on; unmap what lies either side.
    const uintptr_t at = reinterpret_cast<uintptr_t>(reserved);
    const uintptr_t start = (at + kHugePage - 1) / kHugePage * kHugePage;
    if (start > at) munmap(reserved, start - at);
    if (const size_t after = at + length + kHugePage - (start + length); after > 0)
        munmap(reinterpret_cast<void*>(start + length), after);
    uint8_t* p = reinterpret_cast<uint8_t*>(start);
    madvise(p, length, MADV_HUGEPAGE);
    return std::shared_ptr<uint8_t[]>(p, [length](uint8_t* q) { munmap(q, length); });
}

// A row-major RGBA8 image re-laid out in blocks.
inline std::shared_ptr<uint8_t[]> make_tiled_rgba8(const uint8_t* rows, int width, int height) {
    std::shared_ptr<uint8_t[]> tiled = allocate_texels(tiled_rgba8_bytes(width, height));
    for (int y = 0; y < height; y += 4)
        tile_rows_to_rgba8(rows + size_t(y) * size_t(width) * 4, 4, 4, y, std::min(4, height - y), width, tiled.get());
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
