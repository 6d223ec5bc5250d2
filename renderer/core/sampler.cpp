#include "core/sampler.h"

#include "core/simd.h"

namespace orbitrace {

// The loops are integer arithmetic: the baseline x86-64 build would have no 32-bit vector multiply.

ORBITRACE_SIMD_CLONES void draw_2d(std::span<const uint32_t> index_reversed, const DimensionSeeds& d, float* a, float* b) {
    const DimensionSeeds seeds = d;
    for (size_t k = 0; k < index_reversed.size(); ++k) {
        const uint32_t shuffled = Sampler::shuffled_index(index_reversed[k], seeds);
        a[k] = Sampler::coordinate_x(shuffled, seeds);
        b[k] = Sampler::coordinate_y(shuffled, seeds);
    }
}

ORBITRACE_SIMD_CLONES void draw_1d(std::span<const uint32_t> index_reversed, const DimensionSeeds& d, float* a) {
    const DimensionSeeds seeds = d;
    for (size_t k = 0; k < index_reversed.size(); ++k)
        a[k] = Sampler::coordinate_x(Sampler::shuffled_index(index_reversed[k], seeds), seeds);
}

ORBITRACE_SIMD_CLONES void draw_hashed(std::span<const uint32_t> index_reversed, uint32_t key, uint32_t dimension, float* a) {
    for (size_t k = 0; k < index_reversed.size(); ++k) a[k] = Sampler::hashed(key, index_reversed[k], dimension);
}

}  // namespace orbitrace
