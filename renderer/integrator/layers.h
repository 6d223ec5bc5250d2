// The glTF BSDF with the lobes of KHR_materials_transmission (+ _volume, _ior), _clearcoat and
// _sheen, for materials that have any of them (Material::layered); others shade with GltfBsdf
// alone, exactly as before. Directions are in the base's local shading frame (normal = +Z, on
// the viewer's side), pointing away from the surface; wi.z < 0 is transmission.
//
// The layering follows the extensions' specs, made reciprocal and energy-conserving the way the
// base's diffuse coupling is (bsdf.h):
//
//   f = f_coat + A(wo) A(wi) [ f_sheen + S(wo, wi) ((1 - m)(1 - T) f_dielectric + m f_metal + (1 - m) T f_transmission) ]
//
// - f_coat: KHR_materials_clearcoat's GGX lobe (ior 1.5, Schlick on the half vector) times
//   clearcoatFactor, about the clearcoat normal. The spec's fresnel_coat weights what is under
//   the coat by 1 - factor F(NdotV), which depends on the view alone; here it is
//   A(w) = 1 - factor E_coat(w), E_coat the coat lobe's directional albedo (ggx_albedo.h), at
//   both ends, so that f is reciprocal and the coat and what it lets through sum to at most 1.
// - f_sheen: KHR_materials_sheen's Charlie distribution (Estevez and Kulla 2017) with the
//   Neubelt-Pettineo visibility the spec suggests, times sheenColor; the base under it is scaled
//   by the spec's albedo scaling S = min(1 - max(sheenColor) E_sheen(NdotV), 1 - max(sheenColor)
//   E_sheen(NdotL)), E_sheen the sheen lobe's directional albedo (tabulated, sheen_albedo_table.h; where
//   that visibility would make the lobe reflect more than 1, it is scaled down: sheen:: below).
// - f_transmission: a rough dielectric interface (Walter et al. 2007, "Microfacet Models for
//   Refraction through Rough Surfaces"): GGX with roughness, exact dielectric Fresnel of ior,
//   reflection F and refraction 1 - F per microfacet, sampled by visible normals, tinted by the
//   base colour at each crossing (as glTF and Cycles do). Thin-walled (no KHR_materials_volume,
//   or thickness 0): the light leaves on the other side in the direction it came (entry and exit
//   refraction cancel), so the transmitted lobe is the reflected one mirrored through the
//   surface. The BTDF is written for the path's throughput as importance (pbrt-v4's
//   TransportMode::Importance): without radiance's 1/eta^2 compression, which cancels for every
//   path that enters and leaves a volume (camera and lights outside it) and keeps a sample's
//   weight <= 1 for Russian roulette inside glass. Lights inside glass are seen 1/ior^2 too
//   bright from outside the way glTF viewers and Cycles show them.
// - KHR_materials_specular does not change the transmission lobe's Fresnel (the exact one of ior).
#pragma once

#include "core/math.h"
#include "core/sampling.h"
#include "integrator/bsdf.h"
#include "integrator/ggx.h"
#include "integrator/ggx_albedo.h"
#include "integrator/sheen_albedo_table.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace orbitrace {

// Unpolarised Fresnel reflectance of a dielectric interface, cos_i >= 0 on the incident side,
// eta = n_transmitted / n_incident; 1 under total internal reflection.
inline float fresnel_dielectric(float cos_i, float eta) {
    cos_i = std::clamp(cos_i, 0.0f, 1.0f);
    const float sin2_t = (1.0f - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.0f) return 1.0f;
    const float cos_t = std::sqrt(1.0f - sin2_t);
    const float rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    const float rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    return 0.5f * (rs * rs + rp * rp);
}

// A rough dielectric interface (reflection and transmission), see above.
class DielectricBsdf {
public:
    // eta = n on wi's transmitted side / n on wo's side (ior entering, 1 / ior leaving); thin:
    // thin-walled (eta then only sets the Fresnel).
    DielectricBsdf(float roughness, float eta, bool thin, vec3 tint)
        : m_ggx(ggx_alpha(roughness)), m_eta(eta), m_thin(thin), m_tint(tint) {}

    vec3 eval(const vec3& wo, const vec3& wi) const {
        if (wo.z <= 0.0f || wi.z == 0.0f) return vec3(0.0f);
        if (wi.z > 0.0f) {
            const vec3 h = glm::normalize(wo + wi);
            return vec3(fresnel_dielectric(glm::dot(wo, h), m_eta) * m_ggx.brdf(wo, wi, h));
        }
        if (m_thin) {
            const vec3 m(wi.x, wi.y, -wi.z);
            const vec3 h = glm::normalize(wo + m);
            return m_tint * ((1.0f - fresnel_dielectric(glm::dot(wo, h), m_eta)) * m_ggx.brdf(wo, m, h));
        }
        vec3 h;
        float denom;
        if (!refraction_half_vector(wo, wi, h, denom)) return vec3(0.0f);
        const float oh = glm::dot(wo, h), ih = glm::dot(wi, h);
        const float t = 1.0f - fresnel_dielectric(oh, m_eta);
        return m_tint * (t * m_ggx.d(h.z) * m_ggx.g2(wo.z, wi.z) * std::abs(ih * oh) / (wo.z * -wi.z * denom));
    }

    float pdf(const vec3& wo, const vec3& wi) const {
        if (wo.z <= 0.0f || wi.z == 0.0f) return 0.0f;
        if (wi.z > 0.0f) {
            const vec3 h = glm::normalize(wo + wi);
            return fresnel_dielectric(glm::dot(wo, h), m_eta) * m_ggx.pdf_reflected(wo, h);
        }
        if (m_thin) {
            const vec3 m(wi.x, wi.y, -wi.z);
            const vec3 h = glm::normalize(wo + m);
            return (1.0f - fresnel_dielectric(glm::dot(wo, h), m_eta)) * m_ggx.pdf_reflected(wo, h);
        }
        vec3 h;
        float denom;
        if (!refraction_half_vector(wo, wi, h, denom)) return 0.0f;
        const float oh = glm::dot(wo, h), ih = glm::dot(wi, h);
        const float t = 1.0f - fresnel_dielectric(oh, m_eta);
        // Visible-normal density G1(wo) max(0, wo.h) D(h) / wo.z, times |dh/dwi| = |wi.h| / denom.
        return t * m_ggx.g1(wo.z) * oh * m_ggx.d(h.z) / wo.z * std::abs(ih) / denom;
    }

    // u_choice picks reflection (with probability F of the sampled microfacet) or transmission.
    bool sample_direction(const vec3& wo, float u_choice, vec2 u, vec3& wi) const {
        if (wo.z <= 0.0f) return false;
        const vec3 h = m_ggx.sample_visible_normal(wo, u);
        const float oh = glm::dot(wo, h);
        const float f = fresnel_dielectric(oh, m_eta);
        if (u_choice < f) {
            wi = glm::reflect(-wo, h);
            return wi.z > 0.0f;
        }
        if (m_thin) {
            const vec3 r = glm::reflect(-wo, h);
            wi = vec3(r.x, r.y, -r.z);
            return r.z > 0.0f;
        }
        // Snell's law about h: wi = -wo / eta + (oh / eta - cos_t) h.
        const float inv = 1.0f / m_eta;
        const float sin2_t = inv * inv * std::max(0.0f, 1.0f - oh * oh);
        if (sin2_t >= 1.0f) return false;  // total internal reflection (f = 1: not reached)
        const float cos_t = std::sqrt(1.0f - sin2_t);
        wi = glm::normalize(-wo * inv + (oh * inv - cos_t) * h);
        return wi.z < 0.0f;
    }

    float alpha() const { return m_ggx.alpha(); }

private:
    // The generalised half vector of a refraction (h = normalize(wo + eta wi), on wo's side) and
    // (wi.h + wo.h / eta)^2; false when wo and wi are not on the two sides of that microfacet.
    bool refraction_half_vector(const vec3& wo, const vec3& wi, vec3& h, float& denom) const {
        vec3 hv = wo + m_eta * wi;
        if (glm::length2(hv) < 1e-12f) return false;
        hv = glm::normalize(hv);
        if (hv.z < 0.0f) hv = -hv;
        const float oh = glm::dot(wo, hv), ih = glm::dot(wi, hv);
        if (oh <= 0.0f || ih >= 0.0f) return false;
        const float s = ih + oh / m_eta;
        denom = s * s;
        if (!(denom > 0.0f)) return false;
        h = hv;
        return true;
    }

    Ggx m_ggx;
    float m_eta;
    bool m_thin;
    vec3 m_tint;
};

// KHR_materials_sheen's Charlie lobe without its colour, and its directional albedo.
namespace sheen {

// sheenRoughness below this is taken as this: the Charlie distribution's exponent 1 / alpha
// grows without bound at 0 (the spec's sample viewer clamps likewise).
constexpr float kMinRoughness = 0.07f;

inline float distribution(float roughness, float cos_h) {
    const float r = std::max(roughness, kMinRoughness);
    const float inv_alpha = 1.0f / (r * r);
    const float sin2 = std::max(0.0f, 1.0f - cos_h * cos_h);
    return (2.0f + inv_alpha) * std::pow(sin2, 0.5f * inv_alpha) * (0.5f * kInvPi);
}
// D V with the Neubelt-Pettineo visibility V = 1 / (4 (NdotL + NdotV - NdotL NdotV)).
inline float brdf(float roughness, const vec3& wo, const vec3& wi) {
    if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
    const vec3 h = glm::normalize(wo + wi);
    return distribution(roughness, h.z) / (4.0f * (wi.z + wo.z - wi.z * wo.z));
}

// E(mu) = integral of brdf cos over the hemisphere, on a grid uniform in roughness and in mu,
// by a midpoint rule in cos theta_i and phi, 128 x 128, in double (deterministic). The
// Neubelt-Pettineo visibility is no masking function: for smooth sheens seen at grazing angles
// the lobe reflects more than it receives (E up to 1.8 at roughness 0.1, cos 0.05), so the
// integrator's lobe is brdf / max(1, E(mu_o), E(mu_i)), which is reciprocal and reflects
// min(E, 1) at most.
//
// The integration (8 M evaluations of brdf, a powf each) took ~0.2 s of CPU at the first sheen
// shade of every process, ~40 % of a warm ToyCar frame task's start-up (docs/performance.md), so
// it is baked: tools/make_sheen_albedo_table.cpp writes integrate_albedo_table() into
// integrator/sheen_albedo_table.h as exact hexadecimal floats, and the test
// Layers.SheenAlbedoTableIsTheIntegral holds the two equal bit for bit (rerun the tool when
// brdf() changes).
constexpr int kRoughnessNodes = sheen_albedo::kRoughnessNodes, kMuNodes = sheen_albedo::kMuNodes;
using AlbedoTable = std::array<std::array<float, kMuNodes>, kRoughnessNodes>;
inline AlbedoTable integrate_albedo_table() {
    AlbedoTable e{};
    constexpr int n = 128;
    for (int i = 0; i < kRoughnessNodes; ++i) {
        const float r = float(i) / float(kRoughnessNodes - 1);
        for (int j = 0; j < kMuNodes; ++j) {
            const float mu = std::max(float(j) / float(kMuNodes - 1), 1e-3f);
            const vec3 wo(std::sqrt(1.0f - mu * mu), 0.0f, mu);
            double sum = 0.0;
            for (int a = 0; a < n; ++a) {
                const float c = (float(a) + 0.5f) / float(n), s = std::sqrt(1.0f - c * c);
                for (int b = 0; b < n; ++b) {
                    const float phi = kPi * (float(b) + 0.5f) / float(n);  // symmetric in phi: half the circle, twice
                    const vec3 wi(s * std::cos(phi), s * std::sin(phi), c);
                    sum += double(brdf(r, wo, wi)) * c;
                }
            }
            e[i][j] = float(sum * (1.0 / n) * (2.0 * kPiD / n));
        }
    }
    return e;
}
// E(mu) as integrated (may exceed 1).
inline float raw_albedo(float roughness, float mu) {
    const auto& e = sheen_albedo::kTable;
    const float x = std::clamp(roughness, 0.0f, 1.0f) * float(kRoughnessNodes - 1);
    const float y = std::clamp(mu, 0.0f, 1.0f) * float(kMuNodes - 1);
    const int i = std::min(int(x), kRoughnessNodes - 2), j = std::min(int(y), kMuNodes - 2);
    const float fx = x - float(i), fy = y - float(j);
    const float e0 = e[i][j] + fy * (e[i][j + 1] - e[i][j]);
    const float e1 = e[i + 1][j] + fy * (e[i + 1][j + 1] - e[i + 1][j]);
    return e0 + fx * (e1 - e0);
}
// What the integrator's lobe reflects: min(E, 1).
inline float albedo(float roughness, float mu) { return std::min(1.0f, raw_albedo(roughness, mu)); }
// The integrator's lobe: brdf / max(1, E(mu_o), E(mu_i)), never reflecting more than it receives.
inline float normalized_brdf(float roughness, const vec3& wo, const vec3& wi) {
    const float f = brdf(roughness, wo, wi);
    if (f <= 0.0f) return 0.0f;
    return f / std::max(1.0f, std::max(raw_albedo(roughness, wo.z), raw_albedo(roughness, wi.z)));
}

}  // namespace sheen

// The extension lobes' parameters at a shading point (textures applied).
struct LayerParams {
    float transmission = 0.0f;
    bool thin = true;             // no volume behind the surface
    float eta = 1.5f;             // n behind / n in front of the viewer's side (ior or 1 / ior)
    float clearcoat = 0.0f;
    float clearcoat_roughness = 0.0f;
    vec3 coat_normal{0.0f, 0.0f, 1.0f};  // in the base's local frame
    vec3 sheen_color{0.0f};
    float sheen_roughness = 0.0f;
    Iridescence iridescence;  // KHR_materials_iridescence's film on the base (bsdf.h); not on the transmission lobe
    Anisotropy anisotropy;    // KHR_materials_anisotropy on the base's specular lobe (bsdf.h); not on transmission
};

class LayeredBsdf {
public:
    // The base's parameters as GltfBsdf takes them; p the lobes on top.
    LayeredBsdf(vec3 base_color, float metallic, float roughness, float ior, float specular, vec3 specular_color,
                const LayerParams& p)
        : m_w_base(metallic + (1.0f - metallic) * (1.0f - p.transmission)),
          m_w_trans((1.0f - metallic) * p.transmission),
          // The base without transmission, reweighted: w_base GltfBsdf(m') = (1 - m)(1 - T) f_dielectric + m f_metal.
          m_base(base_color, m_w_base > 0.0f ? metallic / m_w_base : 1.0f, roughness, ior, specular, specular_color,
                 p.iridescence, p.anisotropy),
          m_trans(roughness, p.eta, p.thin, base_color),
          m_coat(ggx_alpha(p.clearcoat_roughness)),
          m_coat_frame(Frame::from_normal(p.coat_normal)),
          m_coat_weight(p.clearcoat),
          m_sheen_color(p.sheen_color),
          m_sheen_max(max_component(p.sheen_color)),
          m_sheen_roughness(p.sheen_roughness),
          m_base_color(base_color) {
        m_coat_tilted = p.coat_normal.z < 1.0f - 1e-6f;
        if (m_coat_weight > 0.0f) m_coat_albedo = ggx_albedo::row(p.clearcoat_roughness);
    }

    vec3 eval(const vec3& wo, const vec3& wi) const {
        if (wo.z <= 0.0f || wi.z == 0.0f) return vec3(0.0f);
        const vec3 wi_up(wi.x, wi.y, std::abs(wi.z));
        const float a = coat_pass(wo) * coat_pass(wi_up);
        const float s = std::min(sheen_pass(wo.z), sheen_pass(wi_up.z));
        if (wi.z < 0.0f) return m_w_trans > 0.0f ? (a * s * m_w_trans) * m_trans.eval(wo, wi) : vec3(0.0f);
        vec3 under = vec3(0.0f);
        if (m_w_base > 0.0f) under += m_w_base * m_base.eval(wo, wi);
        if (m_w_trans > 0.0f) under += m_w_trans * m_trans.eval(wo, wi);
        vec3 f = a * (s * under);
        if (m_sheen_max > 0.0f) f += a * m_sheen_color * sheen::normalized_brdf(m_sheen_roughness, wo, wi);
        if (m_coat_weight > 0.0f) f += vec3(coat_eval(wo, wi));
        return f;
    }

    float pdf(const vec3& wo, const vec3& wi) const {
        if (wo.z <= 0.0f || wi.z == 0.0f) return 0.0f;
        const Probabilities p = probabilities(wo);
        float pdf = 0.0f;
        if (wi.z > 0.0f) {
            if (p.coat > 0.0f) pdf += p.coat * coat_pdf(wo, wi);
            if (p.sheen > 0.0f) pdf += p.sheen * pdf_cosine_hemisphere(wi.z);
            if (p.base > 0.0f) pdf += p.base * m_base.pdf(wo, wi);
        }
        if (p.trans > 0.0f) pdf += p.trans * m_trans.pdf(wo, wi);
        return pdf;
    }

    // As GltfBsdf::sample (cosine_wi = sample_cosine_hemisphere(u)).
    bool sample(const vec3& wo, float u_lobe, vec2 u, const vec3& cosine_wi, BsdfSample& out) const {
        if (wo.z <= 0.0f) return false;
        const Probabilities p = probabilities(wo);
        vec3 wi;
        // u_lobe picks the lobe, and rescaled to [0, 1) what the lobe chooses inside.
        float x = u_lobe;
        out.roughness = 1.0f;
        if (x < p.coat) {
            if (!coat_sample(wo, u, wi)) return false;
            out.roughness = std::sqrt(m_coat.alpha());
        } else if ((x -= p.coat) < p.sheen) {
            wi = cosine_wi;
        } else if ((x -= p.sheen) < p.base) {
            BsdfSample bs;
            if (!m_base.sample(wo, std::min(x / p.base, 0.99999994f), u, cosine_wi, bs)) return false;
            wi = bs.wi;
            out.roughness = bs.roughness;
        } else {
            x -= p.base;
            if (!(p.trans > 0.0f) || !m_trans.sample_direction(wo, std::min(x / p.trans, 0.99999994f), u, wi)) return false;
            out.roughness = std::sqrt(m_base.alpha());  // the transmission lobe has the base's roughness
        }
        if (wi.z == 0.0f) return false;
        out.wi = wi;
        out.pdf = pdf(wo, wi);
        if (!(out.pdf > 0.0f)) return false;
        out.weight = eval(wo, wi) * (std::abs(wi.z) / out.pdf);
        return true;
    }

    bool transmits() const { return m_w_trans > 0.0f; }
    // The "albedo" AOV (GltfBsdf::albedo): an estimate of the layers' directional albedo at wo, as
    // eval stacks them: the coat's E(wo) over what it lets through both ways (at wo, and on
    // average over the light's directions) of the sheen's and of the base's, the transmitted
    // part by its tint (tests/integrator/layers_test.cpp compares it with sample()).
    vec3 albedo(const vec3& wo) const {
        vec3 under(0.0f);
        if (m_w_base > 0.0f) under += m_w_base * m_base.albedo(wo);
        if (m_w_trans > 0.0f) under += m_w_trans * m_base_color;
        const float mu = std::clamp(wo.z, 0.0f, 1.0f);
        // eval lets min(sheen_pass(wo), sheen_pass(wi)) of the base through: averaged over
        // cosine-weighted light directions (8 midpoints in cos^2), for the AOV alone.
        float through = 1.0f;
        if (m_sheen_max > 0.0f) {
            const float at_view = sheen_pass(mu);
            through = 0.0f;
            for (int k = 0; k < 8; ++k) through += std::min(at_view, sheen_pass(std::sqrt((float(k) + 0.5f) / 8.0f)));
            through /= 8.0f;
        }
        vec3 a = through * under;
        if (m_sheen_max > 0.0f) a += m_sheen_color * sheen::albedo(m_sheen_roughness, mu);
        if (m_coat_weight > 0.0f) {
            const float coat_avg = 0.04f * m_coat_albedo.avg.a + 0.96f * m_coat_albedo.avg.b;
            a = a * (coat_pass(wo) * (1.0f - m_coat_weight * coat_avg)) + vec3(m_coat_weight * coat_albedo(wo));
        }
        return a;
    }

private:
    struct Probabilities {
        float coat = 0.0f, sheen = 0.0f, base = 0.0f, trans = 0.0f;
    };
    // Each lobe's share of what the layers reflect at wo (the base and transmission lobes by their weights).
    Probabilities probabilities(const vec3& wo) const {
        Probabilities p;
        const float e_coat = m_coat_weight > 0.0f ? m_coat_weight * coat_albedo(wo) : 0.0f;
        const float rest = 1.0f - e_coat;
        const float e_sheen = m_sheen_max > 0.0f ? m_sheen_max * sheen::albedo(m_sheen_roughness, wo.z) : 0.0f;
        p.coat = e_coat;
        p.sheen = rest * e_sheen;
        // The base by its weight and, roughly, its colour (at least 0.1: its specular layer), so a
        // coat over a dark base is sampled more.
        const float under = rest * (1.0f - e_sheen) * std::clamp(luminance(m_base_color), 0.1f, 1.0f);
        p.base = under * m_w_base;
        p.trans = under * m_w_trans;
        const float sum = p.coat + p.sheen + p.base + p.trans;
        if (!(sum > 0.0f)) return {0.0f, 0.0f, 1.0f, 0.0f};
        const float inv = 1.0f / sum;
        p.coat *= inv;
        p.sheen *= inv;
        p.base *= inv;
        p.trans *= inv;
        return p;
    }

    // Directions in the coat's frame (its normal may be mapped apart from the base's).
    vec3 to_coat(const vec3& w) const { return m_coat_tilted ? m_coat_frame.to_local(w) : w; }
    float coat_albedo(const vec3& w) const {
        const ggx_albedo::Entry e = ggx_albedo::at(m_coat_albedo, std::abs(to_coat(w).z));
        return 0.04f * e.a + 0.96f * e.b;
    }
    // What the coat lets through in direction w (1 - factor E_coat).
    float coat_pass(const vec3& w) const { return m_coat_weight > 0.0f ? 1.0f - m_coat_weight * coat_albedo(w) : 1.0f; }
    float sheen_pass(float mu) const {
        return m_sheen_max > 0.0f ? 1.0f - m_sheen_max * sheen::albedo(m_sheen_roughness, mu) : 1.0f;
    }
    // The coat lobe as a BSDF about the base's normal: its own f times cos_coat / cos_base, so
    // that the integrator's f |wi.z| is the coat's f cos_coat.
    float coat_eval(const vec3& wo, const vec3& wi) const {
        const vec3 o = to_coat(wo), i = to_coat(wi);
        if (o.z <= 0.0f || i.z <= 0.0f) return 0.0f;
        const vec3 h = glm::normalize(o + i);
        const float fr = 0.04f + 0.96f * schlick_weight(glm::dot(o, h));
        const float f = m_coat_weight * fr * m_coat.brdf(o, i, h);
        return m_coat_tilted ? f * i.z / std::max(wi.z, 1e-6f) : f;
    }
    float coat_pdf(const vec3& wo, const vec3& wi) const {
        const vec3 o = to_coat(wo), i = to_coat(wi);
        if (o.z <= 0.0f || i.z <= 0.0f) return 0.0f;
        return m_coat.pdf_reflected(o, glm::normalize(o + i));
    }
    bool coat_sample(const vec3& wo, vec2 u, vec3& wi) const {
        const vec3 o = to_coat(wo);
        if (o.z <= 0.0f) return false;
        const vec3 i = glm::reflect(-o, m_coat.sample_visible_normal(o, u));
        if (i.z <= 0.0f) return false;
        wi = m_coat_tilted ? m_coat_frame.to_world(i) : i;
        return wi.z > 0.0f;
    }

    float m_w_base, m_w_trans;
    GltfBsdf m_base;
    DielectricBsdf m_trans;
    Ggx m_coat;
    Frame m_coat_frame;
    float m_coat_weight;
    bool m_coat_tilted = false;
    ggx_albedo::Row m_coat_albedo{};
    vec3 m_sheen_color;
    float m_sheen_max;
    float m_sheen_roughness;
    vec3 m_base_color;
};

}  // namespace orbitrace
