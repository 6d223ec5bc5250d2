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
constexpr uint32_t kKindRgba8Tiled = 1, kKindRgba32f = 2, kKindMipRgba8 = 3;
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
    if (kind == kKindMipRgba8) return mip_chain_layout(int(width), int(height)).bytes;
    return 0;
}

// A MIP chain's entry is keyed as an image of its own: the image's key, the interpretation and
// the chain's format.
TextureCacheKey mip_key(const TextureCacheKey& key, bool srgb) {
    const uint64_t h = ContentHash().add(key.content_hash).add(std::string_view(srgb ? "srgb" : "data"))
                           .add(std::string_view(kMipCacheFormat)).value();
    return {h, key.content_size};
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

namespace {

// The entry's header and its mapped payload (verified), or a null mapping.
struct LoadedEntry {
    Header header{};
    std::shared_ptr<void> mapping;
    uint8_t* payload = nullptr;
};

LoadedEntry load_entry(const fs::path& file, const TextureCacheKey& key, std::string* why) {
    LoadedEntry e;
    Header& h = e.header;
    uint64_t file_size = 0;
    CacheFd fd(cache_open_entry(file, &h, sizeof h, kHeaderBytes, &file_size, why));
    if (fd.get() < 0) return e;
    if (std::memcmp(h.magic, kMagic, sizeof kMagic) != 0 || h.header_hash != header_hash(h) ||
        h.format_hash != format_hash()) {
        fail(why, "not a cache entry of this format (magic, header hash or format differ)");
        return e;
    }
    if (h.content_hash != key.content_hash || h.content_size != key.content_size) {
        fail(why, "entry of another image");
        return e;
    }
    const uint64_t payload = expected_payload(h.width, h.height, h.kind);
    if (payload == 0 || h.payload_bytes != payload || file_size != kHeaderBytes + payload ||
        h.source_channels <= 0) {
        fail(why, "size does not match the header (truncated or extended)");
        return e;
    }
    const size_t length = size_t(file_size);
    // Entries are replaced by rename, never rewritten in place, so these pages stay this file's.
    std::shared_ptr<void> mapping = cache_map_readonly(fd.get(), length, why);
    if (!mapping) return e;
    auto* pixels = static_cast<uint8_t*>(mapping.get()) + kHeaderBytes;
    if (payload_hash(pixels, payload) != h.payload_hash) {
        fail(why, "pixels do not match the header's hash (corrupt)");
        return e;
    }
    e.mapping = std::move(mapping);
    e.payload = pixels;
    return e;
}

bool store_entry(const fs::path& file, const TextureCacheKey& key, int width, int height, int source_channels,
                 uint32_t kind, const uint8_t* pixels, std::string* why) {
    const uint64_t payload = expected_payload(width, height, kind);
    if (payload == 0 || !pixels) return fail(why, "nothing to store");
    Header h{};
    std::memcpy(h.magic, kMagic, sizeof kMagic);
    h.format_hash = format_hash();
    h.content_hash = key.content_hash;
    h.content_size = key.content_size;
    h.width = width;
    h.height = height;
    h.source_channels = source_channels;
    h.kind = kind;
    h.payload_bytes = payload;
    h.payload_hash = payload_hash(pixels, payload);
    h.header_hash = header_hash(h);
    uint8_t header[kHeaderBytes] = {};
    std::memcpy(header, &h, sizeof h);
    return cache_write_atomic(file, {std::span<const uint8_t>(header, sizeof header), std::span<const uint8_t>(pixels, payload)},
                              why);
}

// A MIP chain's entry: <dir>/mips/<16 hex digits>.mip.
fs::path mip_cache_file(const fs::path& dir, const TextureCacheKey& key) {
    const uint64_t name = ContentHash().add(key.content_hash).add(key.content_size).add(format_hash()).value();
    return dir / "mips" / (ContentHash::to_hex(name) + ".mip");
}

}  // namespace

std::optional<TextureImage> texture_cache_load(const fs::path& dir, const TextureCacheKey& key, std::string* why) {
    const LoadedEntry e = load_entry(texture_cache_file(dir, key), key, why);
    if (!e.mapping) return std::nullopt;
    const Header& h = e.header;
    if (h.kind != kKindRgba8Tiled && h.kind != kKindRgba32f) {
        fail(why, "not a decoded image's entry");
        return std::nullopt;
    }
    TextureImage image{h.width, h.height, h.source_channels, {}, {}};
    // Read-only pages behind non-const pointers: decode_images' consumers (scene/texture.h) only
    // ever read through shared_ptr<const ...>.
    if (h.kind == kKindRgba8Tiled)
        image.rgba8 = std::shared_ptr<uint8_t[]>(e.mapping, e.payload);
    else
        image.rgba32f = std::shared_ptr<float[]>(e.mapping, reinterpret_cast<float*>(e.payload));
    return image;
}

std::shared_ptr<const MipChain> mip_cache_load(const fs::path& dir, const TextureCacheKey& key, bool srgb, int width,
                                               int height, std::string* why) {
    const TextureCacheKey k = mip_key(key, srgb);
    const LoadedEntry e = load_entry(mip_cache_file(dir, k), k, why);
    if (!e.mapping) return nullptr;
    if (e.header.kind != kKindMipRgba8 || e.header.width != width || e.header.height != height) {
        fail(why, "not this image's MIP chain");
        return nullptr;
    }
    auto chain = std::make_shared<MipChain>(mip_chain_layout(width, height));
    chain->texels = std::shared_ptr<uint8_t[]>(e.mapping, e.payload);  // read only, as above
    return chain;
}

bool mip_cache_store(const fs::path& dir, const TextureCacheKey& key, bool srgb, int width, int height,
                     const MipChain& chain, std::string* why) {
    if (chain.bytes != mip_chain_layout(width, height).bytes) return fail(why, "MIP chain of another size");
    const TextureCacheKey k = mip_key(key, srgb);
    return store_entry(mip_cache_file(dir, k), k, width, height, 4, kKindMipRgba8, chain.texels.get(), why);
}

bool texture_cache_store(const fs::path& dir, const TextureCacheKey& key, const TextureImage& image, std::string* why) {
    const uint32_t kind = image.rgba8 ? kKindRgba8Tiled : image.rgba32f ? kKindRgba32f : 0;
    const auto* pixels = kind == kKindRgba8Tiled ? image.rgba8.get() : reinterpret_cast<const uint8_t*>(image.rgba32f.get());
    return store_entry(texture_cache_file(dir, key), key, image.width, image.height, image.source_channels, kind, pixels, why);
}

}  // namespace orbitrace
