// The glTF 2.0 metallic-roughness BRDF: Lambert diffuse plus GGX specular (height-correlated
// Smith masking-shadowing, Schlick Fresnel), blended by metallic, with KHR_materials_specular's
// dielectric f0/f90. Directions are in the local shading frame (normal = +Z), pointing away from
// the surface. Sampling uses GGX visible normals (Heitz 2018, "Sampling the GGX Distribution of
// Visible Normals"). Reflection only: transmission, clearcoat and sheen are layers.h's.
//
// The dielectric's diffuse lobe is weighted by what the specular layer leaves, per direction
// (Kelemen and Szirmay-Kalos 2001, "A Microfacet Based Coupled Specular-Matte BRDF Model"):
//   f_diffuse = base / pi * (1 - E(wo)) (1 - E(wi)) / (1 - E_avg),
// E(mu) the directional albedo of the Fresnel-weighted GGX lobe, E_avg = 2 int E(mu) mu dmu.
// Appendix B's fresnel_mix, mix(diffuse, specular, F(VdotH)), weights the diffuse lobe by
// 1 - F(VdotH) instead: at grazing views the specular lobe reflects nearly everything
// (VdotH ~ cos theta_o there) while the diffuse lobe, seen through half vectors far from
// grazing, keeps ~96 %, so a white dielectric reflected up to 1.7 times what it received
// (tests/integrator/bsdf_test.cpp). The coupling is reciprocal, keeps the specular lobe exactly
// as glTF defines it, and makes a white dielectric reflect exactly 1 at every angle and roughness
// (up to the table's interpolation error, <= 3e-3).
#pragma once

#include "core/math.h"
#include "core/sampling.h"
#include "integrator/ggx.h"
#include "integrator/ggx_albedo.h"

#include <algorithm>

namespace orbitrace {

struct BsdfSample {
    vec3 wi{0.0f};
    vec3 weight{0.0f};  // f * cos / pdf
    float pdf = 0.0f;   // solid-angle density of the whole BSDF at wi
};

class GltfBsdf {
public:
    // roughness is glTF's perceptual roughness.
    GltfBsdf(vec3 base_color, float metallic, float roughness, float ior, float specular, vec3 specular_color)
        : m_base(base_color), m_metallic(metallic), m_ggx(ggx_alpha(roughness)) {
        const float r = (ior - 1.0f) / (ior + 1.0f);
        m_f0_dielectric = glm::min(vec3(r * r) * specular_color, vec3(1.0f)) * specular;
        m_f90_dielectric = specular;
        // No specular layer at all (KHR_materials_specular factor 0, not metallic): pure Lambert,
        // evaluated without the GGX terms that would be multiplied by zero.
        m_lambert = metallic <= 0.0f && specular <= 0.0f;
        if (!m_lambert) {
            m_albedo = ggx_albedo::row(roughness);
            // The diffuse lobe's normalisation base / (pi (1 - E_avg)), per channel; 0 when the
            // specular layer reflects everything and leaves the diffuse lobe nothing.
            const vec3 e_avg = m_f0_dielectric * m_albedo.avg.a + (vec3(m_f90_dielectric) - m_f0_dielectric) * m_albedo.avg.b;
            const vec3 rest = vec3(1.0f) - e_avg;
            for (int c = 0; c < 3; ++c) m_diffuse[c] = rest[c] > 1e-6f ? m_base[c] * kInvPi / rest[c] : 0.0f;
        }
    }

    vec3 eval(const vec3& wo, const vec3& wi) const {
        if (wo.z <= 0.0f || wi.z <= 0.0f) return vec3(0.0f);
        if (m_lambert) return m_base * kInvPi;
        const vec3 h = glm::normalize(wo + wi);
        const float voh = std::max(glm::dot(wo, h), 0.0f);
        const float spec = m_ggx.brdf(wo, wi, h);
        const float s5 = schlick_weight(voh);
        const vec3 f_dielectric = m_f0_dielectric + (vec3(m_f90_dielectric) - m_f0_dielectric) * s5;
        const vec3 f_metal = m_base + (vec3(1.0f) - m_base) * s5;
        if (m_metallic >= 1.0f) return f_metal * spec;  // what the mix below gives, without the table
        const vec3 diffuse = m_diffuse * (vec3(1.0f) - dielectric_albedo(wo.z)) * (vec3(1.0f) - dielectric_albedo(wi.z));
        const vec3 dielectric = diffuse + f_dielectric * spec;
        const vec3 metal = f_metal * spec;
        return glm::mix(dielectric, metal, m_metallic);
    }

    float pdf(const vec3& wo, const vec3& wi) const {
        if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
        if (m_lambert) return pdf_cosine_hemisphere(wi.z);
        return pdf_mixture(specular_probability(wo.z), wo, wi);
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
            const vec3 h = m_ggx.sample_visible_normal(wo, u);
            wi = glm::reflect(-wo, h);
            if (wi.z <= 0.0f) return false;
        } else {
            wi = cosine_wi;
            if (wi.z <= 0.0f) return false;
        }
        out.wi = wi;
        out.pdf = pdf_mixture(ps, wo, wi);  // = pdf(wo, wi), without a second table lookup
        if (!(out.pdf > 0.0f)) return false;
        out.weight = eval(wo, wi) * wi.z / out.pdf;
        return true;
    }

    // Fresnel-weighted diffuse albedo estimate (the "albedo" AOV).
    vec3 albedo() const { return glm::mix(m_base * (vec3(1.0f) - m_f0_dielectric), m_base, m_metallic); }

    float alpha() const { return m_ggx.alpha(); }

private:
    // pdf() for a specular-lobe probability ps already computed at wo.
    float pdf_mixture(float ps, const vec3& wo, const vec3& wi) const {
        const vec3 h = glm::normalize(wo + wi);
        return ps * m_ggx.pdf_reflected(wo, h) + (1.0f - ps) * pdf_cosine_hemisphere(wi.z);
    }
    // E(mu) of the dielectric's specular layer, per channel.
    vec3 dielectric_albedo(float mu) const {
        const ggx_albedo::Entry e = ggx_albedo::at(m_albedo, mu);
        return m_f0_dielectric * e.a + (vec3(m_f90_dielectric) - m_f0_dielectric) * e.b;
    }
    // Probability of sampling the specular lobe: its share of the reflected energy at this view
    // angle (the lobes' directional albedos), so a pure Lambert material never samples GGX.
    float specular_probability(float cos_o) const {
        const ggx_albedo::Entry e = ggx_albedo::at(m_albedo, cos_o);
        const vec3 e_dielectric = m_f0_dielectric * e.a + (vec3(m_f90_dielectric) - m_f0_dielectric) * e.b;
        const vec3 e_metal = m_base * e.a + (vec3(1.0f) - m_base) * e.b;
        const float spec = (1.0f - m_metallic) * luminance(e_dielectric) + m_metallic * luminance(e_metal);
        const float diff = (1.0f - m_metallic) * luminance(m_base * (vec3(1.0f) - e_dielectric));
        if (spec <= 0.0f) return 0.0f;
        if (diff <= 0.0f) return 1.0f;
        return std::clamp(spec / (spec + diff), 0.05f, 0.95f);
    }

    vec3 m_base;
    float m_metallic;
    Ggx m_ggx;
    vec3 m_f0_dielectric{0.04f};
    float m_f90_dielectric = 1.0f;
    vec3 m_diffuse{0.0f};  // base / (pi (1 - E_avg)): the coupled diffuse lobe's constant
    ggx_albedo::Row m_albedo{};
    bool m_lambert = false;
};

}  // namespace orbitrace
