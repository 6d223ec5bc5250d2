// GGX microfacet reflection (isotropic, height-correlated Smith masking-shadowing) and Schlick's
// Fresnel weight. Directions are in the local shading frame (normal = +Z), pointing away from the
// surface.
#pragma once

#include "core/math.h"

#include <algorithm>
#include <cmath>

namespace orbitrace {

// A GGX visible normal (Heitz 2018) for roughness alpha_x along local x and alpha_y along y:
// stretch wo to the unit-roughness configuration, sample the projected hemisphere, unstretch.
inline vec3 ggx_visible_normal(const vec3& wo, float alpha_x, float alpha_y, vec2 u) {
    const vec3 vh = glm::normalize(vec3(alpha_x * wo.x, alpha_y * wo.y, wo.z));
    const float len2 = vh.x * vh.x + vh.y * vh.y;
    const vec3 t1 = len2 > 0.0f ? vec3(-vh.y, vh.x, 0.0f) / std::sqrt(len2) : vec3(1.0f, 0.0f, 0.0f);
    const vec3 t2 = glm::cross(vh, t1);
    const float r = std::sqrt(u.x);
    const float phi = 2.0f * kPi * u.y;
    const float p1 = r * std::cos(phi);
    float p2 = r * std::sin(phi);
    const float s = 0.5f * (1.0f + vh.z);
    p2 = (1.0f - s) * std::sqrt(std::max(0.0f, 1.0f - p1 * p1)) + s * p2;
    const vec3 nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0f, 1.0f - p1 * p1 - p2 * p2)) * vh;
    return glm::normalize(vec3(alpha_x * nh.x, alpha_y * nh.y, std::max(1e-6f, nh.z)));
}

// Isotropic GGX microfacet distribution with height-correlated Smith masking-shadowing.
class Ggx {
public:
    explicit Ggx(float alpha) : m_alpha(alpha), m_alpha2(alpha * alpha) {}

    float alpha() const { return m_alpha; }
    float d(float cos_h) const {
        const float c2 = cos_h * cos_h;
        const float d = c2 * (m_alpha2 - 1.0f) + 1.0f;
        return m_alpha2 / (kPi * d * d);
    }
    float lambda(float cos_t) const {
        const float c2 = cos_t * cos_t;
        const float t2 = std::max(0.0f, 1.0f - c2) / std::max(c2, 1e-12f);
        return 0.5f * (std::sqrt(1.0f + m_alpha2 * t2) - 1.0f);
    }
    float g1(float cos_t) const { return 1.0f / (1.0f + lambda(cos_t)); }
    float g2(float cos_o, float cos_i) const { return 1.0f / (1.0f + lambda(cos_o) + lambda(cos_i)); }
    // D * G2 / (4 cos_o cos_i): the specular BRDF without Fresnel.
    float brdf(const vec3& wo, const vec3& wi, const vec3& h) const { return brdf(lambda(wo.z), wo, wi, h); }
    // The same with lambda(wo.z) already known (GltfBsdf keeps it for its view): the same numbers.
    float brdf(float lambda_o, const vec3& wo, const vec3& wi, const vec3& h) const {
        return d(h.z) * (1.0f / (1.0f + lambda_o + lambda(wi.z))) / (4.0f * wo.z * wi.z);
    }
    // D_wo(h) / (4 wo.h) = G1(wo) D(h) / (4 wo.z): the density of wi = reflect(-wo, h).
    float pdf_reflected(const vec3& wo, const vec3& h) const { return pdf_reflected(g1(wo.z), wo, h); }
    // The same with g1(wo.z) already known.
    float pdf_reflected(float g1_o, const vec3& wo, const vec3& h) const {
        if (h.z <= 0.0f || glm::dot(wo, h) <= 0.0f) return 0.0f;
        return g1_o * d(h.z) / (4.0f * wo.z);
    }
    vec3 sample_visible_normal(const vec3& wo, vec2 u) const { return ggx_visible_normal(wo, m_alpha, m_alpha, u); }

private:
    float m_alpha;
    float m_alpha2;
};

// Anisotropic GGX (KHR_materials_anisotropy): roughness alpha_x along the local x axis, alpha_y
// along y, height-correlated Smith masking-shadowing, sampled by visible normals (the same
// stretch as Ggx with the two alphas). Isotropic materials use Ggx, unchanged.
class AnisoGgx {
public:
    AnisoGgx(float alpha_x, float alpha_y) : m_ax(alpha_x), m_ay(alpha_y) {}

    float d(const vec3& h) const {
        if (h.z <= 0.0f) return 0.0f;
        const float x = h.x / m_ax, y = h.y / m_ay;
        const float s = x * x + y * y + h.z * h.z;
        return 1.0f / (kPi * m_ax * m_ay * s * s);
    }
    float lambda(const vec3& w) const {
        const float z2 = std::max(w.z * w.z, 1e-12f);
        const float t2 = (m_ax * m_ax * w.x * w.x + m_ay * m_ay * w.y * w.y) / z2;
        return 0.5f * (std::sqrt(1.0f + t2) - 1.0f);
    }
    float g1(const vec3& w) const { return 1.0f / (1.0f + lambda(w)); }
    float g2(const vec3& wo, const vec3& wi) const { return 1.0f / (1.0f + lambda(wo) + lambda(wi)); }
    float brdf(const vec3& wo, const vec3& wi, const vec3& h) const { return d(h) * g2(wo, wi) / (4.0f * wo.z * wi.z); }
    float pdf_reflected(const vec3& wo, const vec3& h) const {
        if (h.z <= 0.0f || glm::dot(wo, h) <= 0.0f) return 0.0f;
        return g1(wo) * d(h) / (4.0f * wo.z);
    }
    vec3 sample_visible_normal(const vec3& wo, vec2 u) const { return ggx_visible_normal(wo, m_ax, m_ay, u); }

private:
    float m_ax, m_ay;
};

inline float schlick_weight(float c) {
    const float m = std::clamp(1.0f - c, 0.0f, 1.0f);
    const float m2 = m * m;
    return m2 * m2 * m;
}

// alpha = roughness^2, clamped away from 0 so that a "perfect mirror" stays a very sharp but
// finite lobe that MIS can still weigh.
inline float ggx_alpha(float roughness) { return std::max(roughness * roughness, 1e-3f); }

}  // namespace orbitrace
