#include "scene/cache_folder.h"

#include "core/error.h"
#include "core/numbers.h"

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>

namespace orbitrace {

namespace fs = std::filesystem;

namespace {

constexpr std::time_t kStaleTemporarySeconds = 3600;

bool is_hex16(const std::string& s) {
    return s.size() == 16 && std::all_of(s.begin(), s.end(), [](char c) {
               return std::isdigit(static_cast<unsigned char>(c)) || (c >= 'a' && c <= 'f');
           });
}

bool is_extension(const std::string& s) {
    return !s.empty() && s.size() <= 8 &&
           std::all_of(s.begin(), s.end(), [](char c) { return c >= 'a' && c <= 'z'; });
}

// "<16 hex>.<ext>"
bool is_entry_name(const std::string& name) {
    return name.size() > 17 && name[16] == '.' && is_hex16(name.substr(0, 16)) && is_extension(name.substr(17));
}

// "<16 hex>.<ext>.tmp.<pid>.<n>"
bool is_temporary_name(const std::string& name) {
    const size_t tmp = name.find(".tmp.");
    if (tmp == std::string::npos || !is_entry_name(name.substr(0, tmp))) return false;
    const std::string rest = name.substr(tmp + 5);
    const size_t dot = rest.find('.');
    auto digits = [](const std::string& s) {
        return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
    };
    return dot != std::string::npos && digits(rest.substr(0, dot)) && digits(rest.substr(dot + 1));
}

}  // namespace

CacheListing list_cache(const fs::path& dir, std::time_t now) {
    CacheListing listing;
    std::error_code ec;
    if (!fs::exists(dir, ec)) return listing;
    if (!fs::is_directory(dir, ec)) throw input_error(dir.string(), "not a folder", "a cache folder (--cache-dir)");
    fs::directory_iterator kinds(dir, ec);
    if (ec) throw input_error(dir.string(), "cannot read the cache folder: " + ec.message());
    for (const fs::directory_entry& kind : kinds) {
        if (!kind.is_directory(ec) || kind.is_symlink(ec)) continue;
        fs::directory_iterator files(kind.path(), ec);
        if (ec) throw input_error(kind.path().string(), "cannot read the cache folder: " + ec.message());
        for (const fs::directory_entry& f : files) {
            const std::string name = f.path().filename().string();
            struct stat st;
            if (::lstat(f.path().c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
            if (is_entry_name(name)) {
                listing.entries.push_back({f.path(), kind.path().filename().string(), uint64_t(st.st_size),
                                           std::max(st.st_atime, st.st_mtime)});
                listing.bytes += uint64_t(st.st_size);
            } else if (is_temporary_name(name) && now - st.st_mtime >= kStaleTemporarySeconds) {
                listing.stale_temporaries.push_back(f.path());
            }
        }
    }
    // Least recently used first; the name breaks ties, so the order does not depend on the
    // directory's.
    std::sort(listing.entries.begin(), listing.entries.end(), [](const CacheEntry& a, const CacheEntry& b) {
        return a.last_used != b.last_used ? a.last_used < b.last_used : a.file < b.file;
    });
    std::sort(listing.stale_temporaries.begin(), listing.stale_temporaries.end());
    return listing;
}

CachePruneResult prune_cache(const fs::path& dir, uint64_t max_bytes, bool dry_run, std::time_t now) {
    const CacheListing listing = list_cache(dir, now);
    CachePruneResult r;
    r.bytes_left = listing.bytes;
    for (const CacheEntry& e : listing.entries) {
        if (r.bytes_left <= max_bytes) break;
        std::error_code ec;
        if (!dry_run && !fs::remove(e.file, ec) && ec) {
            r.failures.push_back(e.file.string() + ": " + ec.message());
            continue;
        }
        ++r.removed;
        r.freed += e.bytes;
        r.bytes_left -= e.bytes;
    }
    for (const fs::path& t : listing.stale_temporaries) {
        std::error_code ec;
        if (dry_run || fs::remove(t, ec) || !ec) ++r.temporaries_removed;
        else r.failures.push_back(t.string() + ": " + ec.message());
    }
    return r;
}

uint64_t parse_byte_size(const std::string& text, const std::string& where) {
    auto bad = [&] { return input_error(where, "not a size", "bytes or a number with K, M, G or T (binary: 1K = 1024), e.g. 500M or 10G", "'" + text + "'"); };
    if (text.empty()) throw bad();
    size_t used = 0;
    double value = 0.0;
    try {
        value = std::stod(text, &used);
    } catch (const std::exception&) {
        throw bad();
    }
    std::string unit = text.substr(used);
    if (!unit.empty() && (unit.back() == 'B' || unit.back() == 'b')) unit.pop_back();  // "10GB", "10GiB"
    if (unit.size() == 2 && (unit[1] == 'i' || unit[1] == 'I')) unit.pop_back();
    double scale = 1.0;
    if (unit.size() == 1) {
        const char* units = "KMGT";
        const char* p = std::strchr(units, std::toupper(static_cast<unsigned char>(unit[0])));
        if (!p || !*p) throw bad();
        scale = std::pow(1024.0, double(p - units + 1));
    } else if (!unit.empty()) {
        throw bad();
    }
    if (!std::isfinite(value) || value < 0.0 || value * scale > 1.8e19) throw bad();
    return uint64_t(std::llround(value * scale));
}

std::string format_byte_size(uint64_t bytes) {
    const char* units[] = {"bytes", "KiB", "MiB", "GiB", "TiB"};
    double v = double(bytes);
    int u = 0;
    while (v >= 1024.0 && u < 4) v /= 1024.0, ++u;
    return u == 0 ? std::to_string(bytes) + " bytes" : format_number(v, 3) + " " + units[u];
}

}  // namespace orbitrace
