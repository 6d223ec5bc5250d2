// `orbitrace cache [DIR] [--max-size SIZE | --clear] [--dry-run]`: what a cache folder
// (`render --cache-dir`, $ORBITRACE_CACHE_DIR) holds, and pruning it to a size, least recently
// used entries first (scene/cache_folder.h). The caches never evict by themselves: a farm runs
// this from cron, or before a batch (`orbitrace cache --max-size 20G`).
#include "cli/commands.h"
#include "core/error.h"
#include "scene/cache_folder.h"

#include <cstdio>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

namespace orbitrace::cli {
namespace {

struct CacheArgs {
    std::string dir;
    std::string max_size;
    bool clear = false;
    bool dry_run = false;
};

std::string date_of(std::time_t t) {
    char buf[32];
    std::tm tm{};
    if (!gmtime_r(&t, &tm) || !std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &tm)) return "?";
    return buf;
}

int run_cache(const CacheArgs& a) {
    const std::string dir = texture_cache_dir(a.dir);
    if (dir.empty())
        throw input_error("cache", "no cache folder given", "a folder argument or $ORBITRACE_CACHE_DIR set");
    if (a.clear && !a.max_size.empty()) throw input_error("--clear", "cannot be combined with --max-size", "one of them");
    const CacheListing listing = list_cache(dir);

    std::map<std::string, std::pair<size_t, uint64_t>> kinds;
    for (const CacheEntry& e : listing.entries) {
        auto& [count, bytes] = kinds[e.kind];
        ++count;
        bytes += e.bytes;
    }
    std::printf("%s: %zu entries, %s", dir.c_str(), listing.entries.size(), format_byte_size(listing.bytes).c_str());
    const char* sep = " (";
    for (const auto& [kind, v] : kinds) {
        std::printf("%s%s: %zu, %s", sep, kind.c_str(), v.first, format_byte_size(v.second).c_str());
        sep = "; ";
    }
    std::printf("%s\n", kinds.empty() ? "" : ")");
    if (!listing.entries.empty())
        std::printf("last used: oldest %s, newest %s\n", date_of(listing.entries.front().last_used).c_str(),
                    date_of(listing.entries.back().last_used).c_str());
    if (!listing.stale_temporaries.empty())
        std::printf("%zu abandoned temporary files (an hour old or more)\n", listing.stale_temporaries.size());

    if (a.clear || !a.max_size.empty()) {
        const uint64_t limit = a.clear ? 0 : parse_byte_size(a.max_size, "--max-size");
        const CachePruneResult r = prune_cache(dir, limit, a.dry_run);
        std::printf("%s %zu entries (%s) and %zu temporary files; %s left\n", a.dry_run ? "would remove" : "removed",
                    r.removed, format_byte_size(r.freed).c_str(), r.temporaries_removed,
                    format_byte_size(r.bytes_left).c_str());
        for (const std::string& f : r.failures) std::fprintf(stderr, "orbitrace: cannot remove %s\n", f.c_str());
        if (!r.failures.empty()) return kExitRenderError;
    }
    if (std::fflush(stdout) != 0 || std::ferror(stdout)) throw std::runtime_error("writing to stdout failed");
    return kExitOk;
}

}  // namespace

void add_cache_command(CLI::App& app, CommandList& commands) {
    CLI::App* sub = app.add_subcommand(
        "cache", "What a cache folder (render --cache-dir) holds; --max-size prunes it, least recently used first");
    auto a = std::make_shared<CacheArgs>();
    sub->add_option("dir", a->dir, "The cache folder (default: $ORBITRACE_CACHE_DIR)");
    sub->add_option("--max-size", a->max_size,
                    "Remove least recently used entries until the cache holds at most SIZE (500M, 10G; K = 1024)");
    sub->add_flag("--clear", a->clear, "Remove every entry");
    sub->add_flag("--dry-run", a->dry_run, "Say what --max-size / --clear would remove, remove nothing");
    commands.push_back({sub, [a] { return run_cache(*a); }});
}

}  // namespace orbitrace::cli
