// Hostile glTF files (issue 21): each reproducer in tests/fuzz_regressions/ must give the exact
// InputError below, naming the file, the JSON pointer and what was expected, and nothing worse:
// no memory corruption (run under ASan), no file read outside the scene's folder, no hang on a
// FIFO, no stack overflow, no allocation a few bytes of JSON can make huge.
#include "core/error.h"
#include "imageio/image.h"
#include "scene/gltf_loader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "scratch.h"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace orbitrace {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const fs::path kRegressions = fs::path(ORBITRACE_SOURCE_DIR) / "tests" / "fuzz_regressions";

std::string regression(const std::string& name) { return (kRegressions / name).string(); }

std::string error_of(const fs::path& file, const LoadOptions& options = {}) {
    LoadOptions opt = options;
    opt.warn = [](const std::string&) {};
    try {
        load_gltf(file, opt);
    } catch (const InputError& e) {
        return e.what();
    }
    return "(no error)";
}

// The error for reproducer `name`, after the "<file>:" prefix every message starts with.
std::string error_after_file(const std::string& name) {
    const std::string e = error_of(regression(name));
    const std::string prefix = regression(name) + ":";
    return e.rfind(prefix, 0) == 0 ? e.substr(prefix.size()) : "(not prefixed by the file) " + e;
}

std::string read_text(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// A copy of reproducer `name` in a fresh folder, for the cases that need things beside it.
fs::path copy_to_scratch(const std::string& name, const fs::path& dir) {
    fs::copy_file(kRegressions / name, dir / name);
    return dir / name;
}

// One triangle's 44 bytes: positions (0,0,0) (1,0,0) (0,1,0), indices 0 1 2 and 2 bytes of padding.
void write_triangle_bin(const fs::path& p) {
    const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const uint16_t idx[4] = {0, 1, 2, 0};
    std::ofstream out(p, std::ios::binary);
    out.write(reinterpret_cast<const char*>(pos), sizeof pos);
    out.write(reinterpret_cast<const char*>(idx), sizeof idx);
}

// A one-triangle scene whose buffer is the external file `uri`.
void write_scene_with_buffer(const fs::path& p, const std::string& uri) {
    std::ofstream(p) << R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
      "buffers": [{"byteLength": 44, "uri": ")" << uri << R"("}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]})";
}

// ---- Sizes that wrapped around and allocations the file does not pay for ----------------------

TEST(HostileSizes, AccessorCountAndOffsetsCannotWrapAround) {
    // count (2^64 + 2) / 3: stride * (count - 1) + 12 wrapped to 8 and count * 3 doubles to 2.
    EXPECT_EQ(error_after_file("accessor_count_wrap_vec3.gltf"),
              "/accessors/0: accessor reads past the end of its bufferView; expected 6148914691236517206 elements "
              "of 12 bytes, 12 apart, from byteOffset 0 within bufferView 0, found bufferView byteLength 36");
    // byteOffset 2^64 - 2^20 pointed before the buffer.
    EXPECT_EQ(error_after_file("accessor_byteoffset_wrap.gltf"),
              "/accessors/0: accessor reads past the end of its bufferView; expected 87382 elements of 12 bytes, "
              "12 apart, from byteOffset 18446744073708503040 within bufferView 0, found bufferView byteLength 36");
    EXPECT_EQ(error_after_file("bufferview_byteoffset_wrap.gltf"),
              "/bufferViews/0: bufferView extends past its buffer; expected byteOffset + byteLength <= 44, "
              "found byteOffset 18446744073709551608, byteLength 44");
}

TEST(HostileSizes, ImageBufferViewsAreCheckedBeforeDecoding) {
    // tinygltf hands an image's bufferView to the decoder without checking it against the buffer.
    EXPECT_EQ(error_after_file("image_bufferview_past_buffer.gltf"),
              "/bufferViews/3: bufferView extends past its buffer; expected byteOffset + byteLength <= 68, "
              "found byteOffset 1000000, byteLength 16");
    EXPECT_EQ(error_after_file("fuzz-crash-86fa73ca-image-view-overread.gltf"),
              "/bufferViews/3: bufferView extends past its buffer; expected byteOffset + byteLength <= 141, "
              "found byteOffset 68, byteLength 4000000");
    EXPECT_EQ(error_after_file("fuzz-leak-4e48e2e5-oiio-geterror.gltf"),
              "/accessors/2: bufferView index out of range; expected 0..2, found 4");
}

TEST(HostileSizes, AccessorsWithoutABufferViewAreCapped) {
    // 700 bytes asked for 2^26 VEC3 zeros, four times: 3.2 GB of doubles.
    EXPECT_EQ(error_after_file("accessor_no_bufferview_2pow26_x4.gltf"),
              "/accessors/0/count: accessor without a bufferView is too large; expected at most 11184810 "
              "elements of type VEC3 (256 MiB decoded), found 67108864");
}

TEST(HostileSizes, ImageHeadersOverTheLimitsAreRefusedBeforeDecoding) {
    // A PNG of 69 bytes declaring 30000 x 30000 RGBA (make_png_bomb.py writes whole ones).
    EXPECT_EQ(error_after_file("texture_png_bomb.gltf"),
              "/images/0: png_header_30000x30000.png: image too large to decode; expected at most 16384 pixels "
              "a side, 16384 x 8192 pixels and 2^29 values, found 30000 x 30000 pixels of 4 channels");
    // An environment map's header, read by the same function.
    try {
        read_image(regression("env_hdr_header_100000x100000.hdr"));
        ADD_FAILURE() << "no error";
    } catch (const ImageTooLarge& e) {
        EXPECT_EQ(std::string(e.what()),
                  regression("env_hdr_header_100000x100000.hdr") +
                      ": image too large to decode; expected at most 16384 pixels a side, 16384 x 8192 pixels and "
                      "2^29 values, found 100000 x 100000 pixels of 3 channels");
    }
}

// ---- Depth -----------------------------------------------------------------------------------

TEST(HostileDepth, DeepJsonIsRefusedBeforeTinygltfParsesIt) {
    // extras nested 30,000 deep: tinygltf copies extras recursively.
    EXPECT_EQ(error_after_file("extras_nested_30000.gltf"),
              "1:1144: JSON nested deeper than 512 levels; expected at most 512 nested arrays and objects, "
              "found more at byte 1143");
}

TEST(HostileDepth, ALongNodeChainLoadsWithoutRecursion) {
    // make_chain.py 15000: the recursive visit overflowed the stack.
    const int n = 15000;
    std::string nodes;
    for (int i = 0; i < n; ++i) nodes += R"({"children": [)" + std::to_string(i + 1) + "]},";
    nodes += R"({"mesh": 0})";
    const fs::path dir = test::scratch_dir("hostile_chain");
    write_triangle_bin(dir / "tri.bin");
    write_scene_with_buffer(dir / "chain.gltf", "tri.bin");
    std::string text = read_text(dir / "chain.gltf");
    text.replace(text.find(R"({"mesh": 0})"), 11, nodes);
    std::ofstream(dir / "chain.gltf") << text;
    LoadOptions opt;
    opt.warn = [](const std::string&) {};
    const Scene s = load_gltf(dir / "chain.gltf", opt);
    ASSERT_EQ(s.instances.size(), 1u);
    EXPECT_EQ(s.nodes[n].parent, n - 1);
    EXPECT_EQ(s.nodes[0].parent, -1);
}

// ---- The node graph is a forest --------------------------------------------------------------

TEST(HostileNodes, ANodeWithTwoParentsIsRefusedWithBoth) {
    // Each node lists its child twice: 2^20 placements after 20 levels.
    EXPECT_EQ(error_after_file("node_dag_20_levels.gltf"),
              "/nodes/1: /nodes/0/children/0 and /nodes/0/children/1 both claim node 1; expected each node in at "
              "most one children list (glTF nodes form a forest)");
    EXPECT_EQ(error_after_file("node_cycle.gltf"), "/nodes/0: the node hierarchy has a cycle");
}

TEST(HostileNodes, RootsListedTwiceAndPlacesInTheDefaultScene) {
    const fs::path dir = test::scratch_dir("hostile_roots");
    write_triangle_bin(dir / "tri.bin");
    write_scene_with_buffer(dir / "base.gltf", "tri.bin");
    const std::string base = read_text(dir / "base.gltf");
    auto variant = [&](const std::string& name, const std::string& from, const std::string& to) {
        std::string t = base;
        t.replace(t.find(from), from.size(), to);
        std::ofstream(dir / name) << t;
        return dir / name;
    };
    const std::string scenes = R"("scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}])";
    const fs::path twice = variant("twice.gltf", scenes, R"("scene": 1, "scenes": [{"nodes": []}, {"nodes": [1, 0]}], "nodes": [{"mesh": 0}, {"children": [0]}])");
    EXPECT_EQ(error_of(twice), twice.string() + ":/nodes/0: /nodes/1/children/0 and /scenes/1/nodes/1 both claim node 0; "
                                                "expected each node once in the scene's roots and children lists (glTF nodes form a forest)");
    // A bad root is named in the default scene, not in scene 0.
    const fs::path bad_root = variant("bad_root.gltf", scenes, R"("scene": 1, "scenes": [{"nodes": [0]}, {"nodes": [0, 7]}], "nodes": [{"mesh": 0}])");
    EXPECT_EQ(error_of(bad_root), bad_root.string() + ":/scenes/1/nodes/1: node index out of range; expected 0..0, found 7");
    // A light is named by its node's index, not its name.
    const fs::path light = variant("light.gltf", scenes, R"("scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0, "name": "lamp", "extensions": {"KHR_lights_punctual": {"light": 3}}}])");
    EXPECT_EQ(error_of(light), light.string() + ":/nodes/0/extensions/KHR_lights_punctual/light: light index out of range; "
                                                "expected 0..-1, found 3");
}

// ---- URIs --------------------------------------------------------------------------------------

TEST(HostileUris, AbsoluteAndClimbingUrisAreRefusedWithoutReadingThem) {
    const std::string inside = "expected a path inside the scene's folder " + fs::weakly_canonical(kRegressions).string() +
                               " (--allow-outside-uris lifts this)";
    EXPECT_EQ(error_after_file("buffer_absolute_etc_passwd.gltf"),
              "/buffers/0/uri: absolute URI; " + inside + ", found '/etc/passwd'");
    EXPECT_EQ(error_after_file("buffer_dotdot_etc_passwd.gltf"),
              "/buffers/0/uri: URI leaves the scene's folder; " + inside + ", found '../../../../../../../../../etc/passwd'");
    // It used to say "File size mismatch : ..., requestedBytes 1, but got 1321": any file's size.
    EXPECT_EQ(error_after_file("buffer_dotdot_size_oracle.gltf"),
              "/buffers/0/uri: URI leaves the scene's folder; " + inside + ", found '../../../../../../../../../etc/passwd'");
}

TEST(HostileUris, SymlinksOutOfTheFolderAreRefusedAndTheFlagAllowsThem) {
    const fs::path dir = test::scratch_dir("hostile_symlink");
    fs::create_directories(dir / "scene" / "sub");
    write_triangle_bin(dir / "outside.bin");
    write_triangle_bin(dir / "scene" / "sub" / "inside.bin");
    fs::create_symlink("../outside.bin", dir / "scene" / "escape.bin");
    fs::create_symlink("sub/inside.bin", dir / "scene" / "link.bin");
    const fs::path folder = fs::weakly_canonical(dir / "scene");
    write_scene_with_buffer(dir / "scene" / "escape.gltf", "escape.bin");
    EXPECT_EQ(error_of(dir / "scene" / "escape.gltf"),
              (dir / "scene" / "escape.gltf").string() + ":/buffers/0/uri: URI leaves the scene's folder; expected a path "
              "inside the scene's folder " + folder.string() + " (--allow-outside-uris lifts this), found 'escape.bin'");
    write_scene_with_buffer(dir / "scene" / "dotdot.gltf", "sub/../../outside.bin");
    EXPECT_THAT(error_of(dir / "scene" / "dotdot.gltf"), HasSubstr(":/buffers/0/uri: URI leaves the scene's folder"));
    // Inside the folder, through a symlink and with "..": fine.
    write_scene_with_buffer(dir / "scene" / "inside.gltf", "sub/../link.bin");
    EXPECT_EQ(error_of(dir / "scene" / "inside.gltf"), "(no error)");
    // Percent-encoded, as tinygltf decodes it, the place is still found.
    write_scene_with_buffer(dir / "scene" / "encoded.gltf", "%2E%2E/outside.bin");
    EXPECT_THAT(error_of(dir / "scene" / "encoded.gltf"), HasSubstr("encoded.gltf:/buffers/0/uri: URI leaves the scene's folder"));
    LoadOptions allow;
    allow.allow_outside_uris = true;
    EXPECT_EQ(error_of(dir / "scene" / "escape.gltf", allow), "(no error)");
    EXPECT_EQ(error_of(dir / "scene" / "dotdot.gltf", allow), "(no error)");
}

TEST(HostileUris, AMissingBufferIsNotTakenFromTheCurrentFolder) {
    const fs::path dir = test::scratch_dir("hostile_cwd");
    fs::create_directories(dir / "scene");
    fs::create_directories(dir / "cwd");
    write_triangle_bin(dir / "cwd" / "cwdonly.bin");
    const fs::path scene = copy_to_scratch("buffer_cwd_fallback.gltf", dir / "scene");
    const fs::path before = fs::current_path();
    fs::current_path(dir / "cwd");
    const std::string e = error_of(scene);
    fs::current_path(before);
    EXPECT_EQ(e, scene.string() + ":/buffers/0/uri: buffer file not found; expected 'cwdonly.bin' in the scene's folder " +
                     fs::weakly_canonical(dir / "scene").string());
}

TEST(HostileUris, FifosFoldersAndDevicesAreNotOpened) {
    const fs::path dir = test::scratch_dir("hostile_fifo");
    ASSERT_EQ(::mkfifo((dir / "fifo.bin").c_str(), 0600), 0);
    ASSERT_EQ(::mkfifo((dir / "fifo.png").c_str(), 0600), 0);
    fs::create_directories(dir / "adir.png");
    const fs::path buffer_fifo = copy_to_scratch("buffer_uri_fifo.gltf", dir);
    EXPECT_EQ(error_of(buffer_fifo), buffer_fifo.string() + ":/buffers/0/uri: URI names a FIFO, not a file; "
                                                            "expected a regular file, found 'fifo.bin'");
    const fs::path image_fifo = copy_to_scratch("image_uri_fifo.gltf", dir);
    EXPECT_EQ(error_of(image_fifo), image_fifo.string() + ":/images/0/uri: URI names a FIFO, not a file; "
                                                          "expected a regular file, found 'fifo.png'");
    const fs::path image_folder = copy_to_scratch("image_uri_is_folder.gltf", dir);
    EXPECT_EQ(error_of(image_folder), image_folder.string() + ":/images/0/uri: URI names a folder, not a file; "
                                                              "expected a regular file, found 'adir.png'");
    // A device as the scene file itself: /dev/zero would be read forever.
    EXPECT_EQ(error_of("/dev/zero"), "/dev/zero: cannot read scene file; expected a regular, readable file, found a device");
    const fs::path scene_fifo = dir / "scene.gltf";
    ASSERT_EQ(::mkfifo(scene_fifo.c_str(), 0600), 0);
    EXPECT_EQ(error_of(scene_fifo), scene_fifo.string() + ": cannot read scene file; expected a regular, readable file, found a FIFO");
}

// ---- Numbers beyond float ------------------------------------------------------------------------

TEST(HostileNumbers, ValuesBeyondFloatAndTheSceneExtentAreRefused) {
    EXPECT_EQ(error_after_file("node_scale_1e39.gltf"),
              "/nodes/0/scale/0: number in node transform beyond float range; expected |x| <= 3.4e38, found 1e+39");
    EXPECT_EQ(error_after_file("node_translation_1e300.gltf"),
              "/nodes/0/translation/0: number in node transform beyond float range; expected |x| <= 3.4e38, found 1e+300");
    EXPECT_EQ(error_after_file("camera_node_far_away.gltf"),
              "/nodes/1/translation/2: number in node transform beyond float range; expected |x| <= 3.4e38, found 1e+300");
    EXPECT_EQ(error_after_file("emissive_strength_1e39.gltf"),
              "/materials/0/extensions/KHR_materials_emissive_strength/emissiveStrength: number beyond float range; "
              "expected |x| <= 3.4e38, found 1e+39");
    EXPECT_EQ(error_after_file("camera_aspect_1e-12.gltf"),
              "/cameras/0/perspective/aspectRatio: aspect ratio out of range; expected 0.001 <= aspectRatio <= 1000, "
              "found 1e-12");
    EXPECT_EQ(error_after_file("camera_zero_scale_unclear_error.gltf"),
              "/nodes/1: camera matrix has no orientation; expected finite, non-zero scale and non-collinear Y and Z axes");
}

TEST(HostileNumbers, RotationKeysMustBeUnitQuaternions) {
    // A zero quaternion normalises to NaN: the camera riding the node rendered NaN, exit 0.
    EXPECT_EQ(error_after_file("animation_rotation_zero_quat.gltf"),
              "/animations/0/samplers/0/output: rotation key 0: quaternion is not unit length; expected a norm "
              "within 0.001 of 1, found norm 0");
}

TEST(HostileNumbers, WorldCoordinatesAreLimitedAfterTheHierarchy) {
    // Each scale fits a float; their product, 1e20 x 1e20, does not, and 1e10 x 1e10 is past 1e15.
    const fs::path dir = test::scratch_dir("hostile_extent");
    write_triangle_bin(dir / "tri.bin");
    write_scene_with_buffer(dir / "base.gltf", "tri.bin");
    const std::string base = read_text(dir / "base.gltf");
    auto nested = [&](const std::string& name, const std::string& s, const std::string& translation) {
        std::string t = base;
        const std::string from = R"("nodes": [{"mesh": 0}])";
        t.replace(t.find(from), from.size(),
                  R"("nodes": [{"children": [1], "scale": [)" + s + "," + s + "," + s + R"(]}, {"mesh": 0, "scale": [)" + s +
                      "," + s + "," + s + R"(], "translation": )" + translation + "}]");
        std::ofstream(dir / name) << t;
        return dir / name;
    };
    const fs::path overflow = nested("overflow.gltf", "1e20", "[0, 0, 0]");
    EXPECT_EQ(error_of(overflow), overflow.string() + ":/nodes/1: world transform beyond float range (the product of its "
                                                      "parents' transforms); expected matrix entries |x| <= 3.4e38, found 1e+40");
    const fs::path far = nested("far.gltf", "1e10", "[0, 0, 0]");
    EXPECT_EQ(error_of(far), far.string() + ":/nodes/1: mesh placed beyond the scene extent limit; expected world "
                                            "coordinates |x| <= 1e15, found 1e+20");
    EXPECT_EQ(error_of(nested("near.gltf", "1e7", "[0, 0, 0]")), "(no error)");
}

// ---- Instanced meshes with many primitives ----------------------------------------------------------

TEST(HostilePrimitives, An65537thPrimitiveKeepsItsMaterialWhenInstanced) {
    // make_prims_instanced.py: triangle_primitive was uint16_t, so primitive 65536 took the
    // material of primitive 0 in every instance.
    const int n = 65536;
    const fs::path dir = test::scratch_dir("hostile_prims");
    write_triangle_bin(dir / "tri.bin");
    std::string prims;
    for (int i = 0; i < n; ++i) prims += R"({"attributes": {"POSITION": 0}, "indices": 1, "material": 0},)";
    prims += R"({"attributes": {"POSITION": 0}, "indices": 1, "material": 1})";
    std::ofstream(dir / "prims.gltf") << R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
      "nodes": [{"mesh": 0}, {"mesh": 0, "translation": [0, 0, -100]}],
      "materials": [{"name": "red"}, {"name": "green"}],
      "meshes": [{"primitives": [)" << prims << R"(]}],
      "buffers": [{"byteLength": 44, "uri": "tri.bin"}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]})";
    LoadOptions opt;
    opt.warn = [](const std::string&) {};
    const Scene s = load_gltf(dir / "prims.gltf", opt);
    ASSERT_EQ(s.instances.size(), 2u);
    for (uint32_t i = 0; i < 2; ++i) {
        ASSERT_FALSE(s.instances[i].primitive_material.empty());
        const size_t last = s.meshes[s.instances[i].mesh].triangle_count() - 1;
        EXPECT_EQ(s.materials[s.material_of(i, uint32_t(last))].name, "green");
        EXPECT_EQ(s.materials[s.material_of(i, 0)].name, "red");
    }
}

}  // namespace
}  // namespace orbitrace
