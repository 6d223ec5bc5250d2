// Textures as the renderer keeps them: RGBA at the precision of their source (issue 23).
#pragma once

#include "core/math.h"
#include "imageio/texture_image.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace orbitrace {

enum class WrapMode : uint8_t { repeat, clamp_to_edge, mirrored_repeat };

// Maps an integer texel coordinate into [0, n) according to the glTF sampler wrap mode.
int wrap_texel(int i, int n, WrapMode mode);

// 8-bit channel value v as the float OIIO decodes it to (v * (1 / 255)), and as linear colour
// when v is sRGB-encoded (the table holds srgb_to_linear of exactly those floats, so a table
// lookup gives the number the loader's per-texel conversion gave before).
extern const std::array<float, 256> kUnorm8;
extern const std::array<float, 256> kSrgb8;

// RGBA8 texels are in imageio's 4 x 4 blocks (tiled_texel_index, imageio/texture_image.h).

// Coarser copies of an RGBA8 texture for lookups whose footprint spans many texels (issue 23:
// bounce rays read large textures at random, one cache miss a lookup). Level k is the image
// reduced 2^k times, each texel the mean in linear colour of the texels it covers (sRGB ones
// decoded, averaged, encoded again), stored like level 0 (RGBA8 in 4 x 4 blocks). The chain
// starts at kFirstMipLevel (a 4 x 4 block of level 0 makes one texel): finer footprints read
// level 0, which costs 1/12 more memory instead of 1/3, and ends at 1 x 1.
inline constexpr int kFirstMipLevel = 2;
struct MipLevel {
    int width = 0, height = 0;
    size_t offset = 0;  // of its first byte in MipChain::texels
};
struct MipChain {
    std::vector<MipLevel> levels;  // levels[i] is level kFirstMipLevel + i
    std::shared_ptr<uint8_t[]> texels;  // owned, or a mapped texture-cache entry (read only)
    size_t bytes = 0;
};
// The levels and byte count (no texels) of the chain make_mip_chain makes for an image of this
// size: every level in 4 x 4 blocks, one after the other; empty when the image gets none.
MipChain mip_chain_layout(int width, int height);

// A decoded texture, RGBA, top row first (glTF UV (0,0) is the top-left corner).
// 8-bit images stay 8-bit (4 bytes a texel): where sRGB-encoded (base colour, emissive, specular
// colour) their RGB goes through kSrgb8 at lookup, data textures (metallic-roughness, normal)
// through kUnorm8; alpha is always linear. 16-bit, half and float images are kept as linear
// floats (16 bytes a texel; sRGB ones converted at load). The texel storage is shared: the
// textures the loader makes from one image (say as sRGB colour and as data) hold one copy.
struct Texture {
    int width = 0;
    int height = 0;
    std::shared_ptr<const uint8_t[]> rgba8;  // 4 bytes a texel in 4 x 4 blocks (make_tiled_rgba8), or
    std::shared_ptr<const float[]> rgba32f;  // width * height * 4 floats, row-major
    bool srgb = false;                       // rgba8's RGB is sRGB-encoded
    WrapMode wrap_s = WrapMode::repeat;
    WrapMode wrap_t = WrapMode::repeat;
    bool nearest = false;  // magnification filter NEAREST, else bilinear
    std::string name;      // for messages
    std::shared_ptr<const MipChain> mips;  // make_mip_chain's, or null (level 0 only)

    bool empty() const { return !rgba8 && !rgba32f; }
    // Linear RGBA of the texel at (x, y), 0 <= x < width, 0 <= y < height.
    vec4 texel(int x, int y) const {
        return texel_at(rgba8 ? tiled_texel_index(x, y, width) : size_t(y) * size_t(width) + size_t(x));
    }
    // Bilinear (or nearest) lookup with the sampler's wrap modes; white for an empty texture.
    vec4 sample(vec2 uv) const;
    // What sample(uv) gives where every texel it can read is `value` (a lookup inside a region
    // of one colour), without reading a texel: the same weights and the same arithmetic, so the
    // same bits (a bilinear mix of four equal values need not be exactly that value in floating
    // point). The light sampler's emitters over one colour of their emissive texture use it.
    vec4 sample_uniform(vec2 uv, const vec4& value) const;
    // The same at the MIP level of a footprint `blur` wide, as a fraction of the image (0: level
    // 0, exactly sample(uv)): the coarsest stored level whose texels are no wider than the
    // footprint, bilinear there; level 0 below kFirstMipLevel, without a chain, or for NEAREST.
    vec4 sample(vec2 uv, float blur) const {
        const int level = mip_level(blur);
        return level == 0 ? sample(uv) : sample_level(uv, level);
    }
    // floor(log2(blur * max(width, height))) clamped to the stored levels; 0 when none applies.
    int mip_level(float blur) const;
    vec4 sample_level(vec2 uv, int level) const;  // bilinear at a stored level >= kFirstMipLevel
    // Starts loading the cache line of the texel sample(uv, blur) reads first (its 4 x 4 block),
    // changing nothing: the integrator calls it for a group of paths before it shades any, so
    // their cache misses overlap instead of following one another.
    void prefetch(vec2 uv, float blur) const;
    // Bytes of level-0 texel storage (shared storage counted by each texture that holds it; the
    // MIP chain, also shared, is mips->bytes).
    size_t texel_bytes() const {
        return rgba8 ? size_t(width + 3) / 4 * (size_t(height + 3) / 4) * 64 : rgba32f ? size_t(width) * size_t(height) * 16 : 0;
    }
    const void* storage() const { return rgba8 ? static_cast<const void*>(rgba8.get()) : rgba32f.get(); }

    // The texel at storage index i (tiled_texel_index for rgba8, row-major for rgba32f).
    vec4 texel_at(size_t i) const {
        if (rgba8) {
            const uint8_t* p = rgba8.get() + 4 * i;
            const float* rgb = srgb ? kSrgb8.data() : kUnorm8.data();
            return vec4(rgb[p[0]], rgb[p[1]], rgb[p[2]], kUnorm8[p[3]]);
        }
        const float* p = rgba32f.get() + 4 * i;
        return vec4(p[0], p[1], p[2], p[3]);
    }
};

float srgb_to_linear(float c);
// The 8-bit code whose value (kSrgb8 when srgb, else kUnorm8) is nearest to the linear v.
uint8_t encode_unorm8(float v, bool srgb);

// The MIP chain of an RGBA8 texture (null for float textures and images under
// 2^kFirstMipLevel texels on both sides). Its sRGB flag decides how colour is averaged.
std::shared_ptr<const MipChain> make_mip_chain(const Texture& t);

}  // namespace orbitrace
