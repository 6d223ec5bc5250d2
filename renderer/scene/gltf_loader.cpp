// glTF 2.0 -> Scene. tinygltf parses the JSON / GLB container and resolves buffers (through our
// file callbacks: the scene's folder only); everything glTF-specific (accessors, node hierarchy,
// materials, extensions) is interpreted here, with every index and byte range checked, so a
// malformed or hostile file gives an InputError rather than a crash. Limits: README "Input limits".
// The stages live in the gltf_*.cpp files beside this one (gltf_internal.h lists them).
#include "scene/gltf_loader.h"

#include "core/error.h"
#include "core/hash.h"
#include "scene/gltf_internal.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>

namespace orbitrace {

namespace fs = std::filesystem;

namespace {

// Extensions orbitrace interprets. Any other extension gets one warning when used, and an error
// when required (the file says it cannot be rendered correctly without it).
const std::set<std::string> kSupportedExtensions = {
    "KHR_materials_specular", "KHR_materials_emissive_strength", "KHR_materials_ior",
    "KHR_materials_unlit", "KHR_texture_transform", "KHR_lights_punctual",
    "KHR_mesh_quantization", "KHR_draco_mesh_compression", "EXT_meshopt_compression",
    "KHR_materials_variants", "EXT_texture_webp", "KHR_materials_pbrSpecularGlossiness",
    "KHR_materials_transmission", "KHR_materials_volume", "KHR_materials_clearcoat", "KHR_materials_sheen",
    "KHR_materials_iridescence", "KHR_materials_anisotropy",
};

}  // namespace

bool gltf_extension_supported(const std::string& name) { return kSupportedExtensions.count(name) > 0; }

namespace gltf_detail {

void check_required_extensions(const std::string& fname, const tinygltf::Model& model) {
    for (const std::string& e : model.extensionsRequired)
        if (!kSupportedExtensions.count(e)) {
            std::string supported;
            for (const std::string& name : kSupportedExtensions) supported += (supported.empty() ? "" : ", ") + name;
            throw input_error(fname + ":/extensionsRequired", "requires extension " + e + ", which orbitrace does not support",
                              "only extensions orbitrace supports (" + supported + ")", e);
        }
}

}  // namespace gltf_detail

Scene load_gltf(const fs::path& file, const LoadOptions& options) {
    const std::string fname = file.string();
    std::error_code ec;
    if (!fs::exists(file, ec)) throw input_error(fname, "scene file not found");
    if (fs::is_directory(file, ec)) throw input_error(fname, "is a folder", "a .gltf or .glb file");
    std::vector<uint8_t> bytes;
    std::string why;
    if (!gltf_detail::read_regular_file(file, &bytes, &why)) throw input_error(fname, "cannot read scene file", "a regular, readable file", why);
    std::string ext = file.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".glb" && bytes.size() < 12)
        throw input_error(fname, "truncated GLB file", "a 12-byte header", std::to_string(bytes.size()) + " bytes");
    if (ext == ".glb" && std::memcmp(bytes.data(), "glTF", 4) != 0)
        throw input_error(fname, "not a GLB file", "the magic 'glTF'", "other bytes");
    Scene scene = load_gltf_memory(bytes, file.parent_path(), fname, options);
    scene.file = file;
    return scene;
}

Scene load_gltf_memory(std::span<const uint8_t> bytes, const fs::path& base_dir, const std::string& fname,
                       const LoadOptions& options) {
    using namespace gltf_detail;
    tinygltf::Model model;
    ImageCache images;
    images.texture_cache_dir = options.texture_cache_dir;
    const std::string warn = parse_gltf(bytes, base_dir, fname, options, model, images);
    Context ctx{model, fname, options.warn ? options.warn : [](const std::string& m) {
        std::fprintf(stderr, "orbitrace: warning: %s\n", m.c_str());
    }, {}};
    decode_images(ctx, images);
    if (images.refused)
        throw input_error(fname + ":" + idx("images", images.refused->first), images.refused->second);
    pass_on_warnings(ctx, warn);
    check_required_extensions(fname, model);
    for (const std::string& e : model.extensionsUsed)
        if (!kSupportedExtensions.count(e)) ctx.warn_once("extension " + e + " is not supported; it is ignored");

    Scene scene;
    scene.file = fname;
    scene.extensions_used = model.extensionsUsed;
    scene.extensions_required = model.extensionsRequired;
    // What the pixels depend on: the glTF / GLB bytes, every buffer (external .bin files and data
    // URIs resolved) and the encoded bytes of every image, in index order.
    ContentHash content;
    content.add(bytes);
    for (const tinygltf::Buffer& b : model.buffers) content.add(std::span(b.data.data(), b.data.size()));
    for (const auto& [index, h] : images.content) content.add(uint64_t(index)).add(h);
    // A chosen material variant changes the pixels as the file's bytes do (--resume compares it).
    if (!options.variant.empty()) content.add(std::span(reinterpret_cast<const uint8_t*>(options.variant.data()), options.variant.size()));
    scene.content_hash = content.value();

    decode_meshopt_compression(ctx, model);
    select_material_variant(ctx, model, options.variant, scene);
    const MaterialTables materials = read_materials(ctx, images, scene);
    const std::vector<Placement> placements = read_nodes(ctx, scene);
    place_meshes(ctx, model, placements, materials, options.mesh_cache_dir, scene);  // Draco decoded here
    read_animations(ctx, scene);
    return scene;
}

}  // namespace orbitrace
