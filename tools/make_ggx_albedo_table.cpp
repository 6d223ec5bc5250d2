// Writes renderer/integrator/ggx_albedo_table.h: the directional albedo of the GGX lobe
// (integrator/ggx.h) without Fresnel (A) and weighted by Schlick's (1 - VdotH)^5 (B), on a grid
// uniform in sqrt(perceptual roughness) and in sqrt(cos theta_o), by visible-normal quadrature (a
// 512 x 512 midpoint grid per node, whose estimand G2 / G1 is bounded), and each row's average
// 2 int E mu dmu of the interpolation integrator/ggx_albedo.h reads. Reruns give identical bytes.
//   g++ -O2 -std=c++20 -Irenderer tools/make_ggx_albedo_table.cpp -o /tmp/ggx_table -ltbb &&
//   /tmp/ggx_table > renderer/integrator/ggx_albedo_table.h
#include "integrator/ggx.h"

#include <tbb/parallel_for.h>

#include <cstdio>
#include <vector>

using namespace orbitrace;

namespace {

constexpr int kRoughnessNodes = 48, kMuNodes = 64, kGrid = 512;

float node_roughness(int i) {
    const float x = float(i) / float(kRoughnessNodes - 1);
    return x * x;
}
float node_mu(int j) {
    const float x = float(j) / float(kMuNodes - 1);
    return x * x;
}

}  // namespace

int main() {
    std::vector<double> a(kRoughnessNodes * kMuNodes), b(a.size());
    tbb::parallel_for(0, int(a.size()), [&](int k) {
        const int i = k / kMuNodes, j = k % kMuNodes;
        const Ggx ggx(ggx_alpha(node_roughness(i)));
        const float mu = std::max(node_mu(j), 1e-4f);
        const vec3 wo(std::sqrt(1.0f - mu * mu), 0.0f, mu);
        const double g1 = ggx.g1(mu);
        double sa = 0.0, sb = 0.0;
        for (int p = 0; p < kGrid; ++p) {
            for (int q = 0; q < kGrid; ++q) {
                const vec3 h = ggx.sample_visible_normal(wo, vec2((p + 0.5f) / kGrid, (q + 0.5f) / kGrid));
                const vec3 wi = glm::reflect(-wo, h);
                if (wi.z <= 0.0f) continue;
                const double w = ggx.g2(mu, wi.z) / g1;  // f cos / pdf without Fresnel
                sa += w;
                sb += w * schlick_weight(glm::dot(wo, h));
            }
        }
        a[k] = sa / (double(kGrid) * kGrid);
        b[k] = sb / (double(kGrid) * kGrid);
    });
    std::printf("// Written by tools/make_ggx_albedo_table.cpp; do not edit. See integrator/ggx_albedo.h.\n");
    std::printf("#pragma once\n\nnamespace orbitrace::ggx_albedo {\n\n");
    std::printf("inline constexpr int kRoughnessNodes = %d, kMuNodes = %d;\n\n", kRoughnessNodes, kMuNodes);
    std::printf("// [sqrt(roughness) i / %d][sqrt(mu) j / %d] = {A, B}\n", kRoughnessNodes - 1, kMuNodes - 1);
    std::printf("inline constexpr float kTable[kRoughnessNodes][kMuNodes][2] = {\n");
    for (int i = 0; i < kRoughnessNodes; ++i) {
        std::printf("    {");
        for (int j = 0; j < kMuNodes; ++j)
            std::printf("%s{%.6ff, %.6ff},", j % 4 == 0 ? "\n        " : " ", float(a[i * kMuNodes + j]), float(b[i * kMuNodes + j]));
        std::printf("\n    },\n");
    }
    std::printf("};\n\n");
    // The rows as read: linear in x = sqrt(mu) between nodes, so 2 int E mu dmu = 4 int E(x) x^3 dx,
    // by a fine midpoint rule over each piece (float-exact for a cubic times a line).
    std::printf("// 2 int E(mu) mu dmu of each row as interpolated = {A_avg, B_avg}\n");
    std::printf("inline constexpr float kAverage[kRoughnessNodes][2] = {\n");
    for (int i = 0; i < kRoughnessNodes; ++i) {
        double sa = 0.0, sb = 0.0;
        const int fine = 256;
        const double h = 1.0 / (kMuNodes - 1);
        for (int j = 0; j + 1 < kMuNodes; ++j) {
            for (int s = 0; s < fine; ++s) {
                const double f = (s + 0.5) / fine, x = (j + f) * h, w = 4.0 * x * x * x * h / fine;
                sa += w * (a[i * kMuNodes + j] + f * (a[i * kMuNodes + j + 1] - a[i * kMuNodes + j]));
                sb += w * (b[i * kMuNodes + j] + f * (b[i * kMuNodes + j + 1] - b[i * kMuNodes + j]));
            }
        }
        std::printf("    {%.6ff, %.6ff},\n", float(sa), float(sb));
    }
    std::printf("};\n\n}  // namespace orbitrace::ggx_albedo\n");
}
