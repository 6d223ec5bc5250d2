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

// i mod n in [0, n): repeat's wrap. A power-of-two size (most textures) needs no division, whose
// latency (an idiv, 20-40 cycles) sat on the path to every texel load of a tiling texture.
inline int wrap_repeat(int i, int n) {
    if ((n & (n - 1)) == 0) return i & (n - 1);  // two's complement: also right for negative i
    const int m = i % n;
    return m < 0 ? m + n : m;
}

// The common case, a coordinate already inside the image, without the modulo.
inline int wrap_fast(int i, int n, WrapMode mode) {
    if (unsigned(i) < unsigned(n)) return i;
    return mode == WrapMode::repeat ? wrap_repeat(i, n) : wrap_texel(i, n, mode);
}

// A bilinear lookup's two neighbouring texel indices i and i + 1, wrapped: repeat's second is
// the first's successor mod n, one wrap instead of two.
inline void wrap_pair(int i, int n, WrapMode mode, int& a, int& b) {
    if (unsigned(i) < unsigned(n - 1)) {
        a = i, b = i + 1;
    } else if (mode == WrapMode::repeat) {
        a = wrap_repeat(i, n);
        b = a + 1 == n ? 0 : a + 1;
    } else {
        a = wrap_fast(i, n, mode), b = wrap_fast(i + 1, n, mode);
    }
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
        default:
            return wrap_repeat(i, n);
    }
}

namespace {

// Texture::sample's filter, the texels read through texel_of(x, y): one body for sample() and
// sample_uniform(), so both do the same arithmetic on the same weights.
template <class TexelOf>
[[gnu::always_inline]] inline vec4 filter_level0(const Texture& t, vec2 uv, const TexelOf& texel_of) {
    // Texel centres sit at half-integer coordinates; glTF UV (0,0) is the image's top-left corner.
    // fmax / fmin rather than clamp: a NaN coordinate becomes -kMaxCoord, not an int conversion
    // of NaN (undefined).
    const float x = std::fmin(std::fmax(uv.x * float(t.width) - 0.5f, -kMaxCoord), kMaxCoord);
    const float y = std::fmin(std::fmax(uv.y * float(t.height) - 0.5f, -kMaxCoord), kMaxCoord);
    if (t.nearest) {
        const int ix = wrap_fast(int(std::floor(x + 0.5f)), t.width, t.wrap_s);
        const int iy = wrap_fast(int(std::floor(y + 0.5f)), t.height, t.wrap_t);
        return texel_of(ix, iy);
    }
    const float fx = std::floor(x), fy = std::floor(y);
    const float tx = x - fx, ty = y - fy;
    const int ix = int(fx), iy = int(fy);
    int x0, x1, y0, y1;
    wrap_pair(ix, t.width, t.wrap_s, x0, x1);
    wrap_pair(iy, t.height, t.wrap_t, y0, y1);
    const vec4 a = texel_of(x0, y0), b = texel_of(x1, y0);
    const vec4 c = texel_of(x0, y1), d = texel_of(x1, y1);
    return glm::mix(glm::mix(a, b, tx), glm::mix(c, d, tx), ty);
}

}  // namespace

vec4 Texture::sample(vec2 uv) const {
    if (empty()) return vec4(1.0f);
    return filter_level0(*this, uv, [this](int x, int y) { return texel(x, y); });
}

vec4 Texture::sample_uniform(vec2 uv, const vec4& value) const {
    if (empty()) return vec4(1.0f);
    return filter_level0(*this, uv, [&value](int, int) { return value; });
}

int Texture::mip_level(float blur) const {
    if (!mips || nearest || !(blur > 0.0f)) return 0;
    const float texels = blur * float(std::max(width, height));
    if (!(texels >= float(1 << kFirstMipLevel))) return 0;
    // ilogb = floor(log2) for these (finite or infinite, >= 4) floats: the coarsest level whose
    // texels, 2^level of level 0's, are no wider than the footprint.
    return std::min(std::ilogb(texels), kFirstMipLevel + int(mips->levels.size()) - 1);
}

vec4 Texture::sample_level(vec2 uv, int level) const {
    const MipLevel& l = mips->levels[size_t(level - kFirstMipLevel)];
    const uint8_t* texels = mips->texels.get() + l.offset;
    const float* rgb = srgb ? kSrgb8.data() : kUnorm8.data();
    auto texel_of = [&](int tx, int ty) {
        const uint8_t* p = texels + 4 * tiled_texel_index(tx, ty, l.width);
        return vec4(rgb[p[0]], rgb[p[1]], rgb[p[2]], kUnorm8[p[3]]);
    };
    // As sample() at level 0: texel centres at half-integers, the sampler's wrap modes.
    const float x = std::fmin(std::fmax(uv.x * float(l.width) - 0.5f, -kMaxCoord), kMaxCoord);
    const float y = std::fmin(std::fmax(uv.y * float(l.height) - 0.5f, -kMaxCoord), kMaxCoord);
    const float fx = std::floor(x), fy = std::floor(y);
    const float tx = x - fx, ty = y - fy;
    const int ix = int(fx), iy = int(fy);
    int x0, x1, y0, y1;
    wrap_pair(ix, l.width, wrap_s, x0, x1);
    wrap_pair(iy, l.height, wrap_t, y0, y1);
    const vec4 a = texel_of(x0, y0), b = texel_of(x1, y0);
    const vec4 c = texel_of(x0, y1), d = texel_of(x1, y1);
    return glm::mix(glm::mix(a, b, tx), glm::mix(c, d, tx), ty);
}

namespace {

// For each of kBins equal steps of [0, 1], the code nearest to the step's lower end: where
// encode_unorm8 starts looking (the nearest code grows with v, and is at most a few codes on).
constexpr int kBins = 4096;
std::array<uint8_t, kBins> nearest_code_table(const std::array<float, 256>& values) {
    std::array<uint8_t, kBins> t{};
    int c = 0;
    for (int i = 0; i < kBins; ++i) {
        const float v = float(i) / float(kBins);
        while (c < 255 && std::abs(values[size_t(c) + 1] - v) < std::abs(values[size_t(c)] - v)) ++c;
        t[size_t(i)] = uint8_t(c);
    }
    return t;
}

}  // namespace

void Texture::prefetch(vec2 uv, float blur) const {
    if (!rgba8) return;
    const int level = mip_level(blur);
    const MipLevel* l = level ? &mips->levels[size_t(level - kFirstMipLevel)] : nullptr;
    const int w = l ? l->width : width, h = l ? l->height : height;
    const uint8_t* texels = l ? mips->texels.get() + l->offset : rgba8.get();
    const float x = std::fmin(std::fmax(uv.x * float(w) - 0.5f, -kMaxCoord), kMaxCoord);
    const float y = std::fmin(std::fmax(uv.y * float(h) - 0.5f, -kMaxCoord), kMaxCoord);
    const int ix = wrap_fast(int(std::floor(x)), w, wrap_s), iy = wrap_fast(int(std::floor(y)), h, wrap_t);
    __builtin_prefetch(texels + 4 * tiled_texel_index(ix, iy, w));
}

uint8_t encode_unorm8(float v, bool srgb) {
    static const std::array<uint8_t, kBins> start_unorm = nearest_code_table(kUnorm8), start_srgb = nearest_code_table(kSrgb8);
    if (!(v > 0.0f)) return 0;
    if (!(v < 1.0f)) return 255;
    const std::array<float, 256>& values = srgb ? kSrgb8 : kUnorm8;
    int c = (srgb ? start_srgb : start_unorm)[size_t(v * float(kBins))];
    while (c < 255 && std::abs(values[size_t(c) + 1] - v) < std::abs(values[size_t(c)] - v)) ++c;
    return uint8_t(c);
}

MipChain mip_chain_layout(int width, int height) {
    MipChain chain;
    constexpr int kBlock = 1 << kFirstMipLevel;
    if (width <= 0 || height <= 0 || (width < kBlock && height < kBlock)) return chain;
    int w = (width + kBlock - 1) / kBlock, h = (height + kBlock - 1) / kBlock;
    for (;;) {
        chain.levels.push_back({w, h, chain.bytes});
        chain.bytes += size_t(w + 3) / 4 * (size_t(h + 3) / 4) * 64;
        if (w == 1 && h == 1) break;
        w = (w + 1) / 2, h = (h + 1) / 2;
    }
    return chain;
}

std::shared_ptr<const MipChain> make_mip_chain(const Texture& t) {
    constexpr int kBlock = 1 << kFirstMipLevel;
    if (!t.rgba8 || (t.width < kBlock && t.height < kBlock)) return nullptr;
    // The levels in linear float first: level kFirstMipLevel averages each kBlock x kBlock
    // square of level 0 (those texels of it inside the image), every next level 2 x 2 texels
    // of the one before (1 or 2 at an odd edge); sizes round up, down to 1 x 1.
    struct Level {
        int width, height;
        std::vector<vec4> texels;
    };
    std::vector<Level> levels;
    levels.push_back({(t.width + kBlock - 1) / kBlock, (t.height + kBlock - 1) / kBlock, {}});
    auto reduce = [](const auto& texel_at, int from_w, int from_h, int factor, Level& to) {
        to.texels.resize(size_t(to.width) * size_t(to.height));
        for (int y = 0; y < to.height; ++y)
            for (int x = 0; x < to.width; ++x) {
                vec4 sum(0.0f);
                int n = 0;
                for (int sy = y * factor; sy < std::min((y + 1) * factor, from_h); ++sy)
                    for (int sx = x * factor; sx < std::min((x + 1) * factor, from_w); ++sx, ++n) sum += texel_at(sx, sy);
                to.texels[size_t(y) * size_t(to.width) + size_t(x)] = sum / float(n);
            }
    };
    static_assert(kBlock == 4, "level kFirstMipLevel is made from level 0's 4 x 4 blocks");
    {  // each level-0 block, 16 texels in a row (tiled_texel_index), makes one texel
        Level& l = levels[0];
        l.texels.resize(size_t(l.width) * size_t(l.height));
        const float* rgb = t.srgb ? kSrgb8.data() : kUnorm8.data();
        for (int by = 0; by < l.height; ++by)
            for (int bx = 0; bx < l.width; ++bx) {
                const uint8_t* block = t.rgba8.get() + (size_t(by) * size_t(l.width) + size_t(bx)) * 64;
                const int nx = std::min(4, t.width - 4 * bx), ny = std::min(4, t.height - 4 * by);
                vec4 sum(0.0f);
                for (int y = 0; y < ny; ++y)
                    for (int x = 0; x < nx; ++x) {
                        const uint8_t* p = block + 4 * (4 * y + x);
                        sum += vec4(rgb[p[0]], rgb[p[1]], rgb[p[2]], kUnorm8[p[3]]);
                    }
                l.texels[size_t(by) * size_t(l.width) + size_t(bx)] = sum / float(nx * ny);
            }
    }
    while (levels.back().width > 1 || levels.back().height > 1) {
        const Level& from = levels.back();
        Level next{(from.width + 1) / 2, (from.height + 1) / 2, {}};
        reduce([&](int x, int y) { return from.texels[size_t(y) * size_t(from.width) + size_t(x)]; }, from.width, from.height,
               2, next);
        levels.push_back(std::move(next));
    }
    // Then encoded like level 0, all levels in one allocation (padding texels zero).
    auto chain = std::make_shared<MipChain>(mip_chain_layout(t.width, t.height));
    if (chain->levels.size() != levels.size()) throw std::logic_error("make_mip_chain: levels differ from mip_chain_layout's");
    chain->texels.reset(new uint8_t[chain->bytes]());
    for (size_t i = 0; i < levels.size(); ++i) {
        const Level& l = levels[i];
        uint8_t* out = chain->texels.get() + chain->levels[i].offset;
        for (int y = 0; y < l.height; ++y)
            for (int x = 0; x < l.width; ++x) {
                const vec4 v = l.texels[size_t(y) * size_t(l.width) + size_t(x)];
                uint8_t* p = out + 4 * tiled_texel_index(x, y, l.width);
                for (int c = 0; c < 3; ++c) p[c] = encode_unorm8(v[c], t.srgb);
                p[3] = encode_unorm8(v.a, false);
            }
    }
    return chain;
}

}  // namespace orbitrace
