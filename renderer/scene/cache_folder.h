// Looking after a cache folder (`--cache-dir`, $ORBITRACE_CACHE_DIR): what it holds and pruning it
// to a size, least recently used first (`orbitrace cache`). The caches themselves never evict:
// each render only adds the entries it lacks, so a farm's folder grows with every new scene.
//
// An entry is a file `<dir>/<kind>/<16 hex digits>.<ext>` (textures/….tex, meshes/….mesh; any kind
// folder of that shape counts). Nothing else in the folder is ever touched, so pointing the
// command at the wrong folder removes nothing of the user's. A writer's private temporary file
// (`<entry>.tmp.<pid>.<n>`) left behind by a crash is removed once it is an hour old.
//
// Removing an entry is always safe, even while a render maps it (a mapped file outlives its name)
// or another process is about to read it (the reader finds no file: a miss, decoded again).
//
// "Last used" is the later of the file's access and modification times: a hit maps the entry,
// which updates its access time on file systems mounted relatime (Linux's default: at most once
// a day) or strictatime; on noatime mounts it is the time the entry was written.
#pragma once

#include <cstdint>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

namespace orbitrace {

struct CacheEntry {
    std::filesystem::path file;
    std::string kind;  // the kind folder: "textures", ...
    uint64_t bytes = 0;
    std::time_t last_used = 0;
};

struct CacheListing {
    std::vector<CacheEntry> entries;            // least recently used first
    std::vector<std::filesystem::path> stale_temporaries;  // abandoned writes, an hour old or more
    uint64_t bytes = 0;                         // of the entries
};

// What the folder holds; an empty listing when it does not exist. Throws InputError when `dir`
// exists but is not a folder or cannot be read.
CacheListing list_cache(const std::filesystem::path& dir, std::time_t now = std::time(nullptr));

struct CachePruneResult {
    size_t removed = 0;                // entries
    uint64_t freed = 0;                // bytes of those entries
    size_t temporaries_removed = 0;
    uint64_t bytes_left = 0;
    std::vector<std::string> failures;  // "<file>: <reason>" for entries that could not be removed
};

// Removes the least recently used entries until the entries' total is at most max_bytes (0 empties
// the cache), and the stale temporaries. With dry_run, only counts what it would remove.
CachePruneResult prune_cache(const std::filesystem::path& dir, uint64_t max_bytes, bool dry_run = false,
                             std::time_t now = std::time(nullptr));

// "500M", "10G", "1.5T", "4096" (bytes), binary multiples (K = 1024); InputError naming `where`
// otherwise.
uint64_t parse_byte_size(const std::string& text, const std::string& where);
std::string format_byte_size(uint64_t bytes);  // "1.23 GiB"

}  // namespace orbitrace
