// A content-addressed cache of decoded textures (issue 23: a frame rendered as its own process,
// a farm task or a golden case, paid the whole texture decode every time). An entry is the
// TextureImage decode_images makes from one encoded image (tiled 8-bit RGBA or float RGBA), keyed
// by the hash and size of the encoded bytes and kTextureCacheFormat; later processes mmap it
// instead of decoding (the pages are shared between concurrent renders of the same scene).
//
// Safe for concurrent readers and writers without locks: an entry is written to a private
// temporary file in the cache folder and renamed over the final name, so a reader sees a whole
// old file or a whole new one; two writers of one key write the same bytes. A truncated, corrupt
// or foreign file is detected (magic, format, key, sizes and a hash of the pixels in its header)
// and reported as a miss, after which the caller decodes and stores the entry again.
#pragma once

#include "imageio/texture_image.h"
#include "scene/texture.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace orbitrace {

// Changes whenever the decoded layout or the decode settings change (OIIO's unassociated-alpha
// reading, make_tiled_rgba8's 4 x 4 blocks, the RGBA expansion of texture_image.h): part of the
// key, so an older orbitrace's entries are never read.
inline constexpr const char* kTextureCacheFormat = "orbitrace texture cache 2: oiio unassociated alpha, rgba8 tiled 4x4, rgba32f rows, 4-lane payload hash";

struct TextureCacheKey {
    uint64_t content_hash = 0;  // ContentHash of the encoded image bytes
    uint64_t content_size = 0;  // their length
};

// The entry's file: <dir>/textures/<16 hex digits>.tex (the hex is a hash of key and format).
std::filesystem::path texture_cache_file(const std::filesystem::path& dir, const TextureCacheKey& key);

// The cached decode, mapped read-only, or nullopt on a miss (no file, or one that fails any
// check; `why`, if given, says which). Never throws for what is in the file.
std::optional<TextureImage> texture_cache_load(const std::filesystem::path& dir, const TextureCacheKey& key,
                                               std::string* why = nullptr);

// Writes the entry atomically (creating the folders). False with the reason in *why when it
// cannot (read-only or full disk): the cache is an optimisation, never a failure of the render.
bool texture_cache_store(const std::filesystem::path& dir, const TextureCacheKey& key,
                         const TextureImage& image, std::string* why = nullptr);

// The MIP chain (scene/texture.h) of an 8-bit image, as sRGB colour or as data (they average
// differently), kept beside its decoded texels: every process that renders the image needs it,
// and making it costs a pass over all of level 0 (0.6 s of CPU for the courtyard's textures). An
// entry of the same file format and checks (<dir>/mips/<16 hex digits>.mip), keyed by the image's
// key, the interpretation and kMipCacheFormat, holding only the texels: the levels' layout is
// mip_chain_layout's of the image's size, which the entry records and the load checks.
inline constexpr const char* kMipCacheFormat =
    "orbitrace mip cache 1: from level 2 (4x4 blocks of level 0), 2x2 box averages in linear float, "
    "rgba8 per level in 4x4 blocks, nearest 8-bit encoding";
std::shared_ptr<const MipChain> mip_cache_load(const std::filesystem::path& dir, const TextureCacheKey& key, bool srgb,
                                               int width, int height, std::string* why = nullptr);
bool mip_cache_store(const std::filesystem::path& dir, const TextureCacheKey& key, bool srgb, int width, int height,
                     const MipChain& chain, std::string* why = nullptr);

}  // namespace orbitrace
