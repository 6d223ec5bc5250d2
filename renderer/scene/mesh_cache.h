// A content-addressed cache of processed meshes, the geometry half of the processed-scene cache
// (issue 23; scene/texture_cache.h is the texture half). An entry is what the loader's mesh stage
// makes of one glTF mesh's primitives before it places them: Draco / meshopt / quantized
// attributes decoded, morph targets applied at the placement's weights, strips and fans
// flattened, degenerate triangles dropped, flat normals and MikkTSpace tangents generated, the
// primitives merged into one vertex and index array. Later processes read it instead of redoing
// that work (gltf_meshes.cpp, which also computes the key).
//
// The key is a ContentHash of every input the processing reads (the bytes of each accessor it
// reads, or of the Draco data; the accessors' types and counts; the primitive modes; the morph
// weights; which UV set each primitive's material needs tangents from) and of kMeshCacheFormat.
// Nothing else changes an entry, so the scene file's other bytes, `--variant` (materials are
// applied per primitive after the cache) and the animation time (a mesh is cached in its object
// space, before its placement) are not in it.
//
// One entry a glTF mesh, not a primitive: MikkTSpace welds equal vertices across the mesh's
// primitives, so a primitive's tangents depend on its siblings.
//
// Safety as for textures (scene/cache_file.h): written to a private temporary file and renamed,
// never rewritten in place; every load checks the magic, the format, the key, the array sizes
// against the file's size, every index against the vertex count, and a hash of the arrays, and
// anything that fails is a miss (the mesh is processed and the entry written again).
#pragma once

#include "scene/scene.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace orbitrace {

// Changes whenever the processing in gltf_meshes.cpp / gltf_compression.cpp / tangents.cpp or the
// entry layout changes: part of the key, so an older orbitrace's entries are never read.
inline constexpr const char* kMeshCacheFormat =
    "orbitrace mesh cache 2 (4-lane payload hash): gltf_meshes build (accessors as double -> float, morph at weights, "
    "strip/fan flattened, zero-area dropped, flat normals unindexed, normals normalised, primitives merged, "
    "MikkTSpace (tangents.cpp) with vertex splits; Draco via libdraco ConvertValue)";

// A glTF mesh after the mesh stage's processing, in object space. mesh.name and
// mesh.triangle_material are left empty: the caller sets them (the materials depend on the
// variant; triangle_primitive says which primitive each triangle came from).
struct ProcessedMesh {
    Mesh mesh;
    uint64_t degenerate = 0;      // zero-area triangles dropped (the caller warns)
    int32_t missing_uv_set = -1;  // tangents needed from TEXCOORD_n the mesh lacks (the caller warns); -1 none
};

struct MeshCacheKey {
    uint64_t source_hash = 0;  // ContentHash of the processing's inputs (see above)
};

// The entry's file: <dir>/meshes/<16 hex digits>.mesh (a hash of the key and format).
std::filesystem::path mesh_cache_file(const std::filesystem::path& dir, const MeshCacheKey& key);

// The cached mesh (copied out of the entry), or nullopt on a miss (no file, or one that fails any
// check; `why`, if given, says which). Never throws for what is in the file.
std::optional<ProcessedMesh> mesh_cache_load(const std::filesystem::path& dir, const MeshCacheKey& key,
                                             std::string* why = nullptr);

// Writes the entry atomically (creating the folders). False with the reason in *why when it
// cannot: the cache is an optimisation, never a failure of the render.
bool mesh_cache_store(const std::filesystem::path& dir, const MeshCacheKey& key, const ProcessedMesh& mesh,
                      std::string* why = nullptr);

}  // namespace orbitrace
