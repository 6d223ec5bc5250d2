#include "core/sampler.h"

#include "core/sampling.h"
#include "core/simd.h"

#include <cassert>

namespace orbitrace {

// The loops are lane-independent arithmetic (ORBITRACE_SIMD_CLONES): the baseline x86-64 build
// would have no 32-bit vector multiply.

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

namespace {

ORBITRACE_SIMD_CLONES void vertex_lanes(size_t n, const uint32_t* __restrict index, DimensionSeeds s0, DimensionSeeds s1,
                                        DimensionSeeds s2, uint32_t key, uint32_t coin_dimension, float* __restrict f) {
    constexpr size_t kLanes = VertexNumbers::kLanes;
    using V = VertexNumbers;
    for (size_t k = 0; k < n; ++k) {
        const uint32_t i = index[k];
        const uint32_t h0 = Sampler::shuffled_index(i, s0), h1 = Sampler::shuffled_index(i, s1),
                       h2 = Sampler::shuffled_index(i, s2);
        const float u = Sampler::coordinate_x(h2, s2), v = Sampler::coordinate_y(h2, s2);
        const vec3 w = sample_cosine_hemisphere(vec2(u, v));
        f[V::choice_a * kLanes + k] = Sampler::coordinate_x(h0, s0);
        f[V::choice_b * kLanes + k] = Sampler::coordinate_y(h0, s0);
        f[V::light_u * kLanes + k] = Sampler::coordinate_x(h1, s1);
        f[V::light_v * kLanes + k] = Sampler::coordinate_y(h1, s1);
        f[V::bsdf_u * kLanes + k] = u;
        f[V::bsdf_v * kLanes + k] = v;
        f[V::coin * kLanes + k] = Sampler::hashed(key, i, coin_dimension);
        f[V::diffuse_x * kLanes + k] = w.x;
        f[V::diffuse_y * kLanes + k] = w.y;
        f[V::diffuse_z * kLanes + k] = w.z;
    }
}

}  // namespace

void draw_vertex_numbers(std::span<const uint32_t> index_reversed, PixelSeeds& seeds, uint32_t dimension,
                         VertexNumbers& out) {
    assert(index_reversed.size() <= VertexNumbers::kLanes);
    vertex_lanes(index_reversed.size(), index_reversed.data(), seeds.at(dimension), seeds.at(dimension + 1),
                 seeds.at(dimension + 2), seeds.key(), dimension + 3, &out.field[0][0]);
}

}  // namespace orbitrace
