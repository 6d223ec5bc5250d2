// KHR_materials_iridescence: the Fresnel reflectance of a thin dielectric film on the base
// (Belcour and Barla 2017, "A Practical Extension to Microfacet Theory for the Modeling of
// Varying Iridescence"), evaluated as the extension defines it (its "Iridescence Fresnel"
// section): Schlick reflectances at the two interfaces (outside -> film at theta_1, film -> base
// at theta_2 by Snell's law), phase shifts of 0 or pi by which side has the higher index, the
// base's index from its F0 (for metals too: no extinction), and the Airy sum's first two
// harmonics integrated against the CIE colour-matching functions in closed form (Gaussian fits
// in Fourier space), converted from XYZ to linear Rec.709. The DC term is added in RGB as it is
// (white-balanced), the harmonics through XYZ. tests/integrator/iridescence_test.cpp compares
// this with the exact Airy sum integrated wavelength by wavelength.
#pragma once

#include "core/math.h"

#include <algorithm>
#include <cmath>

namespace orbitrace {

// The film at a shading point (textures applied).
struct Iridescence {
    float factor = 0.0f;        // iridescenceFactor x iridescenceTexture.r; 0 = no film
    float ior = 1.3f;           // iridescenceIor, the film's
    float thickness_nm = 400.0f;  // mix(min, max, iridescenceThicknessTexture.g), or the maximum

    // A film of thickness 0 is no film (the extension's sample viewer fades the film's index to
    // the outside's there); treated as absent, so it costs nothing.
    bool active() const { return factor > 0.0f && thickness_nm > 0.0f; }
};

namespace thin_film {

inline float schlick(float f0, float c) {
    const float m = std::clamp(1.0f - c, 0.0f, 1.0f);
    const float m2 = m * m;
    return f0 + (1.0f - f0) * (m2 * m2 * m);
}
// Normal-incidence reflectance between indices n_t and n_i.
inline float ior_to_f0(float n_t, float n_i) {
    const float r = (n_t - n_i) / (n_t + n_i);
    return r * r;
}
// The index of a material whose F0 against air is f0 (kept below 1: f0 = 1 has no finite index).
inline float f0_to_ior(float f0) {
    const float s = std::sqrt(std::clamp(f0, 0.0f, 0.9999f));
    return (1.0f + s) / (1.0f - s);
}

// The colour-matching functions' response to a spectrum cos(2 pi opd / lambda + shift), divided
// by the integral of y-bar (the extension's evalSensitivity), in linear Rec.709; opd in nm.
inline vec3 sensitivity(float opd_nm, vec3 shift) {
    const float phase = 2.0f * kPi * opd_nm * 1.0e-9f;
    const vec3 val(5.4856e-13f, 4.4201e-13f, 5.2481e-13f);
    const vec3 pos(1.6810e+06f, 1.7953e+06f, 2.2084e+06f);
    const vec3 var(4.3278e+09f, 9.3046e+09f, 6.6121e+09f);
    vec3 xyz;
    for (int c = 0; c < 3; ++c)
        xyz[c] = val[c] * std::sqrt(2.0f * kPi * var[c]) * std::cos(pos[c] * phase + shift[c]) * std::exp(-phase * phase * var[c]);
    // x-bar's second (blue) lobe.
    xyz.x += 9.7470e-14f * std::sqrt(2.0f * kPi * 4.5282e+09f) * std::cos(2.2399e+06f * phase + shift.x) *
             std::exp(-4.5282e+09f * phase * phase);
    xyz /= 1.0685e-7f;
    return vec3(3.2404542f * xyz.x - 1.5371385f * xyz.y - 0.4985314f * xyz.z,
                -0.9692660f * xyz.x + 1.8760108f * xyz.y + 0.0415560f * xyz.z,
                0.0556434f * xyz.x - 0.2040259f * xyz.y + 1.0572252f * xyz.z);
}

// The film's reflectance at cos theta_1 = cos1 (the half vector's, from outside index 1), over a
// base of normal-incidence reflectance base_f0 (per channel), clamped to [0, 1].
inline vec3 fresnel(float film_ior, vec3 base_f0, float thickness_nm, float cos1) {
    constexpr float outside = 1.0f;
    cos1 = std::clamp(cos1, 0.0f, 1.0f);
    const float sin2_2 = (outside / film_ior) * (outside / film_ior) * (1.0f - cos1 * cos1);
    const float cos2_sq = 1.0f - sin2_2;
    if (cos2_sq <= 0.0f) return vec3(1.0f);  // total internal reflection (a film below the outside's index)
    const float cos2 = std::sqrt(cos2_sq);
    // Outside -> film.
    const float r12 = schlick(ior_to_f0(film_ior, outside), cos1);
    const float t121 = 1.0f - r12;
    const float phi12 = film_ior < outside ? kPi : 0.0f;
    const float phi21 = kPi - phi12;
    // Film -> base.
    vec3 r23, phi23;
    for (int c = 0; c < 3; ++c) {
        const float base_ior = f0_to_ior(base_f0[c] + 1e-4f);
        r23[c] = schlick(ior_to_f0(base_ior, film_ior), cos2);
        phi23[c] = base_ior < film_ior ? kPi : 0.0f;
    }
    const float opd = 2.0f * film_ior * thickness_nm * cos2;
    const vec3 phi = vec3(phi21) + phi23;
    const vec3 r123_sq = glm::clamp(r12 * r23, vec3(1e-5f), vec3(0.9999f));
    const vec3 r123 = glm::sqrt(r123_sq);
    const vec3 rs = (t121 * t121) * r23 / (vec3(1.0f) - r123_sq);
    vec3 f = vec3(r12) + rs;  // the mean over phase (m = 0)
    vec3 cm = rs - vec3(t121);
    for (int m = 1; m <= 2; ++m) {
        cm *= r123;
        f += cm * (2.0f * sensitivity(float(m) * opd, float(m) * phi));
    }
    return glm::clamp(f, vec3(0.0f), vec3(1.0f));
}

}  // namespace thin_film
}  // namespace orbitrace
