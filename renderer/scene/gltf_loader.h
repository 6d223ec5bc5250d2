// glTF 2.0 loading (.gltf with external or data-URI buffers, and .glb) into Scene values.
// The only place that includes tinygltf.
#pragma once

#include "scene/scene.h"

#include <filesystem>
#include <cstdint>
#include <functional>
#include <span>
#include <string>

namespace orbitrace {

struct LoadOptions {
    // Called once per distinct warning (unsupported extension, missing texture, ...).
    // Default: print "orbitrace: warning: <msg>" to stderr.
    std::function<void(const std::string&)> warn;
    // Buffer and image URIs must name regular files inside the scene's folder; true also allows
    // absolute URIs and ones that climb out of it with `..` or a symlink (trusted files only).
    bool allow_outside_uris = false;
    // KHR_materials_variants: the variant whose materials the primitives take ("" = each
    // primitive's default material). A name the file does not list is an InputError naming them.
    std::string variant;
    // A folder for the texture cache (scene/texture_cache.h): decoded textures are mapped from it
    // when cached and stored in it when not. Empty: no cache, every image is decoded.
    std::filesystem::path texture_cache_dir;
    // A folder for the mesh cache (scene/mesh_cache.h): processed meshes (decoded, morphed,
    // flattened, normals and tangents generated) are read from it when cached and stored in it
    // when not. Empty: no cache.
    std::filesystem::path mesh_cache_dir;
};

// Throws InputError naming the file and the problem for anything malformed.
Scene load_gltf(const std::filesystem::path& file, const LoadOptions& options = {});

// Whether orbitrace interprets a glTF extension (others are ignored with a warning when used,
// and refused when required).
bool gltf_extension_supported(const std::string& name);

// The same from bytes already in memory (a .gltf's JSON or a whole .glb); external buffers and
// images are looked up in base_dir (and nowhere else). `name` is used in messages.
Scene load_gltf_memory(std::span<const uint8_t> bytes, const std::filesystem::path& base_dir,
                       const std::string& name, const LoadOptions& options = {});

}  // namespace orbitrace
