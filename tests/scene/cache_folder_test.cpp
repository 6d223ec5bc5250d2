// The cache folder's listing and least-recently-used pruning (`orbitrace cache`): only files of the
// caches' own shape are counted or removed, oldest use first, and abandoned temporaries once stale.
#include "scene/cache_folder.h"

#include "core/error.h"
#include "scratch.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>

#include <fstream>
#include <string>

namespace orbitrace {
namespace {

namespace fs = std::filesystem;

constexpr std::time_t kNow = 2000000000;

// A file of `bytes` bytes whose access time is `used` and modification time `written`.
void make_file(const fs::path& file, size_t bytes, std::time_t used, std::time_t written) {
    fs::create_directories(file.parent_path());
    std::ofstream(file, std::ios::binary) << std::string(bytes, 'x');
    const timespec times[2] = {{used, 0}, {written, 0}};
    ASSERT_EQ(::utimensat(AT_FDCWD, file.c_str(), times, 0), 0) << file;
}

TEST(CacheFolder, ListsOnlyEntriesOldestUseFirst) {
    test::ScratchDir dir;
    make_file(dir / "textures/00000000000000aa.tex", 100, kNow - 50, kNow - 900);   // used 50 s ago
    make_file(dir / "textures/00000000000000bb.tex", 200, kNow - 5000, kNow - 9000);  // oldest use
    make_file(dir / "meshes/00000000000000cc.mesh", 300, kNow - 9000, kNow - 10);   // written recently
    make_file(dir / "textures/notes.txt", 7, 0, 0);                                 // not an entry
    make_file(dir / "textures/00000000000000AA.tex", 7, 0, 0);                      // upper case: not ours
    make_file(dir / "00000000000000dd.tex", 7, 0, 0);                               // not in a kind folder
    make_file(dir / "textures/00000000000000ee.tex.tmp.123.4", 9, 0, kNow - 7200);  // abandoned
    make_file(dir / "textures/00000000000000ff.tex.tmp.123.5", 9, 0, kNow - 60);    // being written
    const CacheListing l = list_cache(dir.path(), kNow);
    ASSERT_EQ(l.entries.size(), 3u);
    EXPECT_EQ(l.entries[0].file.filename(), "00000000000000bb.tex");
    EXPECT_EQ(l.entries[1].file.filename(), "00000000000000aa.tex");
    EXPECT_EQ(l.entries[2].file.filename(), "00000000000000cc.mesh");  // written 10 s ago: its last use
    EXPECT_EQ(l.entries[2].kind, "meshes");
    EXPECT_EQ(l.bytes, 600u);
    ASSERT_EQ(l.stale_temporaries.size(), 1u);
    EXPECT_EQ(l.stale_temporaries[0].filename(), "00000000000000ee.tex.tmp.123.4");
    EXPECT_TRUE(list_cache(dir / "absent", kNow).entries.empty());
    EXPECT_THROW(list_cache(dir / "textures/notes.txt", kNow), InputError);
}

TEST(CacheFolder, PrunesLeastRecentlyUsedToTheLimitAndTouchesNothingElse) {
    test::ScratchDir dir;
    make_file(dir / "textures/00000000000000aa.tex", 100, kNow - 50, kNow - 900);
    make_file(dir / "textures/00000000000000bb.tex", 200, kNow - 5000, kNow - 9000);
    make_file(dir / "meshes/00000000000000cc.mesh", 300, kNow - 9000, kNow - 10);
    make_file(dir / "textures/notes.txt", 7, 0, 0);
    make_file(dir / "textures/00000000000000ee.tex.tmp.123.4", 9, 0, kNow - 7200);
    make_file(dir / "textures/00000000000000ff.tex.tmp.123.5", 9, 0, kNow - 60);

    const CachePruneResult dry = prune_cache(dir.path(), 450, true, kNow);
    EXPECT_EQ(dry.removed, 1u);
    EXPECT_TRUE(fs::exists(dir / "textures/00000000000000bb.tex"));  // dry run: nothing removed

    const CachePruneResult r = prune_cache(dir.path(), 450, false, kNow);  // 600 -> at most 450: the oldest use goes
    EXPECT_EQ(r.removed, 1u);
    EXPECT_EQ(r.freed, 200u);
    EXPECT_EQ(r.bytes_left, 400u);
    EXPECT_EQ(r.temporaries_removed, 1u);
    EXPECT_TRUE(r.failures.empty());
    EXPECT_FALSE(fs::exists(dir / "textures/00000000000000bb.tex"));
    EXPECT_TRUE(fs::exists(dir / "meshes/00000000000000cc.mesh"));
    EXPECT_FALSE(fs::exists(dir / "textures/00000000000000ee.tex.tmp.123.4"));
    EXPECT_TRUE(fs::exists(dir / "textures/00000000000000ff.tex.tmp.123.5"));

    const CachePruneResult all = prune_cache(dir.path(), 0, false, kNow);
    EXPECT_EQ(all.removed, 2u);
    EXPECT_EQ(all.bytes_left, 0u);
    EXPECT_TRUE(list_cache(dir.path(), kNow).entries.empty());
    EXPECT_TRUE(fs::exists(dir / "textures/notes.txt"));
    EXPECT_TRUE(fs::exists(dir / "textures/00000000000000ff.tex.tmp.123.5"));
}

TEST(CacheFolder, ByteSizes) {
    EXPECT_EQ(parse_byte_size("4096", "--max-size"), 4096u);
    EXPECT_EQ(parse_byte_size("500M", "--max-size"), 500u << 20);
    EXPECT_EQ(parse_byte_size("10G", "--max-size"), 10ull << 30);
    EXPECT_EQ(parse_byte_size("10GB", "--max-size"), 10ull << 30);
    EXPECT_EQ(parse_byte_size("1.5k", "--max-size"), 1536u);
    EXPECT_EQ(parse_byte_size("2TiB", "--max-size"), 2ull << 40);
    EXPECT_EQ(parse_byte_size("0", "--max-size"), 0u);
    for (const char* bad : {"", "ten", "5X", "-1G", "1e30", "nan", "5MM", "G"}) {
        SCOPED_TRACE(bad);
        try {
            parse_byte_size(bad, "--max-size");
            ADD_FAILURE() << "accepted";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("--max-size: not a size"), std::string::npos) << e.what();
        }
    }
    EXPECT_EQ(format_byte_size(512), "512 bytes");
    EXPECT_EQ(format_byte_size(1536), "1.5 KiB");
    EXPECT_EQ(format_byte_size(10ull << 30), "10 GiB");
}

}  // namespace
}  // namespace orbitrace
