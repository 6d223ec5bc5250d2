// Start-up without OpenImageIO (issue 23): the executable does not link it, commands that need no
// codec beyond EXR run without the liborbitrace_oiio.so plugin, the ones that need it fail
// naming the paths tried, and the decoded-texture cache gives the very pixels a decode gives,
// with concurrent processes sharing one cache folder.
#include <gtest/gtest.h>

#include "cli_util.h"

#include <filesystem>
#include <fstream>
#include <string>

namespace orbitrace::test {
namespace startup_tests {  // named: the test files of a module are compiled in batches

namespace fs = std::filesystem;

const std::string kBlog = quoted(kSourceDir + "/scenes/blog_scene.gltf");  // no textures
const std::string kTextured = quoted(std::string(ORBITRACE_TEST_MODELS_DIR) + "/AnimatedCube/AnimatedCube.gltf");
const std::string kSmallLitBy = " --camera auto --width 24 --height 18 --spp 4 --seed 0 -q --env ";
const std::string kSmall = kSmallLitBy + "studio";
const std::string kNoPlugin = "ORBITRACE_OIIO_PLUGIN=/nonexistent/liborbitrace_oiio.so ";

ProcessResult run_without_plugin(const std::string& args, const fs::path& dir = {}) {
    return run_command(kNoPlugin + quoted(ORBITRACE_BINARY) + " " + args, dir);
}

TEST(Startup, ExecutableDoesNotLinkOpenImageIO) {
    const ProcessResult r = run_command("ldd " + quoted(ORBITRACE_BINARY));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("libOpenEXR"), std::string::npos) << r.out;  // the listing is real
    EXPECT_EQ(r.out.find("OpenImageIO"), std::string::npos) << r.out;
}

TEST(Startup, ExrOnlyCommandsRunWithoutThePlugin) {
    const fs::path dir = fresh_dir("startup_no_plugin");
    EXPECT_EQ(run_without_plugin("--help").exit_code, 0);
    const ProcessResult version = run_without_plugin("--version");
    EXPECT_EQ(version.exit_code, 0) << version.err;
    EXPECT_NE(version.out.find("image revision "), std::string::npos) << version.out;  // what --resume compares
    const ProcessResult path = run_without_plugin("path " + quoted(kSourceDir + "/camera_paths/blog_orbit_y.json"));
    EXPECT_EQ(path.exit_code, 0) << path.err;
    EXPECT_NE(path.out.find("frame"), std::string::npos);
    const ProcessResult render = run_without_plugin("render " + kBlog + kSmall + " --out a.exr", dir);
    ASSERT_EQ(render.exit_code, 0) << render.err;
    const ProcessResult same = run_without_plugin("render " + kBlog + kSmall + " --out b.exr", dir);
    ASSERT_EQ(same.exit_code, 0) << same.err;
    const ProcessResult diff = run_without_plugin("diff a.exr b.exr --threshold 0", dir);
    EXPECT_EQ(diff.exit_code, 0) << diff.out << diff.err;
    // An EXR environment map is read through OpenEXR too (a frame will do as the map; that its
    // pixels are OpenImageIO's is ReadImage.ExrThroughOpenExrGivesOpenImageIosPixels).
    const ProcessResult env = run_without_plugin("render " + kBlog + kSmallLitBy + "a.exr --out e.exr", dir);
    ASSERT_EQ(env.exit_code, 0) << env.err;
    EXPECT_NE(run_without_plugin("diff e.exr a.exr --threshold 0", dir).exit_code, 0);  // the map lit the scene
}

TEST(Startup, CommandsThatNeedThePluginNameThePathsTried) {
    const fs::path dir = fresh_dir("startup_plugin_missing");
    const ProcessResult render = run_without_plugin("render " + kTextured + kSmall + " --out t.exr", dir);
    EXPECT_NE(render.exit_code, 0);
    EXPECT_NE(render.err.find("/nonexistent/liborbitrace_oiio.so: cannot open shared object file"), std::string::npos) << render.err;
    EXPECT_NE(render.err.find("ORBITRACE_OIIO_PLUGIN"), std::string::npos) << render.err;
    EXPECT_FALSE(fs::exists(dir / "t.exr"));

    ASSERT_EQ(run_orbitrace("render " + kBlog + kSmall + " --out f_0001.exr", dir).exit_code, 0);
    const ProcessResult preview = run_without_plugin("preview 'f_####.exr' --contact-sheet s.png", dir);
    EXPECT_NE(preview.exit_code, 0);
    EXPECT_NE(preview.err.find("liborbitrace_oiio.so"), std::string::npos) << preview.err;

    // A file that is not a shared library is named with the loader's reason.
    std::ofstream(dir / "broken.so") << "not a shared library";
    const ProcessResult broken = run_command("ORBITRACE_OIIO_PLUGIN=" + quoted((dir / "broken.so").string()) + " " +
                                             quoted(ORBITRACE_BINARY) + " render " + kTextured + kSmall + " --out t.exr", dir);
    EXPECT_NE(broken.exit_code, 0);
    EXPECT_NE(broken.err.find((dir / "broken.so").string() + ": "), std::string::npos) << broken.err;
}

TEST(Startup, TextureCacheHitsGiveTheSamePixelsAndProcessesShareIt) {
    const fs::path dir = fresh_dir("startup_texture_cache");
    ASSERT_EQ(run_orbitrace("render " + kTextured + kSmall + " --out plain.exr", dir).exit_code, 0);
    // Two processes fill one empty cache at once, then two read it (one with the plugin gone:
    // a hit decodes nothing).
    const std::string cached = quoted(ORBITRACE_BINARY) + " render " + kTextured + kSmall + " --cache-dir cache";
    const ProcessResult both =
        run_command("(" + cached + " --out w1.exr & a=$!; " + cached + " --out w2.exr & b=$!; wait $a && wait $b)", dir);
    ASSERT_EQ(both.exit_code, 0) << both.err;
    EXPECT_EQ(both.err.find("cache not written"), std::string::npos) << both.err;
    ASSERT_EQ(run_command(cached + " --out hit.exr", dir).exit_code, 0);
    const ProcessResult hit = run_command("ORBITRACE_CACHE_DIR=cache " + kNoPlugin + quoted(ORBITRACE_BINARY) +
                                          " render " + kTextured + kSmall + " --out hit_env.exr", dir);
    ASSERT_EQ(hit.exit_code, 0) << hit.err;
    for (const char* f : {"w1.exr", "w2.exr", "hit.exr", "hit_env.exr"}) {
        const ProcessResult d = run_orbitrace(std::string("diff ") + f + " plain.exr --threshold 0", dir);
        EXPECT_EQ(d.exit_code, 0) << f << "\n" << d.out << d.err;
    }
    size_t entries = 0;
    for (const auto& e : fs::directory_iterator(dir / "cache" / "textures")) {
        EXPECT_EQ(e.path().extension(), ".tex") << e.path();  // no temporary file left
        ++entries;
    }
    EXPECT_EQ(entries, 2u);
    // The same folder holds the processed meshes (scene/mesh_cache.h): the hits above read the
    // cube's mesh from it too, and the racing writers left no temporary file.
    size_t meshes = 0;
    for (const auto& e : fs::directory_iterator(dir / "cache" / "meshes")) {
        EXPECT_EQ(e.path().extension(), ".mesh") << e.path();
        ++meshes;
    }
    EXPECT_EQ(meshes, 1u);
}

}  // namespace startup_tests
}  // namespace orbitrace::test
