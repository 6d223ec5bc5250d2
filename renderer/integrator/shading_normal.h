// Shading-normal correction for normal maps. A mapped normal tilted away from the viewer can
// reflect the view direction below the real (geometric) surface, where the path must end:
// glossy normal-mapped surfaces then lose their reflections in black rims. Production renderers
// (Cycles's "ensure valid reflection", Frostbite, Unreal) bend such a normal towards the
// geometric one, just far enough that the mirror reflection of the view direction stays
// above the surface; this is the same idea, derived here.
#pragma once

#include "core/math.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>

namespace orbitrace {

// ng: unit geometric normal on the viewer's side; wo: unit direction to the viewer
// (dot(ng, wo) > 0); n: unit shading normal (dot(n, wo) > 0). Returns n when the reflection
// of wo about n is at least `threshold` above the surface (threshold = min(0.9 * cos_o, 0.01),
// so a grazing view may reflect as grazingly), else the unit normal in the plane of ng and n,
// as close to n as possible, whose reflection of wo is exactly that high (ng if none is).
inline vec3 ensure_valid_reflection(const vec3& ng, const vec3& wo, const vec3& n) {
    const float iz = glm::dot(ng, wo);
    const float threshold = std::min(0.9f * iz, 0.01f);
    const float rz = 2.0f * glm::dot(n, wo) * glm::dot(n, ng) - iz;  // height of reflect(-wo, n)
    if (rz >= threshold) return n;
    // Frame: z = ng, x = the part of n along the surface. The new normal is (sqrt(1 - z2), sqrt(z2))
    // in (x, z); its reflection's height 2 (nx ix + nz iz) nz - iz = threshold, with nz^2 = z2,
    // squared into a quadratic in z2: a z2^2 - (a + iz t) z2 + k^2 = 0 with a = ix^2 + iz^2,
    // k = (t + iz) / 2. Squaring admits roots of the wrong sign, so each is checked unsquared.
    const vec3 tangential = n - glm::dot(n, ng) * ng;
    const float len = glm::length(tangential);
    if (!(len > 1e-7f)) return ng;
    const vec3 x = tangential / len;
    const float ix = glm::dot(wo, x);
    const float a = ix * ix + iz * iz;
    const float k = 0.5f * (threshold + iz);
    const float b = a + iz * threshold;
    const float disc = b * b - 4.0f * a * k * k;
    if (!(a > 0.0f) || disc < 0.0f) return ng;
    const float root = std::sqrt(disc);
    const float z2_now = glm::dot(n, ng) * glm::dot(n, ng);
    float best_z2 = -1.0f, best_change = 2.0f;
    for (float z2 : {(b - root) / (2.0f * a), (b + root) / (2.0f * a)}) {
        if (!(z2 > 1e-5f) || z2 > 1.0f + 1e-5f) continue;
        const float nz = std::sqrt(std::min(z2, 1.0f)), nx = std::sqrt(std::max(0.0f, 1.0f - z2));
        const float height = 2.0f * (nx * ix + nz * iz) * nz - iz;
        if (height < 0.5f * threshold) continue;  // a root of the squared equation only
        if (std::abs(z2 - z2_now) < best_change) {  // the least bent normal that works
            best_change = std::abs(z2 - z2_now);
            best_z2 = z2;
        }
    }
    if (best_z2 < 0.0f) return ng;
    const float nz = std::sqrt(std::min(best_z2, 1.0f)), nx = std::sqrt(std::max(0.0f, 1.0f - best_z2));
    return glm::normalize(nx * x + nz * ng);
}

}  // namespace orbitrace
