// The file mechanics shared by the processed-scene caches (scene/texture_cache.h for decoded
// textures, scene/mesh_cache.h for processed meshes): a payload hash that is the same for any
// thread count, an atomic write (private temporary file in the entry's folder, then rename, so a
// reader sees a whole old file or a whole new one and nothing is ever rewritten in place), and a
// read-only mapping of an entry.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace orbitrace {

// An owned file descriptor (closed on destruction).
class CacheFd {
public:
    explicit CacheFd(int fd) : m_fd(fd) {}
    ~CacheFd();
    CacheFd(const CacheFd&) = delete;
    CacheFd& operator=(const CacheFd&) = delete;
    int get() const { return m_fd; }
    int release() { return std::exchange(m_fd, -1); }

private:
    int m_fd;
};

// Opens an entry read-only and reads its first `header_size` bytes into `header`: the descriptor
// (for a CacheFd) and, in *file_size, the file's length; -1 with the reason in *why when there is
// no such file ("not cached"), it cannot be opened, or it is shorter than `header_bytes` (the
// header's reserved length) — then nothing is left open.
int cache_open_entry(const std::filesystem::path& file, void* header, size_t header_size, size_t header_bytes,
                     uint64_t* file_size, std::string* why);

// Hashes 1 MiB chunks in parallel (four lanes each), then the chunks' hashes in order: the same
// value for any thread count, and a 100 MB entry verified in tens of milliseconds. Part of the
// entries' format: a change here changes kTextureCacheFormat and kMeshCacheFormat.
uint64_t cache_payload_hash(const uint8_t* data, size_t size);

// Writes `parts`, in order, as `file`: to a temporary name no other writer uses (process and
// call) in the same folder, which is created, then renamed over `file`. False with the reason in
// *why when it cannot (read-only folder, full disk); the temporary file is then removed.
bool cache_write_atomic(const std::filesystem::path& file, const std::vector<std::span<const uint8_t>>& parts,
                        std::string* why);

// Maps `length` bytes of an open file read-only (MAP_PRIVATE); null with the reason in *why.
// The mapping is released with the last copy of the pointer.
std::shared_ptr<void> cache_map_readonly(int fd, size_t length, std::string* why);

}  // namespace orbitrace
