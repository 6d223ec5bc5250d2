// GLM aliases and small helpers shared by every module. World space is right-handed, +Y up,
// metres. Camera math is in double; per-sample rendering math in float.
#pragma once

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtx/norm.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

namespace orbitrace {

using glm::dmat3;
using glm::dmat4;
using glm::dquat;
using glm::dvec2;
using glm::dvec3;
using glm::dvec4;
using glm::mat3;
using glm::mat4;
using glm::vec2;
using glm::vec3;
using glm::vec4;

inline constexpr float kPi = std::numbers::pi_v<float>;
inline constexpr float kInvPi = 1.0f / kPi;
inline constexpr double kPiD = std::numbers::pi;

inline double radians(double deg) { return deg * (kPiD / 180.0); }
inline double degrees(double rad) { return rad * (180.0 / kPiD); }

inline bool all_finite(const dvec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
inline bool all_finite(const vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

inline float max_component(const vec3& v) { return std::max(v.x, std::max(v.y, v.z)); }
inline float luminance(const vec3& c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }

// An orthonormal basis around a unit normal (Duff et al. 2017, "Building an Orthonormal
// Basis, Revisited"): branchless and continuous except at n.z = -0 / +0.
struct Frame {
    vec3 t, b, n;
    static Frame from_normal(const vec3& n) {
        const float sign = std::copysign(1.0f, n.z);
        const float a = -1.0f / (sign + n.z);
        const float b = n.x * n.y * a;
        return {vec3(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x),
                vec3(b, sign + n.y * n.y * a, -n.y), n};
    }
    vec3 to_local(const vec3& v) const { return {glm::dot(v, t), glm::dot(v, b), glm::dot(v, n)}; }
    vec3 to_world(const vec3& v) const { return t * v.x + b * v.y + n * v.z; }
};

}  // namespace orbitrace
