#include "scene/gltf_material_extensions.h"

#include <algorithm>

namespace orbitrace {

bool is_layer_extension(const std::string& name) {
    return name == "KHR_materials_transmission" || name == "KHR_materials_volume" ||
           name == "KHR_materials_clearcoat" || name == "KHR_materials_sheen" || name == "KHR_materials_iridescence" ||
           name == "KHR_materials_anisotropy";
}

bool read_material_extension(const std::string& name, const tinygltf::Value& ext, const std::string& where,
                             const MaterialContext& ctx, Material& m) {
    if (name == "KHR_materials_transmission") {
        m.transmission = std::clamp(ctx.number(ext, "transmissionFactor", 0.0, where), 0.0f, 1.0f);
        m.transmission_texture = ctx.texture(ext, "transmissionTexture", false, where);
        m.layered |= m.transmission > 0.0f;
    } else if (name == "KHR_materials_volume") {
        // Path tracing follows the real geometry inside the volume, so thickness only says whether
        // there is one (0: thin-walled); the thickness texture is read for that alone.
        m.volume = true;
        m.thickness = std::max(ctx.number(ext, "thicknessFactor", 0.0, where), 0.0f);
        m.thickness_texture = ctx.texture(ext, "thicknessTexture", false, where);
        m.attenuation_color = glm::clamp(ctx.color(ext, "attenuationColor", vec3(1.0f), where), vec3(0.0f), vec3(1.0f));
        // Absent = infinite (no absorption); a value must be positive (0 or less is treated as absent).
        const float d = ctx.number(ext, "attenuationDistance", double(std::numeric_limits<float>::infinity()), where);
        m.attenuation_distance = d > 0.0f ? d : std::numeric_limits<float>::infinity();
    } else if (name == "KHR_materials_clearcoat") {
        m.clearcoat = std::clamp(ctx.number(ext, "clearcoatFactor", 0.0, where), 0.0f, 1.0f);
        m.clearcoat_texture = ctx.texture(ext, "clearcoatTexture", false, where);
        m.clearcoat_roughness = std::clamp(ctx.number(ext, "clearcoatRoughnessFactor", 0.0, where), 0.0f, 1.0f);
        m.clearcoat_roughness_texture = ctx.texture(ext, "clearcoatRoughnessTexture", false, where);
        m.clearcoat_normal_texture = ctx.normal_texture(ext, "clearcoatNormalTexture", &m.clearcoat_normal_scale, where);
        m.layered |= m.clearcoat > 0.0f;
    } else if (name == "KHR_materials_sheen") {
        m.sheen_color = glm::clamp(ctx.color(ext, "sheenColorFactor", vec3(0.0f), where), vec3(0.0f), vec3(1.0f));
        m.sheen_color_texture = ctx.texture(ext, "sheenColorTexture", true, where);
        m.sheen_roughness = std::clamp(ctx.number(ext, "sheenRoughnessFactor", 0.0, where), 0.0f, 1.0f);
        m.sheen_roughness_texture = ctx.texture(ext, "sheenRoughnessTexture", false, where);
        m.layered |= max_component(m.sheen_color) > 0.0f;
    } else if (name == "KHR_materials_anisotropy") {
        m.anisotropy = std::clamp(ctx.number(ext, "anisotropyStrength", 0.0, where), 0.0f, 1.0f);
        m.anisotropy_rotation = ctx.number(ext, "anisotropyRotation", 0.0, where);
        m.anisotropy_texture = ctx.texture(ext, "anisotropyTexture", false, where);
    } else if (name == "KHR_materials_iridescence") {
        // Thicknesses in nm; a film thinner than 0 means nothing: clamped to 0 (no film).
        m.iridescence = std::clamp(ctx.number(ext, "iridescenceFactor", 0.0, where), 0.0f, 1.0f);
        m.iridescence_texture = ctx.texture(ext, "iridescenceTexture", false, where);
        m.iridescence_ior = ctx.number(ext, "iridescenceIor", 1.3, where);
        if (!(m.iridescence_ior >= 1.0f)) ctx.fail(where + "/iridescenceIor", "film index below 1", "a number >= 1", m.iridescence_ior);
        m.iridescence_thickness_min = std::max(ctx.number(ext, "iridescenceThicknessMinimum", 100.0, where), 0.0f);
        m.iridescence_thickness_max = std::max(ctx.number(ext, "iridescenceThicknessMaximum", 400.0, where), 0.0f);
        m.iridescence_thickness_texture = ctx.texture(ext, "iridescenceThicknessTexture", false, where);
    } else {
        return false;
    }
    return true;
}

}  // namespace orbitrace
