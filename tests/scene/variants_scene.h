// A glTF scene shared by the tests of KHR_materials_variants (variants_test.cpp) and of the mesh
// cache (mesh_cache_test.cpp).
#pragma once

#include <string>

namespace orbitrace::test {

// One triangle (positions (0,0,0) (1,0,0) (0,1,0), indices 0 1 2) with material 0 by default, and
// materials 1 and 2 in variants "red" and "blue"; "green" maps nothing and keeps the default.
inline const std::string kVariants = R"({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_materials_variants"],
  "extensions": {"KHR_materials_variants": {"variants": [{"name": "red"}, {"name": "blue"}, {"name": "green"}]}},
  "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
  "materials": [{"name": "default"}, {"name": "red"}, {"name": "blue"}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0,
    "extensions": {"KHR_materials_variants": {"mappings": [{"material": 1, "variants": [0]}, {"material": 2, "variants": [1]}]}}}]}],
  "buffers": [{"byteLength": 44, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA="}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]})";

}  // namespace orbitrace::test
