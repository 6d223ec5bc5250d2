// KHR_materials_pbrSpecularGlossiness converted to metallic-roughness as Khronos's conversion
// (the extension's "specular-glossiness to metallic-roughness" appendix) does: metallic solved
// from the perceived brightness of the diffuse and specular colours, the base colour blended
// between what the diffuse and what the specular imply, roughness = 1 - glossiness. The loader
// applies it to the factors of an untextured material; with a diffuseTexture or a
// specularGlossinessTexture the shading code applies it at every shading point to the factors
// times the texels there (integrator/surface.cpp), which is the conversion of what the file
// describes at that point, whatever the textures' resolutions, UV sets and transforms.
#pragma once

#include "core/math.h"

#include <algorithm>
#include <cmath>

namespace orbitrace {

struct MetalRoughness {
    vec3 base_color{1.0f};  // clamped to [0, 1]
    float metallic = 0.0f;
    float roughness = 1.0f;
};

inline MetalRoughness spec_gloss_to_metal_rough(vec3 diffuse, vec3 specular, float glossiness) {
    constexpr float kDielectric = 0.04f, kEps = 1e-6f;
    auto brightness = [](vec3 c) { return std::sqrt(0.299f * c.r * c.r + 0.587f * c.g * c.g + 0.114f * c.b * c.b); };
    const float one_minus_spec = 1.0f - std::max({specular.r, specular.g, specular.b});
    const float d = brightness(diffuse), sp = brightness(specular);
    float metallic = 0.0f;
    if (sp >= kDielectric) {
        const float a = kDielectric, b = d * one_minus_spec / (1.0f - kDielectric) + sp - 2.0f * kDielectric, c = kDielectric - sp;
        metallic = std::clamp((-b + std::sqrt(std::max(b * b - 4.0f * a * c, 0.0f))) / (2.0f * a), 0.0f, 1.0f);
    }
    const vec3 from_diffuse = diffuse * (one_minus_spec / (1.0f - kDielectric) / std::max(1.0f - metallic, kEps));
    const vec3 from_specular = (specular - vec3(kDielectric * (1.0f - metallic))) * (1.0f / std::max(metallic, kEps));
    MetalRoughness out;
    out.base_color = glm::clamp(glm::mix(from_diffuse, from_specular, metallic * metallic), 0.0f, 1.0f);
    out.metallic = metallic;
    out.roughness = std::clamp(1.0f - glossiness, 0.0f, 1.0f);
    return out;
}

}  // namespace orbitrace
