// Helpers shared by the camera tests: seeded random rotations and vectors (the seed goes into
// every failure message), rotation comparison by |dot| and angles between rotations.
#pragma once

#include "camera/camera_path.h"
#include "core/error.h"

#include <glm/ext/quaternion_exponential.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>

namespace orbitrace::test {

// Fixed seed so failures reproduce; printed by SCOPED_TRACE in each property loop.
inline constexpr std::uint32_t kSeed = 20240601u;

struct Random {
    explicit Random(std::uint32_t seed) : engine(seed) {}
    std::mt19937 engine;

    double uniform(double lo, double hi) {
        return std::uniform_real_distribution<double>(lo, hi)(engine);
    }
    dvec3 vec3(double lo, double hi) { return {uniform(lo, hi), uniform(lo, hi), uniform(lo, hi)}; }
    dvec3 unit_vector() {
        // Rejection sampling in the unit ball gives an isotropic direction.
        for (;;) {
            const dvec3 v = vec3(-1.0, 1.0);
            const double l = glm::length(v);
            if (l > 1e-3 && l <= 1.0) return v / l;
        }
    }
    dquat rotation() {
        // A normalised 4D Gaussian is uniform on the rotation group.
        std::normal_distribution<double> n;
        return glm::normalize(dquat(n(engine), n(engine), n(engine), n(engine)));
    }
};

// 1 - |dot(a, b)|: zero when a and b are the same rotation (q and -q included).
inline double rotation_mismatch(const dquat& a, const dquat& b) {
    return 1.0 - std::abs(glm::dot(glm::normalize(a), glm::normalize(b)));
}

// Angle in radians of the rotation taking a to b, accurate for tiny angles (no acos near 1).
inline double rotation_angle(const dquat& a, const dquat& b) {
    const dquat d = glm::conjugate(a) * b;
    const double s = glm::length(dvec3(d.x, d.y, d.z));
    return 2.0 * std::atan2(s, std::abs(d.w));
}

inline double vector_angle(const dvec3& a, const dvec3& b) {
    return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

inline std::string seed_trace(std::uint32_t seed) { return "seed " + std::to_string(seed); }

inline std::string shipped_path(const std::string& name) {
    return std::string(ORBITRACE_SOURCE_DIR) + "/camera_paths/" + name;
}

}  // namespace orbitrace::test

#define EXPECT_SAME_ROTATION(a, b, eps) \
    EXPECT_LE(::orbitrace::test::rotation_mismatch((a), (b)), (eps))
#define EXPECT_VEC_NEAR(a, b, eps) EXPECT_LE(glm::length((a) - (b)), (eps)) << "|" #a " - " #b "|"
