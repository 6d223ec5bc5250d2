// Deterministic low-discrepancy samples keyed on (pixel, sample index, frame, seed):
// Owen-scrambled Sobol points, padded in 2D pairs with a per-pair shuffle of the sample index
// (Burley 2020, "Practical Hash-based Owen Scrambling"). Each dimension pair is an Owen-scrambled
// (0,2)-sequence, so any prefix of samples is well stratified, and no state is shared between
// pixels: the image is the same for any thread count.
#pragma once

#include <cstdint>

namespace orbitrace {

inline uint32_t reverse_bits(uint32_t x) {
    x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
    x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
    x = ((x >> 4) & 0x0F0F0F0Fu) | ((x & 0x0F0F0F0Fu) << 4);
    x = ((x >> 8) & 0x00FF00FFu) | ((x & 0x00FF00FFu) << 8);
    return (x >> 16) | (x << 16);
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

// The first two Sobol dimensions as 32-bit fixed point: van der Corput, and the dimension whose
// direction numbers are v_1 = 1/2, v_k = v_{k-1} xor (v_{k-1} / 2).
inline uint32_t sobol_dim0(uint32_t i) { return reverse_bits(i); }

// Dimension 1 is a linear map over GF(2) of the index bits; tabulated per index byte, it takes
// four lookups instead of a loop over 32 bits (the shuffled indices use all of them). The table
// also holds the bit-reversed values, which is what the scrambler consumes.
struct SobolDim1Table {
    uint32_t byte[4][256];
    uint32_t reversed[4][256];
    SobolDim1Table() {
        uint32_t direction[32];
        direction[0] = 1u << 31;
        for (int k = 1; k < 32; ++k) direction[k] = direction[k - 1] ^ (direction[k - 1] >> 1);
        for (int b = 0; b < 4; ++b)
            for (uint32_t v = 0; v < 256; ++v) {
                uint32_t r = 0;
                for (int k = 0; k < 8; ++k)
                    if (v & (1u << k)) r ^= direction[8 * b + k];
                byte[b][v] = r;
                reversed[b][v] = reverse_bits(r);
            }
    }
};
inline const SobolDim1Table kSobolDim1;

inline uint32_t sobol_dim1(uint32_t i) {
    const auto& t = kSobolDim1.byte;
    return t[0][i & 0xFFu] ^ t[1][(i >> 8) & 0xFFu] ^ t[2][(i >> 16) & 0xFFu] ^ t[3][i >> 24];
}
inline uint32_t sobol_dim1_reversed(uint32_t i) {
    const auto& t = kSobolDim1.reversed;
    return t[0][i & 0xFFu] ^ t[1][(i >> 8) & 0xFFu] ^ t[2][(i >> 16) & 0xFFu] ^ t[3][i >> 24];
}

inline float to_unit_float(uint32_t x) { return float(x >> 8) * 0x1p-24f; }  // [0, 1)

class Sampler {
public:
    Sampler() = default;
    Sampler(uint32_t pixel_x, uint32_t pixel_y, uint32_t sample_index, uint32_t frame, uint32_t seed)
        : m_index_reversed(reverse_bits(sample_index)),
          m_key(hash_combine(hash_combine(hash_combine(hash_u32(seed), frame), pixel_x), pixel_y)) {}

    // Next dimension pair. Consumption order is fixed by the integrator, so samples stay aligned
    // across pixels (good stratification) yet differ by scrambling seed.
    //   shuffled index  i' = owen(i, s0)
    //   x = owen(sobol0(i'), s1),  y = owen(sobol1(i'), s2)
    // written with the bit reversals cancelled: sobol0(i') = reverse(i') and owen = rev.lk.rev.
    [[gnu::always_inline]] void next_2d(float& a, float& b) {
        const uint32_t s0 = hash_combine(m_key, m_dimension++);
        const uint32_t shuffled = reverse_bits(laine_karras_permutation(m_index_reversed, s0));
        a = to_unit_float(reverse_bits(laine_karras_permutation(shuffled, hash_u32(s0 ^ 0x5bd1e995u))));
        b = to_unit_float(reverse_bits(laine_karras_permutation(sobol_dim1_reversed(shuffled), hash_u32(s0 ^ 0x27d4eb2fu))));
    }
    [[gnu::always_inline]] float next_1d() {
        const uint32_t s0 = hash_combine(m_key, m_dimension++);
        const uint32_t shuffled = reverse_bits(laine_karras_permutation(m_index_reversed, s0));
        return to_unit_float(reverse_bits(laine_karras_permutation(shuffled, hash_u32(s0 ^ 0x5bd1e995u))));
    }
    // A uniform number from a plain hash of (pixel, sample, dimension): for decisions such as
    // Russian roulette that gain nothing from stratification, at a fraction of the cost.
    [[gnu::always_inline]] float next_hashed() {
        return to_unit_float(hash_combine(hash_combine(m_key, m_index_reversed), m_dimension++));
    }
    uint32_t dimension() const { return m_dimension; }

private:
    uint32_t m_index_reversed = 0;
    uint32_t m_key = 0;
    uint32_t m_dimension = 0;
};

}  // namespace orbitrace
