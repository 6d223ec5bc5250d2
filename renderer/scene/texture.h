// Textures as the renderer keeps them: RGBA at the precision of their source (issue 23).
#pragma once

#include "core/math.h"
#include "imageio/texture_image.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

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

    bool empty() const { return !rgba8 && !rgba32f; }
    // Linear RGBA of the texel at (x, y), 0 <= x < width, 0 <= y < height.
    vec4 texel(int x, int y) const {
        return texel_at(rgba8 ? tiled_texel_index(x, y, width) : size_t(y) * size_t(width) + size_t(x));
    }
    // Bilinear (or nearest) lookup with the sampler's wrap modes; white for an empty texture.
    vec4 sample(vec2 uv) const;
    // Bytes of texel storage (shared storage counted by each texture that holds it).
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

}  // namespace orbitrace
