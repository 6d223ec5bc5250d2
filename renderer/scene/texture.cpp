#include "scene/texture.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace orbitrace {

float srgb_to_linear(float c) {
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

namespace {

std::array<float, 256> unorm8_table() {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[size_t(i)] = float(i) * (1.0f / 255.0f);
    return t;
}


std::array<float, 256> srgb8_table() {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[size_t(i)] = srgb_to_linear(float(i) * (1.0f / 255.0f));
    return t;
}


// Texel coordinates beyond this are clamped before the conversion to int (a UV of 1e30 is no
// texel either way; converting it would be undefined). 2^24 keeps every float exact.
constexpr float kMaxCoord = 16777216.0f;

// The common case, a coordinate already inside the image, without the modulo.
inline int wrap_fast(int i, int n, WrapMode mode) {
    return unsigned(i) < unsigned(n) ? i : wrap_texel(i, n, mode);
}

}  // namespace

// Filled during static initialisation (std::pow is no constant expression); nothing reads a
// texture before main.
const std::array<float, 256> kUnorm8 = unorm8_table();
const std::array<float, 256> kSrgb8 = srgb8_table();

int wrap_texel(int i, int n, WrapMode mode) {
    switch (mode) {
        case WrapMode::clamp_to_edge:
            return std::clamp(i, 0, n - 1);
        case WrapMode::mirrored_repeat: {
            const int period = 2 * n;
            int m = i % period;
            if (m < 0) m += period;
            return m < n ? m : period - 1 - m;
        }
        case WrapMode::repeat:
        default: {
            int m = i % n;
            return m < 0 ? m + n : m;
        }
    }
}

vec4 Texture::sample(vec2 uv) const {
    if (empty()) return vec4(1.0f);
    // Texel centres sit at half-integer coordinates; glTF UV (0,0) is the image's top-left corner.
    // fmax / fmin rather than clamp: a NaN coordinate becomes -kMaxCoord, not an int conversion
    // of NaN (undefined).
    const float x = std::fmin(std::fmax(uv.x * float(width) - 0.5f, -kMaxCoord), kMaxCoord);
    const float y = std::fmin(std::fmax(uv.y * float(height) - 0.5f, -kMaxCoord), kMaxCoord);
    if (nearest) {
        const int ix = wrap_fast(int(std::floor(x + 0.5f)), width, wrap_s);
        const int iy = wrap_fast(int(std::floor(y + 0.5f)), height, wrap_t);
        return texel(ix, iy);
    }
    const float fx = std::floor(x), fy = std::floor(y);
    const float tx = x - fx, ty = y - fy;
    const int ix = int(fx), iy = int(fy);
    const int x0 = wrap_fast(ix, width, wrap_s), x1 = wrap_fast(ix + 1, width, wrap_s);
    const int y0 = wrap_fast(iy, height, wrap_t), y1 = wrap_fast(iy + 1, height, wrap_t);
    const vec4 a = texel(x0, y0), b = texel(x1, y0);
    const vec4 c = texel(x0, y1), d = texel(x1, y1);
    return glm::mix(glm::mix(a, b, tx), glm::mix(c, d, tx), ty);
}

}  // namespace orbitrace
