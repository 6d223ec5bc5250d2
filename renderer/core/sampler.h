// Deterministic low-discrepancy samples keyed on (pixel, sample index, frame, seed):
// Owen-scrambled Sobol points, padded in 2D pairs with a per-pair shuffle of the sample index
// (Burley 2020, "Practical Hash-based Owen Scrambling"). Each dimension pair is an Owen-scrambled
// (0,2)-sequence, so any prefix of samples is well stratified, and no state is shared between
// pixels: the image is the same for any thread count.
#pragma once

#include <cstdint>
#include <span>

namespace orbitrace {

inline uint32_t reverse_bits(uint32_t x) {
    x = __builtin_bswap32(x);  // the bytes in one instruction, then the bits within each byte
    x = ((x >> 4) & 0x0F0F0F0Fu) | ((x & 0x0F0F0F0Fu) << 4);
    x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
    return ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
}

// A well-mixing 32-bit hash (the "lowbias32" finaliser by C. Wellons).
inline uint32_t hash_u32(uint32_t x) {
    x ^= x >> 16; x *= 0x7feb352du;
    x ^= x >> 15; x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}
inline uint32_t hash_combine(uint32_t seed, uint32_t v) { return hash_u32(seed ^ (v + 0x9e3779b9u + (seed << 6) + (seed >> 2))); }

// The Laine-Karras style permutation (Burley's improved constants). It scrambles from the low
// bits up, so Owen scrambling of a fixed-point value x is reverse(lk(reverse(x))).
inline uint32_t laine_karras_permutation(uint32_t x, uint32_t seed) {
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return x;
}
inline uint32_t nested_uniform_scramble(uint32_t x, uint32_t seed) {
    return reverse_bits(laine_karras_permutation(reverse_bits(x), seed));
}

// The first two Sobol dimensions as 32-bit fixed point: dimension 0 is van der Corput,
// dimension 1 follows.
inline uint32_t sobol_dim0(uint32_t i) { return reverse_bits(i); }

// Dimension 1's direction numbers are v_0 = 1/2, v_k = v_{k-1} xor (v_{k-1} / 2): bit j of v_k
// (counting from the top) is binomial(k, j) mod 2, which by Lucas's theorem is 1 exactly when
// j's bits are a subset of k's. So bit j of the bit-reversed value is the xor of the index bits
// k that are supersets of j: a "superset xor" transform over the five bits of the position, one
// shift-and-xor per bit. No table lookups, so it vectorises (see draw_2d).
inline uint32_t sobol_dim1_reversed(uint32_t i) {
    i ^= (i >> 1) & 0x55555555u;
    i ^= (i >> 2) & 0x33333333u;
    i ^= (i >> 4) & 0x0F0F0F0Fu;
    i ^= (i >> 8) & 0x00FF00FFu;
    return i ^ (i >> 16);
}
inline uint32_t sobol_dim1(uint32_t i) { return reverse_bits(sobol_dim1_reversed(i)); }

inline float to_unit_float(uint32_t x) { return float(x >> 8) * 0x1p-24f; }  // [0, 1)

// The scrambling seeds of one dimension pair: the index shuffle's and each coordinate's Owen
// scramble. They depend on the pixel's key and the dimension only.
struct DimensionSeeds {
    uint32_t shuffle = 0, x = 0, y = 0;
    static DimensionSeeds of(uint32_t key, uint32_t dimension) {
        const uint32_t s0 = hash_combine(key, dimension);
        return {s0, hash_u32(s0 ^ 0x5bd1e995u), hash_u32(s0 ^ 0x27d4eb2fu)};
    }
};

// One pixel's dimension seeds, computed on first use and shared by all its samples (the
// renderer traces a pixel's samples together), so the hashing is paid per pixel, not per sample.
class PixelSeeds {
public:
    static constexpr uint32_t kDimensions = 64;  // later dimensions are hashed on every use
    explicit PixelSeeds(uint32_t key = 0) { reset(key); }
    void reset(uint32_t key) { m_key = key; m_filled = 0; }
    uint32_t key() const { return m_key; }
    [[gnu::always_inline]] DimensionSeeds at(uint32_t dimension) {
        if (dimension >= kDimensions) return DimensionSeeds::of(m_key, dimension);
        for (; m_filled <= dimension; ++m_filled) m_seeds[m_filled] = DimensionSeeds::of(m_key, m_filled);
        return m_seeds[dimension];
    }

private:
    uint32_t m_key = 0, m_filled = 0;
    DimensionSeeds m_seeds[kDimensions];
};

class Sampler {
public:
    Sampler() = default;
    Sampler(uint32_t pixel_x, uint32_t pixel_y, uint32_t sample_index, uint32_t frame, uint32_t seed)
        : m_index_reversed(reverse_bits(sample_index)), m_key(pixel_key(pixel_x, pixel_y, frame, seed)) {}
    // The same sequence, with the dimension seeds taken from `seeds` (reset to this pixel's key;
    // it must outlive the sampler).
    Sampler(uint32_t sample_index, PixelSeeds& seeds)
        : m_index_reversed(reverse_bits(sample_index)), m_key(seeds.key()), m_seeds(&seeds) {}

    static uint32_t pixel_key(uint32_t pixel_x, uint32_t pixel_y, uint32_t frame, uint32_t seed) {
        return hash_combine(hash_combine(hash_combine(hash_u32(seed), frame), pixel_x), pixel_y);
    }

    // Next dimension pair. Consumption order is fixed by the integrator, so samples stay aligned
    // across pixels (good stratification) yet differ by scrambling seed.
    //   shuffled index  i' = owen(i, s0)
    //   x = owen(sobol0(i'), s1),  y = owen(sobol1(i'), s2)
    // written with the bit reversals cancelled: sobol0(i') = reverse(i') and owen = rev.lk.rev.
    [[gnu::always_inline]] void next_2d(float& a, float& b) {
        const DimensionSeeds d = seeds(m_dimension++);
        const uint32_t shuffled = shuffled_index(m_index_reversed, d);
        a = coordinate_x(shuffled, d);
        b = coordinate_y(shuffled, d);
    }
    [[gnu::always_inline]] float next_1d() {
        const DimensionSeeds d = seeds(m_dimension++);
        return coordinate_x(shuffled_index(m_index_reversed, d), d);
    }
    // A uniform number from a plain hash of (pixel, sample, dimension): for decisions such as
    // Russian roulette that gain nothing from stratification, at a fraction of the cost.
    [[gnu::always_inline]] float next_hashed() { return hashed(m_key, m_index_reversed, m_dimension++); }

    uint32_t dimension() const { return m_dimension; }
    uint32_t index_reversed() const { return m_index_reversed; }
    uint32_t key() const { return m_key; }
    // Moves past dimensions drawn for this sample elsewhere (by the batch functions below).
    void skip(uint32_t dimensions) { m_dimension += dimensions; }

    // The pieces of next_2d, shared with the batch functions.
    [[gnu::always_inline]] static uint32_t shuffled_index(uint32_t index_reversed, const DimensionSeeds& d) {
        return reverse_bits(laine_karras_permutation(index_reversed, d.shuffle));
    }
    [[gnu::always_inline]] static float coordinate_x(uint32_t shuffled, const DimensionSeeds& d) {
        return to_unit_float(reverse_bits(laine_karras_permutation(shuffled, d.x)));
    }
    [[gnu::always_inline]] static float coordinate_y(uint32_t shuffled, const DimensionSeeds& d) {
        return to_unit_float(reverse_bits(laine_karras_permutation(sobol_dim1_reversed(shuffled), d.y)));
    }
    [[gnu::always_inline]] static float hashed(uint32_t key, uint32_t index_reversed, uint32_t dimension) {
        return to_unit_float(hash_combine(hash_combine(key, index_reversed), dimension));
    }

private:
    [[gnu::always_inline]] DimensionSeeds seeds(uint32_t dimension) const {
        return m_seeds ? m_seeds->at(dimension) : DimensionSeeds::of(m_key, dimension);
    }

    uint32_t m_index_reversed = 0;
    uint32_t m_key = 0;
    uint32_t m_dimension = 0;
    PixelSeeds* m_seeds = nullptr;
};

// next_2d / next_1d of one dimension for many samples of one pixel at once, given by their
// reversed indices (Sampler::index_reversed). The same numbers as the one-at-a-time calls,
// computed as independent SIMD lanes (AVX-512 or AVX2 when the CPU has them): a pixel's samples,
// traced in lock step, are all at the same dimension when the scene has no alpha.
void draw_2d(std::span<const uint32_t> index_reversed, const DimensionSeeds& d, float* a, float* b);
void draw_1d(std::span<const uint32_t> index_reversed, const DimensionSeeds& d, float* a);

// One path vertex's numbers for many samples of one pixel, from dimension d on: the pairs d,
// d + 1 and d + 2, the hashed number of d + 3 (next_hashed) and the cosine-weighted direction
// sample_cosine_hemisphere makes of pair d + 2 -- the integrator's per-bounce draw (light and
// lobe choice, point on the light, BSDF direction, roulette coin, diffuse direction) in one SIMD
// loop. field[f][k] is number f of lane k, the same bits as the one-at-a-time calls.
struct VertexNumbers {
    static constexpr size_t kLanes = 64;
    enum Field { choice_a, choice_b, light_u, light_v, bsdf_u, bsdf_v, coin, diffuse_x, diffuse_y, diffuse_z, kFields };
    float field[kFields][kLanes];
};
// At most VertexNumbers::kLanes lanes.
void draw_vertex_numbers(std::span<const uint32_t> index_reversed, PixelSeeds& seeds, uint32_t dimension,
                         VertexNumbers& out);

}  // namespace orbitrace
