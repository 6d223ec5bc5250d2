// Rays and the robust offset of a ray origin off a surface.
#pragma once

#include "core/math.h"

#include <bit>

namespace orbitrace {

struct Ray {
    vec3 origin{0.0f};
    vec3 direction{0.0f, 0.0f, -1.0f};  // not necessarily unit for shadow rays; unit elsewhere
    float tmax = std::numeric_limits<float>::infinity();
};

// Moves a surface point off the surface along the geometric normal by a few ULPs of its
// coordinates (Waechter & Binder, "A Fast and Robust Method for Avoiding Self-Intersection",
// Ray Tracing Gems ch. 6): an integer offset far from the origin, a tiny float offset near it.
inline vec3 offset_ray_origin(const vec3& p, const vec3& ng) {
    constexpr float kOrigin = 1.0f / 32.0f, kFloatScale = 1.0f / 65536.0f, kIntScale = 256.0f;
    vec3 out;
    for (int i = 0; i < 3; ++i) {
        const int of = int(kIntScale * ng[i]);
        const int bits = std::bit_cast<int>(p[i]);
        const float pi = std::bit_cast<float>(bits + (p[i] < 0.0f ? -of : of));
        out[i] = std::abs(p[i]) < kOrigin ? p[i] + kFloatScale * ng[i] : pi;
    }
    return out;
}

}  // namespace orbitrace
