#include "scene/texture_cache.h"

#include "core/hash.h"
#include "imageio/image.h"
#include "scene/cache_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstring>

namespace orbitrace {
namespace {

namespace fs = std::filesystem;

constexpr char kMagic[8] = {'O', 'R', 'B', 'T', 'E', 'X', 'C', '1'};
constexpr uint32_t kKindRgba8Tiled = 1, kKindRgba32f = 2;
constexpr size_t kHeaderBytes = 128;  // the pixels start here (a multiple of 16: float-aligned)

// The file's first bytes, native little-endian x86-64 layout (a cache is local to a machine; a
// file from another layout fails the magic / hash checks and is rebuilt).
struct Header {
    char magic[8];
    uint64_t format_hash;   // ContentHash of kTextureCacheFormat
    uint64_t content_hash;  // the key
    uint64_t content_size;
    int32_t width, height, source_channels;
    uint32_t kind;
    uint64_t payload_bytes;
    uint64_t payload_hash;  // payload_hash() of the pixels
    uint64_t header_hash;   // ContentHash of every byte above
};
static_assert(sizeof(Header) == 72 && offsetof(Header, header_hash) == 64 && sizeof(Header) <= kHeaderBytes);

uint64_t format_hash() { return ContentHash().add(std::string_view(kTextureCacheFormat)).value(); }

uint64_t header_hash(const Header& h) {
    return ContentHash().add(std::span(reinterpret_cast<const uint8_t*>(&h), offsetof(Header, header_hash))).value();
}

uint64_t payload_hash(const uint8_t* data, size_t size) { return cache_payload_hash(data, size); }

// Bytes of pixels an image of this shape and kind holds (0 for an impossible shape).
uint64_t expected_payload(int64_t width, int64_t height, uint32_t kind) {
    if (width <= 0 || height <= 0 || width > kMaxImageSide || height > kMaxImageSide) return 0;
    if (kind == kKindRgba8Tiled) return uint64_t((width + 3) / 4) * uint64_t((height + 3) / 4) * 64;
    if (kind == kKindRgba32f) return uint64_t(width) * uint64_t(height) * 16;
    return 0;
}

bool fail(std::string* why, const std::string& what) {
    if (why) *why = what;
    return false;
}

}  // namespace

fs::path texture_cache_file(const fs::path& dir, const TextureCacheKey& key) {
    const uint64_t name = ContentHash().add(key.content_hash).add(key.content_size).add(format_hash()).value();
    return dir / "textures" / (ContentHash::to_hex(name) + ".tex");
}

std::optional<TextureImage> texture_cache_load(const fs::path& dir, const TextureCacheKey& key, std::string* why) {
    const fs::path file = texture_cache_file(dir, key);
    Header h{};
    uint64_t file_size = 0;
    CacheFd fd(cache_open_entry(file, &h, sizeof h, kHeaderBytes, &file_size, why));
    if (fd.get() < 0) return std::nullopt;
    if (std::memcmp(h.magic, kMagic, sizeof kMagic) != 0 || h.header_hash != header_hash(h) ||
        h.format_hash != format_hash()) {
        fail(why, "not a cache entry of this format (magic, header hash or format differ)");
        return std::nullopt;
    }
    if (h.content_hash != key.content_hash || h.content_size != key.content_size) {
        fail(why, "entry of another image");
        return std::nullopt;
    }
    const uint64_t payload = expected_payload(h.width, h.height, h.kind);
    if (payload == 0 || h.payload_bytes != payload || file_size != kHeaderBytes + payload ||
        h.source_channels <= 0) {
        fail(why, "size does not match the header (truncated or extended)");
        return std::nullopt;
    }
    const size_t length = size_t(file_size);
    // Entries are replaced by rename, never rewritten in place, so these pages stay this file's.
    std::shared_ptr<void> mapping = cache_map_readonly(fd.get(), length, why);
    if (!mapping) return std::nullopt;
    auto* pixels = static_cast<uint8_t*>(mapping.get()) + kHeaderBytes;
    if (payload_hash(pixels, payload) != h.payload_hash) {
        fail(why, "pixels do not match the header's hash (corrupt)");
        return std::nullopt;
    }
    TextureImage image{h.width, h.height, h.source_channels, {}, {}};
    // Read-only pages behind non-const pointers: decode_images' consumers (scene/texture.h) only
    // ever read through shared_ptr<const ...>.
    if (h.kind == kKindRgba8Tiled)
        image.rgba8 = std::shared_ptr<uint8_t[]>(mapping, pixels);
    else
        image.rgba32f = std::shared_ptr<float[]>(mapping, reinterpret_cast<float*>(pixels));
    return image;
}

bool texture_cache_store(const fs::path& dir, const TextureCacheKey& key, const TextureImage& image, std::string* why) {
    const uint32_t kind = image.rgba8 ? kKindRgba8Tiled : image.rgba32f ? kKindRgba32f : 0;
    const uint64_t payload = expected_payload(image.width, image.height, kind);
    if (payload == 0) return fail(why, "nothing to store");
    const auto* pixels = kind == kKindRgba8Tiled ? image.rgba8.get() : reinterpret_cast<const uint8_t*>(image.rgba32f.get());

    Header h{};
    std::memcpy(h.magic, kMagic, sizeof kMagic);
    h.format_hash = format_hash();
    h.content_hash = key.content_hash;
    h.content_size = key.content_size;
    h.width = image.width;
    h.height = image.height;
    h.source_channels = image.source_channels;
    h.kind = kind;
    h.payload_bytes = payload;
    h.payload_hash = payload_hash(pixels, payload);
    h.header_hash = header_hash(h);
    uint8_t header[kHeaderBytes] = {};
    std::memcpy(header, &h, sizeof h);

    return cache_write_atomic(texture_cache_file(dir, key), {std::span<const uint8_t>(header, sizeof header),
                                                             std::span<const uint8_t>(pixels, payload)},
                              why);
}

}  // namespace orbitrace
