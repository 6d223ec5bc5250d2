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
//
// KHR_materials_iridescence (integrator/iridescence.h) replaces the Fresnel of both the
// dielectric and the metal by mix(F, F_film(VdotH), iridescence), as the extension says. The
// spec's rgb_mix weights the diffuse lobe by 1 - max(F_film), which creates energy for the
// reason above; here the diffuse coupling keeps its form with E(mu) the albedo of a Schlick
// Fresnel that bounds the film's from above, F0 the smallest that does at 32 angles
// (iridescence_bound below) and F90 = 1: any bound E' >= E keeps E + base (1 - E') <= 1, and
// the film's reflectance oscillates with angle, so no Schlick table gives its albedo exactly.
// Materials without the extension take exactly the code they took before.
//
// KHR_materials_anisotropy makes the specular lobe anisotropic GGX (ggx.h AnisoGgx): alpha
// mix(alpha, 1, strength^2) along the given direction, alpha across it, sampled by anisotropic
// visible normals. The diffuse coupling keeps the isotropic table at the material's roughness:
// the lobe along the rougher direction reflects less than that (GGX's single-scattering albedo
// falls with roughness), so the table's E bounds it and nothing is created (the furnace test
// in tests/integrator/anisotropy_test.cpp); the loss is the specular energy the wider lobe lacks.
#pragma once

#include "core/math.h"
#include "core/sampling.h"
#include "integrator/ggx.h"
#include "integrator/ggx_albedo.h"
#include "integrator/iridescence.h"

#include <algorithm>
#include <limits>

namespace orbitrace {

// KHR_materials_anisotropy at a shading point: strength (factor x texture B) and the direction
// of increased roughness in the local shading frame (unit xy; the integrator projects it).
struct Anisotropy {
    float strength = 0.0f;
    vec2 direction{1.0f, 0.0f};
    bool active() const { return strength > 0.0f; }
};

struct BsdfSample {
    vec3 wi{0.0f};
    vec3 weight{0.0f};  // f * cos / pdf
    float pdf = 0.0f;   // solid-angle density of the whole BSDF at wi
    float roughness = 1.0f;  // of the lobe that made wi: 1 for diffuse ones, sqrt(GGX alpha) for the others
};

class GltfBsdf {
public:
    // roughness is glTF's perceptual roughness.
    GltfBsdf(vec3 base_color, float metallic, float roughness, float ior, float specular, vec3 specular_color,
             const Iridescence& film = {}, const Anisotropy& aniso = {})
        : m_base(base_color), m_metallic(metallic), m_ggx(ggx_alpha(roughness)),
          m_aggx(aniso_alpha(roughness, aniso.strength), ggx_alpha(roughness)), m_dir(aniso.direction) {
        m_aniso = aniso.active();
        const float r = (ior - 1.0f) / (ior + 1.0f);
        m_f0_dielectric = glm::min(vec3(r * r) * specular_color, vec3(1.0f)) * specular;
        m_f90_dielectric = specular;
        m_f0_albedo = m_f0_dielectric;
        m_f90_albedo = m_f90_dielectric;
        if (film.active()) {
            m_film = film;
            m_iridescent = true;
            m_f0_albedo = iridescence_bound();
            m_f90_albedo = 1.0f;
        }
        // No specular layer at all (KHR_materials_specular factor 0, not metallic): pure Lambert,
        // evaluated without the GGX terms that would be multiplied by zero.
        m_lambert = metallic <= 0.0f && specular <= 0.0f && !film.active();
        if (!m_lambert) {
            m_albedo = ggx_albedo::row(roughness);
            // The diffuse lobe's normalisation base / (pi (1 - E_avg)), per channel; 0 when the
            // specular layer reflects everything and leaves the diffuse lobe nothing.
            const vec3 e_avg = m_f0_albedo * m_albedo.avg.a + (vec3(m_f90_albedo) - m_f0_albedo) * m_albedo.avg.b;
            const vec3 rest = vec3(1.0f) - e_avg;
            for (int c = 0; c < 3; ++c) m_diffuse[c] = rest[c] > 1e-6f ? m_base[c] * kInvPi / rest[c] : 0.0f;
        }
    }

    vec3 eval(const vec3& wo, const vec3& wi) const {
        if (wo.z <= 0.0f || wi.z <= 0.0f) return vec3(0.0f);
        if (m_lambert) return m_base * kInvPi;
        const View& v = view(wo);
        const vec3 h = glm::normalize(wo + wi);
        const float voh = std::max(glm::dot(wo, h), 0.0f);
        const float spec = m_aniso ? m_aggx.brdf(to_aniso(wo), to_aniso(wi), to_aniso(h)) : m_ggx.brdf(v.lambda_o, wo, wi, h);
        const float s5 = schlick_weight(voh);
        vec3 f_dielectric = m_f0_dielectric + (vec3(m_f90_dielectric) - m_f0_dielectric) * s5;
        vec3 f_metal = m_base + (vec3(1.0f) - m_base) * s5;
        if (m_iridescent) {
            if (m_metallic < 1.0f) f_dielectric = dielectric_film_fresnel(voh);
            if (m_metallic > 0.0f) f_metal = glm::mix(f_metal, thin_film::fresnel(m_film.ior, m_base, m_film.thickness_nm, voh), m_film.factor);
        }
        if (m_metallic >= 1.0f) return f_metal * spec;  // what the mix below gives, without the table
        const vec3 diffuse = m_diffuse * (vec3(1.0f) - v.albedo_o) * (vec3(1.0f) - dielectric_albedo(wi.z));
        const vec3 dielectric = diffuse + f_dielectric * spec;
        const vec3 metal = f_metal * spec;
        return glm::mix(dielectric, metal, m_metallic);
    }

    float pdf(const vec3& wo, const vec3& wi) const {
        if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
        if (m_lambert) return pdf_cosine_hemisphere(wi.z);
        return pdf_mixture(view(wo).ps, wo, wi);
    }

    // u_lobe picks the lobe, u the direction; cosine_wi must be sample_cosine_hemisphere(u), the
    // diffuse lobe's direction, which depends on u alone (the integrator computes it for a group
    // of paths at once, in SIMD).
    bool sample(const vec3& wo, float u_lobe, vec2 u, const vec3& cosine_wi, BsdfSample& out) const {
        if (wo.z <= 0.0f) return false;
        out.roughness = 1.0f;
        if (m_lambert) {
            out.wi = cosine_wi;
            out.pdf = pdf_cosine_hemisphere(out.wi.z);
            out.weight = m_base;  // (base / pi) * cos / (cos / pi)
            return out.pdf > 0.0f;
        }
        const float ps = view(wo).ps;
        vec3 wi;
        if (u_lobe < ps) {
            const vec3 h = m_aniso ? from_aniso(m_aggx.sample_visible_normal(to_aniso(wo), u)) : m_ggx.sample_visible_normal(wo, u);
            wi = glm::reflect(-wo, h);
            if (wi.z <= 0.0f) return false;
            out.roughness = std::sqrt(m_ggx.alpha());  // an anisotropic lobe's narrower axis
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

    // The "albedo" AOV at wo (local, wo.z > 0): a dielectric's directional albedo, what it reflects
    // of a uniform white sky (the coupled diffuse lobe's base (1 - E(wo)) plus the specular layer's
    // E(wo)), and a metal's colour (its F0). What OIDN and Cycles' denoising albedo mean: a glossy
    // surface's albedo includes its specular reflectance. The denoiser divides by it; the diffuse
    // part alone (0 in a channel of a pure green paint) magnified that channel's specular
    // reflection a hundredfold and made bright dots where such a surface met another
    // (docs/denoising.md).
    vec3 albedo(const vec3& wo) const {
        if (m_lambert) return m_base;
        const vec3 e = dielectric_albedo(std::clamp(wo.z, 0.0f, 1.0f));
        return glm::mix(m_base * (vec3(1.0f) - e) + e, m_base, m_metallic);
    }

    float alpha() const { return m_ggx.alpha(); }

private:
    // pdf() for a specular-lobe probability ps already computed at wo.
    float pdf_mixture(float ps, const vec3& wo, const vec3& wi) const {
        const vec3 h = glm::normalize(wo + wi);
        const float spec = m_aniso ? m_aggx.pdf_reflected(to_aniso(wo), to_aniso(h)) : m_ggx.pdf_reflected(view(wo).g1_o, wo, h);
        return ps * spec + (1.0f - ps) * pdf_cosine_hemisphere(wi.z);
    }
    // KHR_materials_anisotropy: the direction of increased roughness has alpha
    // mix(alpha, 1, strength^2), the one across it alpha (the extension's formulas).
    static float aniso_alpha(float roughness, float strength) {
        const float a = ggx_alpha(roughness);
        return a + (1.0f - a) * (strength * strength);
    }
    // Local directions in the frame whose x axis is the anisotropy direction, and back.
    vec3 to_aniso(const vec3& w) const { return {w.x * m_dir.x + w.y * m_dir.y, w.y * m_dir.x - w.x * m_dir.y, w.z}; }
    vec3 from_aniso(const vec3& w) const { return {w.x * m_dir.x - w.y * m_dir.y, w.x * m_dir.y + w.y * m_dir.x, w.z}; }
    // E(mu) of the dielectric's specular layer, per channel (with a film, of its bound).
    vec3 dielectric_albedo(float mu) const {
        const ggx_albedo::Entry e = ggx_albedo::at(m_albedo, mu);
        return m_f0_albedo * e.a + (vec3(m_f90_albedo) - m_f0_albedo) * e.b;
    }
    // The dielectric's Fresnel with the film: mix(specular x Schlick, F_film over the
    // dielectric's F0 x specular, factor), the extension's iridescent_dielectric_layer.
    vec3 dielectric_film_fresnel(float voh) const {
        const vec3 plain = m_f0_dielectric + (vec3(m_f90_dielectric) - m_f0_dielectric) * schlick_weight(voh);
        return glm::mix(plain, thin_film::fresnel(m_film.ior, m_f0_dielectric, m_film.thickness_nm, voh), m_film.factor);
    }
    // The smallest F0 per channel whose Schlick curve (F90 = 1) lies on or above the film's
    // dielectric Fresnel at 32 cosines from 1 to 0.03, plus 0.01 for what lies between them
    // (tests/integrator/iridescence_test.cpp checks the bound at 2000 angles, and the furnace).
    vec3 iridescence_bound() const {
        vec3 f0 = m_f0_dielectric;
        constexpr int n = 32;
        for (int k = 0; k < n; ++k) {
            const float c = 1.0f - 0.97f * float(k) / float(n - 1);
            const float s5 = schlick_weight(c);
            const vec3 f = dielectric_film_fresnel(c);
            f0 = glm::max(f0, (f - vec3(s5)) / (1.0f - s5));
        }
        return glm::min(f0 + vec3(0.01f), vec3(1.0f));
    }
    // Probability of sampling the specular lobe: its share of the reflected energy at this view
    // angle (the lobes' directional albedos), so a pure Lambert material never samples GGX.
    float specular_probability(float cos_o) const {
        const ggx_albedo::Entry e = ggx_albedo::at(m_albedo, cos_o);
        const vec3 e_dielectric = m_f0_albedo * e.a + (vec3(m_f90_albedo) - m_f0_albedo) * e.b;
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
    AnisoGgx m_aggx;
    vec2 m_dir;
    bool m_aniso = false;
    vec3 m_f0_dielectric{0.04f};
    float m_f90_dielectric = 1.0f;
    // The Fresnel the diffuse coupling and lobe choice use: the dielectric's, or with a film its bound.
    vec3 m_f0_albedo{0.04f};
    float m_f90_albedo = 1.0f;
    Iridescence m_film;
    bool m_iridescent = false;
    vec3 m_diffuse{0.0f};  // base / (pi (1 - E_avg)): the coupled diffuse lobe's constant
    // What eval, pdf and sample compute from wo.z alone, kept for the last wo.z they saw: the
    // integrator evaluates one view several times (the light sample's eval and pdf, the sampled
    // direction's pdf and eval, folded lobes'), and these were a fifth of each evaluation's
    // square roots and divisions. Each is the function it replaces of the same number, so the
    // results are the same; cos_o starts as NaN, which equals nothing. So a GltfBsdf (made per
    // shading point, on one thread's stack) is not to be shared between threads.
    struct View {
        float cos_o = std::numeric_limits<float>::quiet_NaN();
        float lambda_o = 0.0f, g1_o = 0.0f;  // Ggx::lambda(cos_o), Ggx::g1(cos_o) (isotropic lobe)
        vec3 albedo_o{0.0f};                 // dielectric_albedo(cos_o)
        float ps = 0.0f;                     // specular_probability(cos_o)
    };
    mutable View m_view;
    const View& view(const vec3& wo) const {
        if (!(m_view.cos_o == wo.z)) {
            m_view.cos_o = wo.z;
            m_view.lambda_o = m_ggx.lambda(wo.z);
            m_view.g1_o = 1.0f / (1.0f + m_view.lambda_o);  // Ggx::g1's expression
            m_view.albedo_o = dielectric_albedo(wo.z);
            m_view.ps = specular_probability(wo.z);
        }
        return m_view;
    }
    ggx_albedo::Row m_albedo{};
    bool m_lambert = false;
};

}  // namespace orbitrace
