#include "scene/scene.h"

#include <algorithm>
#include <cmath>

namespace orbitrace {

namespace {

// Maps an integer texel coordinate into [0, n) according to the glTF sampler wrap mode.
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

}  // namespace

vec4 Texture::sample(vec2 uv) const {
    if (texels.empty()) return vec4(1.0f);
    // Texel centres sit at half-integer coordinates; glTF UV (0,0) is the image's top-left corner.
    const float x = uv.x * float(width) - 0.5f;
    const float y = uv.y * float(height) - 0.5f;
    if (nearest) {
        const int ix = wrap_texel(int(std::floor(x + 0.5f)), width, wrap_s);
        const int iy = wrap_texel(int(std::floor(y + 0.5f)), height, wrap_t);
        return texels[size_t(iy) * width + ix];
    }
    const float fx = std::floor(x), fy = std::floor(y);
    const float tx = x - fx, ty = y - fy;
    const int x0 = wrap_texel(int(fx), width, wrap_s), x1 = wrap_texel(int(fx) + 1, width, wrap_s);
    const int y0 = wrap_texel(int(fy), height, wrap_t), y1 = wrap_texel(int(fy) + 1, height, wrap_t);
    const vec4 a = texels[size_t(y0) * width + x0], b = texels[size_t(y0) * width + x1];
    const vec4 c = texels[size_t(y1) * width + x0], d = texels[size_t(y1) * width + x1];
    return glm::mix(glm::mix(a, b, tx), glm::mix(c, d, tx), ty);
}

size_t Scene::stored_triangle_count() const {
    size_t n = 0;
    for (const Mesh& m : meshes) n += m.triangle_count();
    return n;
}

size_t Scene::rendered_triangle_count() const {
    size_t n = 0;
    for (const Instance& inst : instances) n += meshes[inst.mesh].triangle_count();
    return n;
}

}  // namespace orbitrace
