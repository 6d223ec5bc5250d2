// The glTF 2.0 metallic-roughness BRDF: Lambert diffuse plus GGX specular (height-correlated
// Smith masking-shadowing, Schlick Fresnel), blended by metallic, with KHR_materials_specular's
// dielectric f0/f90. Directions are in the local shading frame (normal = +Z), pointing away from
// the surface. Sampling uses GGX visible normals (Heitz 2018, "Sampling the GGX Distribution of
// Visible Normals"). Reflection only: glTF core has no transmission.
#pragma once

#include "core/math.h"
#include "core/sampling.h"

namespace orbitrace {

struct BsdfSample {
    vec3 wi{0.0f};
    vec3 weight{0.0f};  // f * cos / pdf
    float pdf = 0.0f;   // solid-angle density of the whole BSDF at wi
};

class GltfBsdf {
public:
    // roughness is glTF's perceptual roughness; alpha = roughness^2 (clamped away from 0 so
    // that a "perfect mirror" stays a very sharp but finite lobe that MIS can still weigh).
    GltfBsdf(vec3 base_color, float metallic, float roughness, float ior, float specular, vec3 specular_color)
        : m_base(base_color), m_metallic(metallic) {
        const float a = std::max(roughness * roughness, 1e-3f);
        m_alpha2 = a * a;
        m_alpha = a;
        const float r = (ior - 1.0f) / (ior + 1.0f);
        m_f0_dielectric = glm::min(vec3(r * r) * specular_color, vec3(1.0f)) * specular;
        m_f90_dielectric = specular;
        // No specular layer at all (KHR_materials_specular factor 0, not metallic): pure Lambert,
        // evaluated without the GGX terms that would be multiplied by zero.
        m_lambert = metallic <= 0.0f && specular <= 0.0f;
    }

    vec3 eval(const vec3& wo, const vec3& wi) const {
        if (wo.z <= 0.0f || wi.z <= 0.0f) return vec3(0.0f);
        if (m_lambert) return m_base * kInvPi;
        const vec3 h = glm::normalize(wo + wi);
        const float voh = std::max(glm::dot(wo, h), 0.0f);
        const float spec = ggx_d(h.z) * smith_g2(wo.z, wi.z) / (4.0f * wo.z * wi.z);
        const float s5 = schlick_weight(voh);
        const vec3 f_dielectric = m_f0_dielectric + (vec3(m_f90_dielectric) - m_f0_dielectric) * s5;
        const vec3 f_metal = m_base + (vec3(1.0f) - m_base) * s5;
        const vec3 dielectric = (vec3(1.0f) - f_dielectric) * m_base * kInvPi + f_dielectric * spec;
        const vec3 metal = f_metal * spec;
        return glm::mix(dielectric, metal, m_metallic);
    }

    float pdf(const vec3& wo, const vec3& wi) const {
        if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
        if (m_lambert) return pdf_cosine_hemisphere(wi.z);
        const float ps = specular_probability(wo.z);
        const vec3 h = glm::normalize(wo + wi);
        return ps * pdf_specular(wo, h) + (1.0f - ps) * pdf_cosine_hemisphere(wi.z);
    }

    // u_lobe picks the lobe, u the direction; cosine_wi must be sample_cosine_hemisphere(u), the
    // diffuse lobe's direction, which depends on u alone (the integrator computes it for a group
    // of paths at once, in SIMD).
    bool sample(const vec3& wo, float u_lobe, vec2 u, const vec3& cosine_wi, BsdfSample& out) const {
        if (wo.z <= 0.0f) return false;
        if (m_lambert) {
            out.wi = cosine_wi;
            out.pdf = pdf_cosine_hemisphere(out.wi.z);
            out.weight = m_base;  // (base / pi) * cos / (cos / pi)
            return out.pdf > 0.0f;
        }
        const float ps = specular_probability(wo.z);
        vec3 wi;
        if (u_lobe < ps) {
            const vec3 h = sample_visible_normal(wo, u);
            wi = glm::reflect(-wo, h);
            if (wi.z <= 0.0f) return false;
        } else {
            wi = cosine_wi;
            if (wi.z <= 0.0f) return false;
        }
        out.wi = wi;
        out.pdf = pdf(wo, wi);
        if (!(out.pdf > 0.0f)) return false;
        out.weight = eval(wo, wi) * wi.z / out.pdf;
        return true;
    }

    // Fresnel-weighted diffuse albedo estimate (the "albedo" AOV and a cheap lobe weight).
    vec3 albedo() const { return glm::mix(m_base * (vec3(1.0f) - m_f0_dielectric), m_base, m_metallic); }

    float alpha() const { return m_alpha; }

private:
    static float schlick_weight(float c) {
        const float m = std::clamp(1.0f - c, 0.0f, 1.0f);
        const float m2 = m * m;
        return m2 * m2 * m;
    }
    float ggx_d(float cos_h) const {
        const float c2 = cos_h * cos_h;
        const float d = c2 * (m_alpha2 - 1.0f) + 1.0f;
        return m_alpha2 / (kPi * d * d);
    }
    float smith_lambda(float cos_t) const {
        const float c2 = cos_t * cos_t;
        const float t2 = std::max(0.0f, 1.0f - c2) / std::max(c2, 1e-12f);
        return 0.5f * (std::sqrt(1.0f + m_alpha2 * t2) - 1.0f);
    }
    float smith_g1(float cos_t) const { return 1.0f / (1.0f + smith_lambda(cos_t)); }
    float smith_g2(float cos_o, float cos_i) const {  // height-correlated
        return 1.0f / (1.0f + smith_lambda(cos_o) + smith_lambda(cos_i));
    }
    // D_wo(h) / (4 wo.h) = G1(wo) D(h) / (4 wo.z): the density of wi = reflect(-wo, h).
    float pdf_specular(const vec3& wo, const vec3& h) const {
        if (h.z <= 0.0f || glm::dot(wo, h) <= 0.0f) return 0.0f;
        return smith_g1(wo.z) * ggx_d(h.z) / (4.0f * wo.z);
    }
    vec3 sample_visible_normal(const vec3& wo, vec2 u) const {
        // Stretch to the unit-roughness configuration, sample the projected hemisphere, unstretch.
        const vec3 vh = glm::normalize(vec3(m_alpha * wo.x, m_alpha * wo.y, wo.z));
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
        return glm::normalize(vec3(m_alpha * nh.x, m_alpha * nh.y, std::max(1e-6f, nh.z)));
    }
    // Probability of sampling the specular lobe: its share of the expected reflected energy
    // at this view angle (Schlick at cos_o), so a pure Lambert material never samples GGX.
    float specular_probability(float cos_o) const {
        const float s5 = schlick_weight(cos_o);
        const float fd = luminance(m_f0_dielectric + (vec3(m_f90_dielectric) - m_f0_dielectric) * s5);
        const float fm = luminance(m_base + (vec3(1.0f) - m_base) * s5);
        const float spec = (1.0f - m_metallic) * fd + m_metallic * fm;
        const float diff = (1.0f - m_metallic) * (1.0f - fd) * luminance(m_base);
        if (spec <= 0.0f) return 0.0f;
        if (diff <= 0.0f) return 1.0f;
        return std::clamp(spec / (spec + diff), 0.05f, 0.95f);
    }

    vec3 m_base;
    float m_metallic;
    float m_alpha = 1.0f;
    float m_alpha2 = 1.0f;
    vec3 m_f0_dielectric{0.04f};
    float m_f90_dielectric = 1.0f;
    bool m_lambert = false;
};

}  // namespace orbitrace
