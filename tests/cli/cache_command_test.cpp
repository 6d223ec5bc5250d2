// `orbitrace cache`: the folder a textured render filled is listed by kind, pruned to a size and
// emptied, and a render afterwards fills it again; mistakes are input errors naming the flag.
#include <gtest/gtest.h>

#include "cli_util.h"

#include <filesystem>
#include <string>

namespace orbitrace::test {
namespace {

namespace fs = std::filesystem;

const std::string kTexturedRender = "render " + quoted(std::string(ORBITRACE_TEST_MODELS_DIR) + "/AnimatedCube/AnimatedCube.gltf") +
                                    " --camera auto --env studio --width 16 --height 12 --spp 2 -q --out t.exr --overwrite --cache-dir cache";

size_t entries(const fs::path& dir, const std::string& extension = "") {
    size_t n = 0;
    if (fs::exists(dir))
        for (const auto& e : fs::recursive_directory_iterator(dir)) {
            const std::string ext = e.path().extension().string();
            n += e.is_regular_file() && (extension.empty() ? ext == ".tex" || ext == ".mesh" || ext == ".mip" : ext == extension);
        }
    return n;
}

TEST(CacheCommand, ListsPrunesAndClearsWhatARenderCached) {
    const fs::path dir = fresh_dir("cache_command");
    ASSERT_EQ(run_orbitrace(kTexturedRender, dir).exit_code, 0);
    const size_t cached = entries(dir / "cache");
    ASSERT_EQ(entries(dir / "cache", ".tex"), 2u);  // AnimatedCube: base colour and metallic-roughness
    ASSERT_EQ(entries(dir / "cache", ".mesh"), 1u);  // and its cube
    ASSERT_GE(entries(dir / "cache", ".mip"), 1u);   // and the textures' MIP chains

    const ProcessResult list = run_orbitrace("cache cache", dir);
    ASSERT_EQ(list.exit_code, 0) << list.err;
    EXPECT_NE(list.out.find(std::to_string(cached) + " entries"), std::string::npos) << list.out;
    EXPECT_NE(list.out.find("(meshes: 1, "), std::string::npos) << list.out;
    EXPECT_NE(list.out.find("; textures: 2, "), std::string::npos) << list.out;

    const ProcessResult dry = run_orbitrace("cache cache --clear --dry-run", dir);
    ASSERT_EQ(dry.exit_code, 0) << dry.err;
    EXPECT_NE(dry.out.find("would remove " + std::to_string(cached) + " entries"), std::string::npos) << dry.out;
    EXPECT_EQ(entries(dir / "cache"), cached);

    // A limit just below the total removes one entry (the least recently used; all were used at
    // once here, the name breaks the tie), not all.
    uintmax_t total = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir / "cache")) total += e.is_regular_file() ? e.file_size() : 0;
    const ProcessResult prune = run_orbitrace("cache cache --max-size " + std::to_string(total - 1), dir);
    ASSERT_EQ(prune.exit_code, 0) << prune.err;
    EXPECT_NE(prune.out.find("removed 1 entries"), std::string::npos) << prune.out;
    EXPECT_EQ(entries(dir / "cache"), cached - 1);
    ASSERT_EQ(run_orbitrace(kTexturedRender, dir).exit_code, 0);  // the render stores it again
    EXPECT_EQ(entries(dir / "cache"), cached);

    ASSERT_EQ(run_orbitrace("cache cache --clear", dir).exit_code, 0);
    EXPECT_EQ(entries(dir / "cache"), 0u);
    EXPECT_TRUE(fs::exists(dir / "t.exr"));  // nothing outside the cache's entries

    const ProcessResult bad = run_orbitrace("cache cache --max-size lots", dir);
    EXPECT_EQ(bad.exit_code, 2);
    EXPECT_NE(bad.err.find("--max-size: not a size"), std::string::npos) << bad.err;
    const ProcessResult none = run_command("ORBITRACE_CACHE_DIR= " + quoted(ORBITRACE_BINARY) + " cache", dir);
    EXPECT_EQ(none.exit_code, 2);
    EXPECT_NE(none.err.find("no cache folder given"), std::string::npos) << none.err;
    const ProcessResult file = run_orbitrace("cache t.exr", dir);
    EXPECT_EQ(file.exit_code, 2);
    EXPECT_NE(file.err.find("t.exr: not a folder"), std::string::npos) << file.err;
}

}  // namespace
}  // namespace orbitrace::test
