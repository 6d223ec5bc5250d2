#include "scene/mesh_cache.h"

#include "core/hash.h"
#include "scene/cache_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstddef>
#include <cstring>
#include <span>
#include <vector>

namespace orbitrace {
namespace {

namespace fs = std::filesystem;

constexpr char kMagic[8] = {'O', 'R', 'B', 'M', 'E', 'S', 'H', '1'};
constexpr size_t kHeaderBytes = 128;  // the arrays start here

// The arrays of an entry, in file order, each tightly packed after the previous one.
enum Array : size_t { kPositions, kNormals, kTangents, kUv0, kUv1, kColors, kIndices, kTrianglePrimitive, kArrays };
constexpr std::array<size_t, kArrays> kElementBytes = {12, 12, 16, 8, 8, 16, 4, 4};

// Native little-endian x86-64 layout, as the texture cache's (a cache is local to a machine).
struct Header {
    char magic[8];
    uint64_t format_hash;  // ContentHash of kMeshCacheFormat
    uint64_t source_hash;  // the key
    uint64_t counts[kArrays];  // elements of each array
    uint64_t degenerate;
    int32_t missing_uv_set;
    uint32_t reserved;     // 0
    uint64_t payload_hash;  // cache_payload_hash of the arrays
    uint64_t header_hash;   // ContentHash of every byte above
};
static_assert(sizeof(Header) == 120 && offsetof(Header, header_hash) == 112 && sizeof(Header) <= kHeaderBytes);

uint64_t format_hash() { return ContentHash().add(std::string_view(kMeshCacheFormat)).value(); }

uint64_t header_hash(const Header& h) {
    return ContentHash().add(std::span(reinterpret_cast<const uint8_t*>(&h), offsetof(Header, header_hash))).value();
}

bool fail(std::string* why, const std::string& what) {
    if (why) *why = what;
    return false;
}

template <typename T>
std::span<const uint8_t> bytes_of(const std::vector<T>& v) {
    return {reinterpret_cast<const uint8_t*>(v.data()), v.size() * sizeof(T)};
}

template <typename T>
void copy_out(const uint8_t*& p, uint64_t count, std::vector<T>& out) {
    out.resize(size_t(count));
    if (count) std::memcpy(out.data(), p, size_t(count) * sizeof(T));
    p += size_t(count) * sizeof(T);
}

// The shape a Mesh from the mesh stage has: a normal per vertex; tangents, UVs and colours none
// or one per vertex; whole triangles with one primitive each.
bool consistent(const uint64_t (&c)[kArrays]) {
    const uint64_t v = c[kPositions];
    auto none_or_all = [v](uint64_t n) { return n == 0 || n == v; };
    return c[kNormals] == v && none_or_all(c[kTangents]) && none_or_all(c[kUv0]) && none_or_all(c[kUv1]) &&
           none_or_all(c[kColors]) && c[kIndices] % 3 == 0 && c[kTrianglePrimitive] == c[kIndices] / 3 &&
           v <= 0xffffffffull;
}

}  // namespace

fs::path mesh_cache_file(const fs::path& dir, const MeshCacheKey& key) {
    const uint64_t name = ContentHash().add(key.source_hash).add(format_hash()).value();
    return dir / "meshes" / (ContentHash::to_hex(name) + ".mesh");
}

std::optional<ProcessedMesh> mesh_cache_load(const fs::path& dir, const MeshCacheKey& key, std::string* why) {
    const fs::path file = mesh_cache_file(dir, key);
    Header h{};
    uint64_t file_size = 0;
    CacheFd fd(cache_open_entry(file, &h, sizeof h, kHeaderBytes, &file_size, why));
    if (fd.get() < 0) return std::nullopt;
    if (std::memcmp(h.magic, kMagic, sizeof kMagic) != 0 || h.header_hash != header_hash(h) ||
        h.format_hash != format_hash()) {
        fail(why, "not a cache entry of this format (magic, header hash or format differ)");
        return std::nullopt;
    }
    if (h.source_hash != key.source_hash) {
        fail(why, "entry of another mesh");
        return std::nullopt;
    }
    // Sizes before anything is allocated: each count is bounded by the file's size, so the sum
    // cannot overflow.
    uint64_t payload = 0;
    bool fits = consistent(h.counts);
    for (size_t a = 0; a < kArrays && fits; ++a) {
        fits = h.counts[a] <= file_size / kElementBytes[a];
        payload += h.counts[a] * kElementBytes[a];
    }
    if (!fits || file_size != kHeaderBytes + payload) {
        fail(why, "size does not match the header (truncated or extended)");
        return std::nullopt;
    }
    const std::shared_ptr<void> mapping = cache_map_readonly(fd.get(), size_t(file_size), why);
    if (!mapping) return std::nullopt;
    const uint8_t* arrays = static_cast<const uint8_t*>(mapping.get()) + kHeaderBytes;
    if (cache_payload_hash(arrays, size_t(payload)) != h.payload_hash) {
        fail(why, "arrays do not match the header's hash (corrupt)");
        return std::nullopt;
    }
    ProcessedMesh out;
    Mesh& m = out.mesh;
    const uint8_t* p = arrays;
    copy_out(p, h.counts[kPositions], m.positions);
    copy_out(p, h.counts[kNormals], m.normals);
    copy_out(p, h.counts[kTangents], m.tangents);
    copy_out(p, h.counts[kUv0], m.uv0);
    copy_out(p, h.counts[kUv1], m.uv1);
    copy_out(p, h.counts[kColors], m.colors);
    copy_out(p, h.counts[kIndices], m.indices);
    copy_out(p, h.counts[kTrianglePrimitive], m.triangle_primitive);
    // The hash is not cryptographic: an index past the vertices would be read out of bounds by
    // the renderer, so it is checked as the loader checks a file's.
    for (uint32_t i : m.indices)
        if (i >= m.positions.size()) {
            fail(why, "vertex index out of range");
            return std::nullopt;
        }
    out.degenerate = h.degenerate;
    out.missing_uv_set = h.missing_uv_set;
    return out;
}

bool mesh_cache_store(const fs::path& dir, const MeshCacheKey& key, const ProcessedMesh& mesh, std::string* why) {
    const Mesh& m = mesh.mesh;
    const std::vector<std::span<const uint8_t>> arrays = {
        bytes_of(m.positions), bytes_of(m.normals), bytes_of(m.tangents), bytes_of(m.uv0),
        bytes_of(m.uv1),       bytes_of(m.colors),  bytes_of(m.indices),  bytes_of(m.triangle_primitive)};
    Header h{};
    std::memcpy(h.magic, kMagic, sizeof kMagic);
    h.format_hash = format_hash();
    h.source_hash = key.source_hash;
    for (size_t a = 0; a < kArrays; ++a) h.counts[a] = arrays[a].size() / kElementBytes[a];
    if (!consistent(h.counts)) return fail(why, "not a mesh of the mesh stage's shape");
    h.degenerate = mesh.degenerate;
    h.missing_uv_set = mesh.missing_uv_set;
    // The hash runs over the arrays as one block, as the loader sees them in the file.
    std::vector<uint8_t> payload;
    size_t total = 0;
    for (const auto& a : arrays) total += a.size();
    payload.reserve(total);
    for (const auto& a : arrays) payload.insert(payload.end(), a.begin(), a.end());
    h.payload_hash = cache_payload_hash(payload.data(), payload.size());
    h.header_hash = header_hash(h);
    uint8_t header[kHeaderBytes] = {};
    std::memcpy(header, &h, sizeof h);
    return cache_write_atomic(mesh_cache_file(dir, key), {std::span<const uint8_t>(header, sizeof header), payload}, why);
}

}  // namespace orbitrace
