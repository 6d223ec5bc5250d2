// Compressed and quantized geometry: KHR_draco_mesh_compression, EXT_meshopt_compression and
// KHR_mesh_quantization give the same geometry as the plain file, and hostile compressed data is
// an InputError naming its place, never a crash.
#include "core/error.h"
#include "scene/gltf_loader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <meshoptimizer.h>

#include "scratch.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace orbitrace {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string model(const std::string& rel) { return std::string(ORBITRACE_TEST_MODELS_DIR) + "/" + rel; }

Scene load_quiet(const std::string& file, std::vector<std::string>* warnings = nullptr) {
    LoadOptions opt;
    opt.warn = [warnings](const std::string& w) { if (warnings) warnings->push_back(w); };
    return load_gltf(file, opt);
}

Scene load_text(const std::string& json, std::vector<std::string>* warnings = nullptr) {
    LoadOptions opt;
    opt.warn = [warnings](const std::string& w) { if (warnings) warnings->push_back(w); };
    const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(json.data()), json.size());
    return load_gltf_memory(bytes, {}, "test.gltf", opt);
}

std::string error_of_text(const std::string& json) {
    try {
        load_text(json);
    } catch (const InputError& e) {
        return e.what();
    }
    return "(no error)";
}

std::string base64(const std::vector<uint8_t>& bytes) {
    static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (size_t i = 0; i < bytes.size(); i += 3) {
        const uint32_t n = uint32_t(bytes[i]) << 16 | (i + 1 < bytes.size() ? uint32_t(bytes[i + 1]) << 8 : 0) |
                           (i + 2 < bytes.size() ? uint32_t(bytes[i + 2]) : 0);
        out += k[n >> 18 & 63];
        out += k[n >> 12 & 63];
        out += i + 1 < bytes.size() ? k[n >> 6 & 63] : '=';
        out += i + 2 < bytes.size() ? k[n & 63] : '=';
    }
    return out;
}

std::string data_uri(const std::vector<uint8_t>& bytes) { return "data:application/octet-stream;base64," + base64(bytes); }

template <typename T>
void append(std::vector<uint8_t>& out, const std::vector<T>& values) {
    const size_t at = out.size();
    out.resize(at + values.size() * sizeof(T));
    std::memcpy(out.data() + at, values.data(), values.size() * sizeof(T));
}

// ---- KHR_draco_mesh_compression ----------------------------------------------------------------

TEST(Draco, MorphPrimitivesTestMatchesTheUncompressedModel) {
    std::vector<std::string> w;
    const Scene draco = load_quiet(model("MorphPrimitivesTest/glTF-Draco/MorphPrimitivesTest.gltf"), &w);
    for (const std::string& msg : w) EXPECT_THAT(msg, ::testing::Not(HasSubstr("draco")));
    const Scene plain = load_quiet(model("MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf"));
    EXPECT_EQ(draco.stored_triangle_count(), plain.stored_triangle_count());
    EXPECT_EQ(draco.rendered_triangle_count(), plain.rendered_triangle_count());
    EXPECT_GT(draco.stored_triangle_count(), 0u);
    for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(draco.bounds.lo[k], plain.bounds.lo[k], 2e-3f) << k;  // Draco quantizes positions
        EXPECT_NEAR(draco.bounds.hi[k], plain.bounds.hi[k], 2e-3f) << k;
    }
}

// Every corruption of the Draco stream (bytes flipped, cut short) is refused with an InputError,
// or decodes into something the accessor checks then accept or refuse: never a crash.
TEST(Draco, CorruptStreamsAreInputErrors) {
    const fs::path dir = test::scratch_dir("draco_corrupt");
    const fs::path src = model("MorphPrimitivesTest/glTF-Draco");
    fs::copy_file(src / "MorphPrimitivesTest.gltf", dir / "MorphPrimitivesTest.gltf");
    std::ifstream in(src / "MorphPrimitivesTest.bin", std::ios::binary);
    const std::vector<char> original((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_EQ(original.size(), 880u);
    // The first primitive's Draco stream is bufferView 2: bytes 360..669.
    int refused = 0;
    for (int trial = 0; trial < 40; ++trial) {
        std::vector<char> bytes = original;
        if (trial == 0) {
            std::fill(bytes.begin() + 360, bytes.begin() + 670, char(0));
        } else {
            for (int k = 0; k < 4; ++k) bytes[360 + (trial * 37 + k * 101) % 310] ^= char(0x5A + trial);
        }
        std::ofstream(dir / "MorphPrimitivesTest.bin", std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
        try {
            const Scene s = load_quiet((dir / "MorphPrimitivesTest.gltf").string());
            for (const Mesh& m : s.meshes)
                for (uint32_t i : m.indices) ASSERT_LT(i, m.positions.size());
        } catch (const InputError& e) {
            ++refused;
            if (trial == 0) {
                EXPECT_THAT(e.what(), HasSubstr(":/meshes/0/primitives/0/extensions/KHR_draco_mesh_compression/bufferView: "
                                                "Draco data cannot be decoded"));
            }
        }
    }
    EXPECT_GE(refused, 1);
}

// ---- EXT_meshopt_compression -------------------------------------------------------------------

// A quad (two triangles) whose positions and indices are meshopt streams in buffer 1; buffer 0 is
// the fallback, without a URI, as gltfpack writes it.
struct MeshoptQuad {
    std::vector<float> positions = {0, 0, 0, 2, 0, 0, 2, 3, 0, 0, 3, 0};
    std::vector<uint32_t> indices = {0, 1, 2, 0, 2, 3};
    std::vector<uint8_t> vertex_stream, index_stream;

    MeshoptQuad() {
        vertex_stream.resize(meshopt_encodeVertexBufferBound(4, 12));
        vertex_stream.resize(meshopt_encodeVertexBuffer(vertex_stream.data(), vertex_stream.size(), positions.data(), 4, 12));
        index_stream.resize(meshopt_encodeIndexBufferBound(6, 4));
        index_stream.resize(meshopt_encodeIndexBuffer(index_stream.data(), index_stream.size(), indices.data(), 6));
    }
    std::string json(const std::vector<uint8_t>& vstream) const {
        std::vector<uint8_t> compressed = vstream;
        const size_t index_at = compressed.size();
        compressed.insert(compressed.end(), index_stream.begin(), index_stream.end());
        const std::string ext = R"("extensions": {"EXT_meshopt_compression": )";
        return R"({"asset": {"version": "2.0"}, "extensionsUsed": ["EXT_meshopt_compression"],
          "extensionsRequired": ["EXT_meshopt_compression"], "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
          "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
          "buffers": [{"byteLength": 72, "extensions": {"EXT_meshopt_compression": {"fallback": true}}},
                      {"byteLength": )" + std::to_string(compressed.size()) + R"(, "uri": ")" + data_uri(compressed) + R"("}],
          "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48, "byteStride": 12, )" + ext +
               R"({"buffer": 1, "byteOffset": 0, "byteLength": )" + std::to_string(vstream.size()) +
               R"(, "byteStride": 12, "count": 4, "mode": "ATTRIBUTES"}}},
                          {"buffer": 0, "byteOffset": 48, "byteLength": 24, )" + ext +
               R"({"buffer": 1, "byteOffset": )" + std::to_string(index_at) + R"(, "byteLength": )" +
               std::to_string(index_stream.size()) + R"(, "byteStride": 4, "count": 6, "mode": "TRIANGLES"}}}],
          "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [2,3,0]},
                        {"bufferView": 1, "componentType": 5125, "count": 6, "type": "SCALAR"}]})";
    }
};

TEST(Meshopt, DecodedStreamsGiveTheOriginalGeometry) {
    const MeshoptQuad quad;
    std::vector<std::string> w;
    const Scene s = load_text(quad.json(quad.vertex_stream), &w);
    EXPECT_TRUE(w.empty()) << w.front();
    ASSERT_EQ(s.meshes.size(), 1u);
    const Mesh& m = s.meshes[0];
    // Without normals the triangles are un-indexed (flat shading): compare corner by corner.
    ASSERT_EQ(m.indices.size(), quad.indices.size());
    for (size_t k = 0; k < m.indices.size(); ++k) {
        const uint32_t q = quad.indices[k];
        EXPECT_EQ(m.positions[m.indices[k]], vec3(quad.positions[q * 3], quad.positions[q * 3 + 1], quad.positions[q * 3 + 2])) << k;
    }
}

// The mesh cache (scene/mesh_cache.h) keys a meshopt mesh by its decoded bytes: a second load
// reads the entry and gives the decoded geometry, and a stream that decodes to other positions is
// another entry, never the old mesh.
TEST(Meshopt, CachedEqualsDecodedAndOtherBytesAreAnotherEntry) {
    const fs::path dir = test::scratch_dir("meshopt_mesh_cache");
    auto load_cached = [&](const std::string& json) {
        LoadOptions opt;
        opt.mesh_cache_dir = dir;
        const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(json.data()), json.size());
        return load_gltf_memory(bytes, {}, "test.gltf", opt);
    };
    auto entry_count = [&] {
        size_t n = 0;
        for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir / "meshes")) ++n;
        return n;
    };
    const MeshoptQuad quad;
    const Mesh decoded = load_text(quad.json(quad.vertex_stream)).meshes.at(0);
    for (int pass = 0; pass < 2; ++pass) {  // cold, then warm
        const Mesh cached = load_cached(quad.json(quad.vertex_stream)).meshes.at(0);
        EXPECT_EQ(cached.positions, decoded.positions) << pass;
        EXPECT_EQ(cached.normals, decoded.normals) << pass;
        EXPECT_EQ(cached.indices, decoded.indices) << pass;
        EXPECT_EQ(entry_count(), 1u);
    }
    std::vector<float> moved = quad.positions;
    moved[7] = 4.0f;  // the third vertex's y
    std::vector<uint8_t> stream(meshopt_encodeVertexBufferBound(4, 12));
    stream.resize(meshopt_encodeVertexBuffer(stream.data(), stream.size(), moved.data(), 4, 12));
    const Mesh other = load_cached(quad.json(stream)).meshes.at(0);
    EXPECT_EQ(entry_count(), 2u);
    EXPECT_NE(other.positions, decoded.positions);
    EXPECT_EQ(other.positions, load_text(quad.json(stream)).meshes.at(0).positions);
}

TEST(Meshopt, CorruptStreamsAreInputErrors) {
    const MeshoptQuad quad;
    std::vector<uint8_t> bad = quad.vertex_stream;
    bad[0] ^= 0xFF;  // the header byte names the codec version
    EXPECT_THAT(error_of_text(quad.json(bad)),
                HasSubstr("test.gltf:/bufferViews/0/extensions/EXT_meshopt_compression: meshopt data cannot be decoded"));
    bad.resize(3);  // cut short
    EXPECT_THAT(error_of_text(quad.json(bad)), HasSubstr("meshopt data cannot be decoded"));
    // A forged count asks for more than the limit before anything is allocated.
    std::string json = quad.json(quad.vertex_stream);
    json.replace(json.find(R"("count": 4, "mode")"), 10, R"("count": 900000000)");
    EXPECT_THAT(error_of_text(json), HasSubstr("/bufferViews/0/extensions/EXT_meshopt_compression/count: decoded bufferView too large"));
    json = quad.json(quad.vertex_stream);
    json.replace(json.find(R"("count": 4, "mode")"), 10, R"("count": 1000000)");  // 12 MB from a few bytes
    EXPECT_THAT(error_of_text(json), HasSubstr("/bufferViews/0/extensions/EXT_meshopt_compression/count: decoded size implausible"));
}

// ---- KHR_mesh_quantization ---------------------------------------------------------------------

// A triangle with normalized SHORT positions, BYTE normals and UNSIGNED_BYTE texture coordinates,
// dequantized by its node's scale (as gltfpack writes it).
std::string quantized_triangle(int position_type, bool normalized) {
    std::vector<uint8_t> buf;
    append(buf, std::vector<int16_t>{0, 0, 0, 0, 32767, 0, 0, 0, 0, 32767, 0, 0});  // VEC3 padded to 8 bytes
    append(buf, std::vector<int8_t>{0, 0, 127, 0, 0, 0, 127, 0, 0, 0, 127, 0});       // VEC3 padded to 4 bytes
    append(buf, std::vector<uint8_t>{0, 0, 0, 0, 255, 0, 0, 0, 0, 255, 0, 0});       // VEC2 padded to 4 bytes
    return R"({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_mesh_quantization"],
      "extensionsRequired": ["KHR_mesh_quantization"], "scenes": [{"nodes": [0]}],
      "nodes": [{"mesh": 0, "scale": [2, 4, 1], "translation": [1, 0, 0]}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}]}],
      "buffers": [{"byteLength": )" + std::to_string(buf.size()) + R"(, "uri": ")" + data_uri(buf) + R"("}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 24, "byteStride": 8},
                      {"buffer": 0, "byteOffset": 24, "byteLength": 12, "byteStride": 4},
                      {"buffer": 0, "byteOffset": 36, "byteLength": 12, "byteStride": 4}],
      "accessors": [{"bufferView": 0, "componentType": )" + std::to_string(position_type) + R"(, "normalized": )" +
           (normalized ? "true" : "false") + R"(, "count": 3, "type": "VEC3"},
                    {"bufferView": 1, "componentType": 5120, "normalized": true, "count": 3, "type": "VEC3"},
                    {"bufferView": 2, "componentType": 5121, "normalized": true, "count": 3, "type": "VEC2"}]})";
}

TEST(Quantization, NormalizedShortPositionsAreDequantizedByTheNodeTransform) {
    std::vector<std::string> w;
    const Scene s = load_text(quantized_triangle(5122, true), &w);
    EXPECT_TRUE(w.empty()) << w.front();
    EXPECT_NEAR(s.bounds.lo.x, 1.0f, 1e-6f);
    EXPECT_NEAR(s.bounds.hi.x, 3.0f, 1e-6f);  // 32767 / 32767 x scale 2 + translation 1
    EXPECT_NEAR(s.bounds.hi.y, 4.0f, 1e-6f);
    ASSERT_EQ(s.meshes.size(), 1u);
    EXPECT_NEAR(s.meshes[0].normals[0].z, 1.0f, 1e-6f);
    EXPECT_NEAR(s.meshes[0].uv0[1].x, 1.0f, 1e-6f);
    // Not normalized: the integers themselves, scaled by the node.
    const Scene raw = load_text(quantized_triangle(5122, false));
    EXPECT_NEAR(raw.bounds.hi.x, 1.0f + 2.0f * 32767.0f, 1e-2f);
}

TEST(Quantization, TypesTheExtensionDoesNotAllowAreRefused) {
    EXPECT_EQ(error_of_text(quantized_triangle(5125, false)),
              "test.gltf:/accessors/0/componentType: component type not allowed for /meshes/0/primitives/0/attributes/POSITION; "
              "expected 5126 (float), or 5120, 5121, 5122, 5123 (KHR_mesh_quantization), found 5125");
}

}  // namespace
}  // namespace orbitrace
