// The glTF loader's stages, shared by its source files (not part of the public API: include
// scene/gltf_loader.h). load_gltf_memory (gltf_loader.cpp) runs them in this order:
//   parse_gltf          gltf_parse.cpp      tinygltf's container parse, URIs confined to the folder
//   decode_meshopt_compression  gltf_compression.cpp  meshopt bufferViews -> plain buffers
//   read_materials      gltf_materials.cpp  materials and the textures they use
//   read_nodes          gltf_nodes.cpp      node forest, rest transforms, cameras, lights, placements
//   place_meshes        gltf_meshes.cpp     primitives -> meshes (from the mesh cache, or processed:
//                                           Draco decoded by decode_draco_compression first), baked
//                                           or instanced, scene bounds
//   read_animations     gltf_animation.cpp  node animation channels
// Accessor reading, with every byte range checked without overflow, is in gltf_accessors.cpp.
#pragma once

#include "core/error.h"
#include "imageio/image.h"
#include "imageio/texture_image.h"
#include "scene/gltf_loader.h"
#include "scene/scene.h"

#include <tiny_gltf.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace orbitrace::gltf_detail {

namespace fs = std::filesystem;

struct Context {
    const tinygltf::Model& model;
    std::string file;  // for messages
    std::function<void(const std::string&)> warn;
    std::set<std::string> warned;

    void warn_once(const std::string& msg) {
        if (warned.insert(msg).second) warn(file + ": " + msg);
    }
    [[noreturn]] void fail(const std::string& where, const std::string& what,
                           const std::string& expected = {}, const std::string& found = {}) const {
        throw input_error(file + ":" + where, what, expected, found);
    }
};

// ---- Small helpers (gltf_accessors.cpp) -------------------------------------------------------

// "/kind/i", a JSON pointer to an element of a top-level array.
std::string idx(const char* kind, size_t i);
// tinygltf's GetNumberAsInt casts a double to int unchecked (undefined for 1e30); values that are
// not numbers or do not fit an int read as -1, which every caller rejects as out of range.
int number_as_int(const tinygltf::Value& v);
// Geometry, lights and cameras are float from here on: a double such as 1e39 becomes Inf, and
// Embree asserts on Inf or on coordinates so large that their squares overflow. World-space
// coordinates are therefore limited to 1e15 (a light year is 9.5e15 m).
constexpr double kMaxCoordinate = 1e15;
bool fits_float(double x);
std::string number_text(double x);
std::string describe_value(const tinygltf::Value& v);

// ---- Accessors (gltf_accessors.cpp) -----------------------------------------------------------

int component_count(int type);
int component_size(int component_type);
// The bytes of a bufferView, checked to lie within its buffer.
std::span<const uint8_t> view_bytes(const Context& ctx, int view_index, const std::string& where);
// Reads an accessor as doubles, `components` per element (sparse accessors applied).
std::vector<double> read_accessor(const Context& ctx, int accessor_index, int expected_components,
                                  const std::string& where);

template <int N>
std::vector<glm::vec<N, float>> read_vectors(const Context& ctx, int accessor, const std::string& where) {
    const std::vector<double> raw = read_accessor(ctx, accessor, N, where);
    std::vector<glm::vec<N, float>> out(raw.size() / N);
    for (size_t i = 0; i < out.size(); ++i)
        for (int c = 0; c < N; ++c) out[i][c] = float(raw[i * N + c]);
    return out;
}

// ---- Files and parsing (gltf_parse.cpp) -------------------------------------------------------

// Encoded images as tinygltf hands them over, decoded by OpenImageIO (gltf_materials.cpp).
struct ImageCache {
    std::map<int, TextureImage> decoded;  // glTF image index -> decoded pixels (by decode_images)
    std::map<int, std::string> failures;
    std::map<int, uint64_t> content;  // glTF image index -> hash of its encoded bytes
    std::map<int, uint64_t> content_bytes;  // and their length (with the hash: the texture cache's key)
    // Encoded bytes of the images in files and data URIs, kept from tinygltf's callback (which
    // frees them when it returns) until decode_images decodes them all at once.
    std::map<int, std::pair<std::vector<uint8_t>, std::string>> encoded;
    std::vector<int> in_buffer_views;                 // decoded after loading, once their ranges are checked
    std::optional<std::pair<int, std::string>> refused;  // the lowest-numbered image over the size limits
    std::filesystem::path texture_cache_dir;  // LoadOptions::texture_cache_dir
    bool cache_store_warned = false;          // decode_images warned that it could not store an entry
};

// Reads a whole regular file; false (with the reason in *why) for anything else.
bool read_regular_file(const fs::path& path, std::vector<uint8_t>* out, std::string* why);

// Parses the container into `model` (buffers resolved within base_dir, images handed to
// `images`); throws InputError for a file tinygltf refuses. Returns tinygltf's warnings.
std::string parse_gltf(std::span<const uint8_t> bytes, const fs::path& base_dir, const std::string& fname,
                       const LoadOptions& options, tinygltf::Model& model, ImageCache& images);

// Passes tinygltf's warnings on through ctx.warn_once, except those our own messages repeat.
void pass_on_warnings(Context& ctx, const std::string& warn);

// Throws naming the first required extension orbitrace does not support (gltf_loader.cpp).
void check_required_extensions(const std::string& fname, const tinygltf::Model& model);

// ---- Compressed geometry (gltf_compression.cpp) ----------------------------------------------

// Decodes EXT_meshopt_compression bufferViews into new buffers of `model` (ctx.model) and points
// the bufferViews at them. Always, before any stage reads an accessor (meshopt decodes at GB/s,
// and its views may also hold animation data).
void decode_meshopt_compression(Context& ctx, tinygltf::Model& model);
// Decodes the KHR_draco_mesh_compression primitives of every mesh i without skip_mesh[i] into new
// buffers and points their accessors at them (place_meshes skips meshes the mesh cache holds).
void decode_draco_compression(Context& ctx, tinygltf::Model& model, const std::vector<bool>& skip_mesh);

// ---- Materials (gltf_materials.cpp) -----------------------------------------------------------

// tinygltf's image callback (user data: an ImageCache).
bool decode_image(tinygltf::Image* image, int image_index, std::string*, std::string*, int, int,
                  const unsigned char* bytes, int size, void* user);
// Decodes every image once the model is loaded (those in bufferViews once their ranges are
// checkable), concurrently.
void decode_images(const Context& ctx, ImageCache& cache);

// What the mesh stage needs to know about the materials read.
struct MaterialTables {
    uint32_t default_material = 0;               // glTF's default material, for primitives without one
    std::vector<uint32_t> vertex_color_material;  // material -> its copy that reads COLOR_0
    std::vector<int8_t> normal_uv_set;           // material -> TEXCOORD_n of its normal texture, -1 = none
};

// KHR_materials_variants: lists the file's variant names in scene.material_variants and, for a
// non-empty `variant`, sets each primitive's material to its mapping for that variant.
void select_material_variant(Context& ctx, tinygltf::Model& model, const std::string& variant, Scene& scene);

// Appends the file's materials (and the textures they use) to scene.materials / scene.textures.
MaterialTables read_materials(Context& ctx, ImageCache& images, Scene& scene);

// ---- Nodes (gltf_nodes.cpp) -------------------------------------------------------------------

struct Placement {
    int node;
    int mesh;
    dmat4 world;
};

// Fills scene.nodes, scene.cameras and scene.lights from the default scene's node forest and
// returns the meshes it places, in depth-first order.
std::vector<Placement> read_nodes(Context& ctx, Scene& scene);

// ---- Meshes (gltf_meshes.cpp) -----------------------------------------------------------------

// Builds scene.meshes and scene.instances from the placements, and scene.bounds. With a
// mesh_cache_dir (LoadOptions::mesh_cache_dir), processed meshes are read from it when cached
// and stored in it when not (scene/mesh_cache.h). Decodes the Draco primitives it needs in
// `model` (ctx.model).
void place_meshes(Context& ctx, tinygltf::Model& model, const std::vector<Placement>& placements,
                  const MaterialTables& materials, const std::filesystem::path& mesh_cache_dir, Scene& scene);

// ---- Animation (gltf_animation.cpp) -----------------------------------------------------------

void read_animations(Context& ctx, Scene& scene);

}  // namespace orbitrace::gltf_detail
