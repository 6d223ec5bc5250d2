// The decoded-texture cache (scene/texture_cache.h): a hit gives the very texels a decode gives,
// damaged entries are misses that the next load rebuilds, and concurrent writers and readers of
// one entry never see a partial file.
#include "core/hash.h"
#include "scene/gltf_loader.h"
#include "scene/texture_cache.h"

#include <gtest/gtest.h>

#include "scratch.h"

#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

namespace orbitrace {
namespace {

namespace fs = std::filesystem;

// AnimatedCube: an 892 KB PNG base colour (8-bit, tiled in memory) and a small metallic-roughness PNG.
const std::string kScene = std::string(ORBITRACE_TEST_MODELS_DIR) + "/AnimatedCube/AnimatedCube.gltf";

std::vector<uint8_t> texel_bytes(const Scene& scene) {
    std::vector<uint8_t> all;
    for (const Texture& t : scene.textures) {
        const auto* p = static_cast<const uint8_t*>(t.storage());
        all.insert(all.end(), p, p + t.texel_bytes());
        all.push_back(t.rgba8 ? 8 : 32);
    }
    return all;
}

// Collects the texture cache's warnings (AnimatedCube also warns about its animation).
Scene load(const fs::path& cache_dir, std::vector<std::string>* warnings = nullptr) {
    LoadOptions options;
    options.texture_cache_dir = cache_dir;
    options.warn = [warnings](const std::string& w) {
        if (warnings && w.find("cache not written") != std::string::npos) warnings->push_back(w);  // not "cache": a checkout path may hold it
    };
    return load_gltf(kScene, options);
}

std::vector<fs::path> entries(const fs::path& cache_dir) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(cache_dir / "textures")) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    return files;
}

std::vector<ino_t> inodes(const std::vector<fs::path>& files) {
    std::vector<ino_t> out;
    for (const fs::path& f : files) {
        struct stat st{};
        out.push_back(::stat(f.c_str(), &st) == 0 ? st.st_ino : 0);
    }
    return out;
}

TextureImage small_image(uint8_t seed) {
    TextureImage image{5, 3, 4, {}, {}};  // 5 x 3: padded to 2 x 1 blocks of 4 x 4
    image.rgba8 = std::shared_ptr<uint8_t[]>(new uint8_t[2 * 64]);
    for (int i = 0; i < 2 * 64; ++i) image.rgba8[i] = uint8_t(seed + 7 * i);
    return image;
}

TEST(TextureCache, HitGivesTheDecodedTexelsAndDecodesNothing) {
    const fs::path dir = test::scratch_dir("texture_cache_hit");
    const std::vector<uint8_t> decoded = texel_bytes(load({}));
    ASSERT_FALSE(decoded.empty());
    const Scene first = load(dir);  // a miss: decodes and stores
    EXPECT_EQ(texel_bytes(first), decoded);
    const std::vector<fs::path> files = entries(dir);
    ASSERT_EQ(files.size(), 2u);  // one entry per image, no temporary file left
    for (const fs::path& f : files) EXPECT_EQ(f.extension(), ".tex") << f;

    // A hit maps the entry and stores nothing: a store would have renamed a new file (inode) in.
    const std::vector<ino_t> before = inodes(files);
    std::vector<std::string> warnings;
    const Scene second = load(dir, &warnings);
    EXPECT_EQ(inodes(files), before);
    EXPECT_EQ(texel_bytes(second), decoded);
    EXPECT_TRUE(warnings.empty()) << warnings.front();
    EXPECT_EQ(second.content_hash, first.content_hash);
}

TEST(TextureCache, CorruptTruncatedOrForeignEntriesAreMissesAndAreRebuilt) {
    const fs::path dir = test::scratch_dir("texture_cache_corrupt");
    const std::vector<uint8_t> decoded = texel_bytes(load(dir));
    const std::vector<fs::path> files = entries(dir);
    ASSERT_EQ(files.size(), 2u);
    const auto size0 = fs::file_size(files[0]);
    {  // one pixel byte flipped in the first entry
        std::fstream f(files[0], std::ios::in | std::ios::out | std::ios::binary);
        f.seekg(std::streamoff(size0 - 1));
        const char c = char(f.get());
        f.seekp(std::streamoff(size0 - 1));
        f.put(char(c ^ 0x40));
    }
    fs::resize_file(files[1], fs::file_size(files[1]) / 2);  // the second truncated
    std::vector<std::string> warnings;
    EXPECT_EQ(texel_bytes(load(dir, &warnings)), decoded);
    EXPECT_TRUE(warnings.empty());
    EXPECT_EQ(fs::file_size(files[0]), size0);
    // Rebuilt: both load again as hits, leaving the files as they are.
    const std::vector<ino_t> rebuilt = inodes(files);
    EXPECT_EQ(texel_bytes(load(dir)), decoded);
    EXPECT_EQ(inodes(files), rebuilt);
    // A garbage file in place of an entry, too.
    std::ofstream(files[0], std::ios::binary | std::ios::trunc) << std::string(4096, 'x');
    EXPECT_EQ(texel_bytes(load(dir)), decoded);
}

std::vector<uint8_t> mip_bytes(const Scene& scene) {
    std::vector<uint8_t> all;
    for (const Texture& t : scene.textures)
        if (t.mips) all.insert(all.end(), t.mips->texels.get(), t.mips->texels.get() + t.mips->bytes);
    return all;
}

std::vector<fs::path> mip_entries(const fs::path& cache_dir) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(cache_dir / "mips")) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    return files;
}

// The MIP chains every render of the image needs are kept beside the decoded texels: a hit maps
// them (nothing stored again) with the very bytes make_mip_chain makes, a damaged one is rebuilt,
// and an entry is only ever this image's chain for this interpretation.
TEST(TextureCache, MipChainsAreCachedBesideTheirImages) {
    const fs::path dir = test::scratch_dir("texture_cache_mips");
    const std::vector<uint8_t> made = mip_bytes(load({}));
    ASSERT_FALSE(made.empty());
    EXPECT_EQ(mip_bytes(load(dir)), made);
    const std::vector<fs::path> files = mip_entries(dir);
    ASSERT_GE(files.size(), 1u);
    for (const fs::path& f : files) EXPECT_EQ(f.extension(), ".mip") << f;
    const std::vector<ino_t> before = inodes(files);
    std::vector<std::string> warnings;
    EXPECT_EQ(mip_bytes(load(dir, &warnings)), made);
    EXPECT_EQ(inodes(files), before);  // hits: nothing renamed in
    EXPECT_TRUE(warnings.empty()) << warnings.front();

    {  // the last texel byte of the first chain flipped: a miss, rebuilt with the same bytes
        const auto size = fs::file_size(files[0]);
        std::fstream f(files[0], std::ios::in | std::ios::out | std::ios::binary);
        f.seekg(std::streamoff(size - 1));
        const char c = char(f.get());
        f.seekp(std::streamoff(size - 1));
        f.put(char(c ^ 0x20));
    }
    EXPECT_EQ(mip_bytes(load(dir)), made);
    EXPECT_NE(inodes(files), before);
    EXPECT_EQ(mip_bytes(load(dir)), made);

    // Another size or interpretation is not this entry's chain.
    const Scene scene = load({});
    const Texture* t = nullptr;
    for (const Texture& x : scene.textures)
        if (x.mips) t = &x;
    ASSERT_TRUE(t);
    const fs::path own = test::scratch_dir("texture_cache_mips_own");
    const TextureCacheKey key{123, 456};
    ASSERT_TRUE(mip_cache_store(own, key, t->srgb, t->width, t->height, *t->mips));
    std::string why;
    const auto hit = mip_cache_load(own, key, t->srgb, t->width, t->height, &why);
    ASSERT_TRUE(hit) << why;
    EXPECT_EQ(std::memcmp(hit->texels.get(), t->mips->texels.get(), t->mips->bytes), 0);
    EXPECT_FALSE(mip_cache_load(own, key, t->srgb, t->width + 4, t->height, &why));
    EXPECT_EQ(why, "not this image's MIP chain");
    EXPECT_FALSE(mip_cache_load(own, key, !t->srgb, t->width, t->height, &why));
    EXPECT_EQ(why, "not cached");
    EXPECT_FALSE(mip_cache_store(own, key, t->srgb, t->width * 2, t->height, *t->mips, &why));
}

TEST(TextureCache, EntryChecksNameWhatIsWrong) {
    const fs::path dir = test::scratch_dir("texture_cache_checks");
    const TextureCacheKey key{0x1234, 99};
    std::string why;
    EXPECT_FALSE(texture_cache_load(dir, key, &why));
    EXPECT_EQ(why, "not cached");
    ASSERT_TRUE(texture_cache_store(dir, key, small_image(1), &why)) << why;
    const std::optional<TextureImage> hit = texture_cache_load(dir, key, &why);
    ASSERT_TRUE(hit);
    EXPECT_EQ(hit->width, 5);
    EXPECT_EQ(hit->height, 3);
    EXPECT_EQ(hit->source_channels, 4);
    EXPECT_EQ(std::memcmp(hit->rgba8.get(), small_image(1).rgba8.get(), 128), 0);
    EXPECT_FALSE(texture_cache_load(dir, TextureCacheKey{0x1234, 98}, &why));  // another key: another file
    EXPECT_EQ(why, "not cached");
    // An entry stored under the wrong name (a copied file) is refused by its header's key.
    fs::copy_file(texture_cache_file(dir, key), texture_cache_file(dir, {0x1234, 98}));
    EXPECT_FALSE(texture_cache_load(dir, TextureCacheKey{0x1234, 98}, &why));
    EXPECT_EQ(why, "entry of another image");
    std::ofstream(texture_cache_file(dir, key), std::ios::binary | std::ios::app) << 'x';
    EXPECT_FALSE(texture_cache_load(dir, key, &why));
    EXPECT_EQ(why, "size does not match the header (truncated or extended)");
    fs::resize_file(texture_cache_file(dir, key), 40);
    EXPECT_FALSE(texture_cache_load(dir, key, &why));
    EXPECT_EQ(why, "truncated header");
}

TEST(TextureCache, ConcurrentWritersAndReadersOfOneEntry) {
    const fs::path dir = test::scratch_dir("texture_cache_concurrent");
    const TextureCacheKey key{0xfeed, 1234};
    const TextureImage image = small_image(3);
    std::atomic<int> hits{0}, bad{0}, writers_left{4};
    std::vector<std::thread> threads;
    for (int t = 0; t < 8; ++t)
        threads.emplace_back([&, t] {
            if (t % 2 == 0) {
                for (int i = 0; i < 200; ++i) {
                    std::string why;
                    if (!texture_cache_store(dir, key, image, &why)) ++bad;
                }
                --writers_left;
                return;
            }
            // Readers keep reading while any writer writes (a reader may start before the
            // first store, or run its loop before a writer thread starts), then once more after.
            bool seen = false;  // once the entry exists, writers replacing it never make a reader miss
            for (int i = 0; i < 200 || writers_left.load() > 0; ++i) {
                if (std::optional<TextureImage> hit = texture_cache_load(dir, key)) {
                    ++hits;
                    seen = true;
                    if (std::memcmp(hit->rgba8.get(), image.rgba8.get(), 128) != 0) ++bad;
                } else if (seen) {
                    ++bad;
                }
            }
            if (!texture_cache_load(dir, key)) ++bad;  // every writer is done: the entry is there
        });
    for (std::thread& t : threads) t.join();
    EXPECT_EQ(bad.load(), 0);
    EXPECT_GT(hits.load(), 0);
    EXPECT_EQ(entries(dir).size(), 1u);  // the entry, no temporary file left
}

TEST(TextureCache, UnwritableFolderWarnsOnceAndLoads) {
    const fs::path dir = test::scratch_dir("texture_cache_readonly");
    std::ofstream(dir / "textures") << "a file where the folder should be";
    std::vector<std::string> warnings;
    EXPECT_EQ(texel_bytes(load(dir, &warnings)), texel_bytes(load({})));
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("texture cache not written"), std::string::npos) << warnings[0];
}

}  // namespace
}  // namespace orbitrace
