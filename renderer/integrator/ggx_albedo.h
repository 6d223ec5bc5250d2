// The directional albedo of the Fresnel-weighted GGX lobe, from a precomputed table: what the
// specular layer of a dielectric reflects, so that the diffuse lobe under it gets the rest.
#pragma once

#include "integrator/ggx_albedo_table.h"

#include <algorithm>
#include <cmath>

namespace orbitrace {

// Directional albedo of the GGX lobe with Schlick Fresnel F = f0 + (f90 - f0) (1 - VdotH)^5,
// linear in f0 and f90: E(mu) = f0 A(mu) + (f90 - f0) B(mu), A = int D G2 / (4 mu_o mu_i) mu_i dwi
// and B the same weighted by (1 - VdotH)^5. The table (ggx_albedo_table.h, written by
// tools/make_ggx_albedo_table.cpp) is uniform in sqrt(perceptual roughness) and in sqrt(mu),
// which crowds the nodes where E changes fastest, smooth surfaces seen at grazing angles (uniform
// in roughness, 32 nodes, a white dielectric reflected 1.011 at roughness 0.05, cos 0.01; now
// <= 1.0026 down to cos 0.01); it is read by bilinear interpolation. Its averages are 2 int E mu dmu of the interpolated rows, so the coupled
// diffuse lobe's (1 - E(wi)) integrates to exactly 1 - E_avg.
namespace ggx_albedo {

struct Entry {
    float a, b;
};
// One roughness: the two table rows it lies between, its weight on the second, and its averages.
struct Row {
    const float (*r0)[2] = nullptr;
    const float (*r1)[2] = nullptr;
    float t = 0.0f;
    Entry avg{0.0f, 0.0f};
};

inline Row row(float roughness) {
    const float x = std::sqrt(std::clamp(roughness, 0.0f, 1.0f)) * float(kRoughnessNodes - 1);
    const int i = std::min(int(x), kRoughnessNodes - 2);
    const float t = x - float(i);
    const Entry avg{kAverage[i][0] + t * (kAverage[i + 1][0] - kAverage[i][0]),
                    kAverage[i][1] + t * (kAverage[i + 1][1] - kAverage[i][1])};
    return {kTable[i], kTable[i + 1], t, avg};
}

inline Entry at(const Row& r, float mu) {
    const float x = std::sqrt(std::clamp(mu, 0.0f, 1.0f)) * float(kMuNodes - 1);
    const int j = std::min(int(x), kMuNodes - 2);
    const float f = x - float(j);
    const float a0 = r.r0[j][0] + f * (r.r0[j + 1][0] - r.r0[j][0]), a1 = r.r1[j][0] + f * (r.r1[j + 1][0] - r.r1[j][0]);
    const float b0 = r.r0[j][1] + f * (r.r0[j + 1][1] - r.r0[j][1]), b1 = r.r1[j][1] + f * (r.r1[j + 1][1] - r.r1[j][1]);
    return {a0 + r.t * (a1 - a0), b0 + r.t * (b1 - b0)};
}

// mu of table node j (the generator evaluates the lobe there, grazing nodes at mu >= 1e-4).
inline float node_mu(int j) {
    const float x = float(j) / float(kMuNodes - 1);
    return x * x;
}
inline float node_roughness(int i) {
    const float x = float(i) / float(kRoughnessNodes - 1);
    return x * x;
}

}  // namespace ggx_albedo

}  // namespace orbitrace
