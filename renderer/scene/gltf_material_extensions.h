// The glTF material extensions that add BSDF lobes (KHR_materials_transmission, _volume,
// _clearcoat, _sheen) or change the base's Fresnel (_iridescence): their JSON read into Material's fields. Kept apart from gltf_loader.cpp,
// which owns the core material and hands over its checked readers in a MaterialContext.
#pragma once

#include "scene/scene.h"

#include <tiny_gltf.h>

#include <functional>
#include <string>

namespace orbitrace {

// The loader's readers, each failing with an InputError that names the file and the place.
struct MaterialContext {
    // obj[key] as a finite float, `fallback` when absent.
    std::function<float(const tinygltf::Value& obj, const char* key, double fallback, const std::string& where)> number;
    // obj[key] as an array of 3 finite numbers, `fallback` when absent.
    std::function<vec3(const tinygltf::Value& obj, const char* key, vec3 fallback, const std::string& where)> color;
    // obj[key] as a textureInfo (index, texCoord, KHR_texture_transform); invalid when absent.
    std::function<TextureRef(const tinygltf::Value& obj, const char* key, bool srgb, const std::string& where)> texture;
    // obj[key] as a normalTextureInfo: the texture, and its scale (1 when absent) in *scale.
    std::function<TextureRef(const tinygltf::Value& obj, const char* key, float* scale, const std::string& where)> normal_texture;
    // Fails with an InputError at `where` (a JSON pointer): what is wrong, what was expected, the value found.
    std::function<void(const std::string& where, const std::string& what, const std::string& expected, double found)> fail;
};

// The extension names read_material_extension understands.
bool is_layer_extension(const std::string& name);

// Reads one material extension `name` (whose JSON is `ext`, at JSON pointer `where`) into m.
// Returns false for an extension it does not handle (the caller warns).
bool read_material_extension(const std::string& name, const tinygltf::Value& ext, const std::string& where,
                             const MaterialContext& ctx, Material& m);

}  // namespace orbitrace
