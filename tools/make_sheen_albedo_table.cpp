// Writes renderer/integrator/sheen_albedo_table.h: the sheen lobe's directional albedo E(mu) as
// sheen::integrate_albedo_table() (integrator/layers.h) integrates it, printed as exact
// hexadecimal floats, so the baked table is bit for bit what the integration gives and images are
// unchanged by baking it (test: Layers.SheenAlbedoTableIsTheIntegral). The grid's size is read
// from the header being replaced (change kRoughnessNodes / kMuNodes there first). Compile with
// the project's floating-point flags, so the integration rounds as in the renderer:
//   g++ -O3 -ffp-contract=off -fno-math-errno -fno-trapping-math -std=c++20 -DGLM_ENABLE_EXPERIMENTAL \
//       -Irenderer tools/make_sheen_albedo_table.cpp -o /tmp/sheen_table &&
//   /tmp/sheen_table > /tmp/sheen_albedo_table.h && mv /tmp/sheen_albedo_table.h renderer/integrator/
#include "integrator/layers.h"

#include <cstdio>

using namespace orbitrace;

int main() {
    const sheen::AlbedoTable e = sheen::integrate_albedo_table();
    std::printf("// Written by tools/make_sheen_albedo_table.cpp; do not edit. See integrator/layers.h (sheen::).\n");
    std::printf("#pragma once\n\nnamespace orbitrace::sheen_albedo {\n\n");
    std::printf("inline constexpr int kRoughnessNodes = %d, kMuNodes = %d;\n\n", sheen::kRoughnessNodes, sheen::kMuNodes);
    std::printf("// [sheen roughness i / %d][mu j / %d] = E(mu), exact\n", sheen::kRoughnessNodes - 1, sheen::kMuNodes - 1);
    std::printf("inline constexpr float kTable[kRoughnessNodes][kMuNodes] = {\n");
    for (int i = 0; i < sheen::kRoughnessNodes; ++i) {
        std::printf("    {");
        for (int j = 0; j < sheen::kMuNodes; ++j) std::printf("%s%af,", j % 4 == 0 ? "\n        " : " ", double(e[i][j]));
        std::printf("\n    },\n");
    }
    std::printf("};\n\n}  // namespace orbitrace::sheen_albedo\n");
    return 0;
}
