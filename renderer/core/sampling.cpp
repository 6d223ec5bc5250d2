#include "core/sampling.h"

#include "core/simd.h"

namespace orbitrace {

ORBITRACE_SIMD_CLONES void sample_cosine_hemisphere_many(size_t n, const float* u0, const float* u1, float* x, float* y,
                                                       float* z) {
    for (size_t k = 0; k < n; ++k) {
        const vec3 w = sample_cosine_hemisphere(vec2(u0[k], u1[k]));
        x[k] = w.x;
        y[k] = w.y;
        z[k] = w.z;
    }
}

}  // namespace orbitrace
