#include "imageio/exr.h"

#include "core/error.h"
#include "imageio/test_util.h"
#include "imageio/texture_image.h"

#include <ImfChannelList.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfMatrixAttribute.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>
#include <fcntl.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <fstream>
#include <cstdlib>
#include <random>

namespace orbitrace {
namespace {

using test::ScratchDir;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

std::vector<float> random_pixels(size_t count, uint32_t seed, float lo = -2.0f, float hi = 100.0f) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> dist(lo, hi);
    std::vector<float> v(count);
    for (float& x : v) x = dist(rng);
    return v;
}

// A 7x5 frame (odd sizes catch stride mistakes) with RGBA, albedo RGB and depth Z.
ExrImage make_frame(float lo = -2.0f, float hi = 100.0f) {
    ExrImage image;
    image.width = 7;
    image.height = 5;
    const size_t n = 7 * 5;
    image.layers.push_back({"", {"R", "G", "B", "A"}, random_pixels(n * 4, 1, lo, hi)});
    image.layers.push_back({"albedo", {"R", "G", "B"}, random_pixels(n * 3, 2, lo, hi)});
    image.layers.push_back({"depth", {"Z"}, random_pixels(n, 3, lo, hi)});
    return image;
}

TEST(Exr, Float32RoundTripIsExactWithLayersInOrder) {
    ScratchDir dir;
    const ExrImage frame = make_frame();
    write_exr(dir / "f.exr", frame, ExrPixelType::float32, ExrCompression::zip);
    const ExrImage back = read_exr(dir / "f.exr");
    EXPECT_EQ(back.width, 7);
    EXPECT_EQ(back.height, 5);
    ASSERT_EQ(back.layers.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
        EXPECT_EQ(back.layers[i].name, frame.layers[i].name);
        EXPECT_EQ(back.layers[i].channels, frame.layers[i].channels);
        EXPECT_EQ(back.layers[i].pixels, frame.layers[i].pixels) << "layer " << frame.layers[i].name;
    }
    EXPECT_TRUE(back.attributes.empty());
    EXPECT_THAT(test::list_dir(dir.path()), ElementsAre("f.exr"));  // no temp file left
}

// A header that claims more pixels than the reader is allowed is refused before any pixel buffer
// is allocated (issue 21: --resume reads whatever file is at a frame's output path).
TEST(Exr, HeadersClaimingMoreThanTheLimitAreRefusedBeforeReading) {
    ScratchDir dir;
    const ExrImage frame = make_frame();  // 7 x 5, several layers
    write_exr(dir / "f.exr", frame, ExrPixelType::half, ExrCompression::zip);
    size_t values = 0;
    for (const ExrLayer& l : frame.layers) values += l.pixels.size();
    EXPECT_NO_THROW(read_exr(dir / "f.exr", int64_t(values)));
    try {
        read_exr(dir / "f.exr", int64_t(values) - 1);
        FAIL() << "read beyond the limit";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("image too large to read"), std::string::npos) << e.what();
    }
}

// A header whose sizes the file cannot hold is refused before OpenEXR allocates what it claims:
// an 8 KB file whose string attribute said 1 GB took OpenEXR 11 s and a 1 GB zero-filled string to
// reject (found by fuzz_exr), and a data window too tall for the file's offset table is the same
// trick with the table. The message names the attribute and the sizes.
TEST(Exr, HeaderSizesTheFileCannotHoldAreRefusedBeforeOpenExrAllocates) {
    ScratchDir dir;
    ExrImage frame = make_frame();
    frame.attributes.emplace_back("note", std::string("a string attribute"));
    write_exr(dir / "f.exr", frame, ExrPixelType::half, ExrCompression::zip);
    std::string bytes;
    {
        std::ifstream in(dir / "f.exr", std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    // The file with 4 bytes at `offset` after attribute's "name\0type\0" replaced by `value`:
    // offset 0 is its size field, 4 + k the k-th byte of its value.
    auto patched = [&](const std::string& attribute, size_t offset, uint32_t value) {
        std::string b = bytes;
        const size_t at = b.find(attribute);
        EXPECT_NE(at, std::string::npos) << attribute;
        for (size_t i = 0; i < 4; ++i) b[at + attribute.size() + offset + i] = char((value >> (8 * i)) & 0xff);
        const std::filesystem::path file = dir / "patched.exr";
        std::ofstream(file, std::ios::binary) << b;
        return file;
    };
    const std::string note("note\0string\0", 12);
    const std::string window("dataWindow\0box2i\0", 17);
    try {
        read_exr(patched(note, 0, 1u << 30));
        FAIL() << "a 1 GB string attribute in a small file was read";
    } catch (const InputError& e) {
        EXPECT_THAT(e.what(), HasSubstr("attribute 'note' claims 1073741824 bytes, the file has "));
    }
    {  // the same bytes as a texture in memory (a glTF's), which OpenImageIO would decode
        std::ifstream in(patched(note, 0, 1u << 30), std::ios::binary);
        const std::string b((std::istreambuf_iterator<char>(in)), {});
        const std::span<const uint8_t> span(reinterpret_cast<const uint8_t*>(b.data()), b.size());
        EXPECT_THROW(check_exr_headers(span, "tex.exr"), InputError);
        try {
            read_texture_memory(span, "tex.exr");
            FAIL() << "the texture was decoded";
        } catch (const InputError& e) {
            EXPECT_THAT(e.what(), HasSubstr("tex.exr: cannot read OpenEXR file: attribute 'note' claims 1073741824 bytes"));
        }
        const std::span<const uint8_t> good(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
        EXPECT_NO_THROW(check_exr_headers(good, "good.exr"));
    }
    try {
        read_exr(patched(window, 4 + 12, 65535));  // yMax: 65536 rows, 4096 ZIP chunks of 16 rows
        FAIL() << "a data window with more chunks than the file can index was read";
    } catch (const InputError& e) {
        EXPECT_THAT(e.what(), HasSubstr("its headers claim 4096 chunks, more than the file's"));
    }
    try {
        read_exr(patched(note, 0, uint32_t(-5)));
        FAIL();
    } catch (const InputError& e) {
        EXPECT_THAT(e.what(), HasSubstr("attribute 'note' claims -5 bytes"));
    }
    EXPECT_EQ(read_exr(patched(note, 0, 18)).width, 7);  // the true size: the walk reads a good file
}

TEST(Exr, HalfRoundTripIsWithinHalfPrecision) {
    ScratchDir dir;
    const ExrImage frame = make_frame(1e-3f, 6e4f);  // normal half range
    write_exr(dir / "h.exr", frame, ExrPixelType::half, ExrCompression::none);
    const ExrImage back = read_exr(dir / "h.exr");
    ASSERT_EQ(back.layers.size(), 3u);
    for (size_t l = 0; l < 3; ++l)
        for (size_t i = 0; i < frame.layers[l].pixels.size(); ++i) {
            const float a = frame.layers[l].pixels[i], b = back.layers[l].pixels[i];
            // 10 stored mantissa bits: round to nearest is within half an ulp, 2^-11 relative.
            ASSERT_LE(std::abs(a - b), std::abs(a) * 0x1p-11f) << "layer " << l << " value " << i;
        }
    Imf::InputFile in((dir / "h.exr").c_str());
    EXPECT_EQ(in.header().channels().findChannel("albedo.G")->type, Imf::HALF);
}

TEST(Exr, OiioSeesLayeredChannelNames) {
    ScratchDir dir;
    const ExrImage frame = make_frame();
    write_exr(dir / "f.exr", frame, ExrPixelType::float32, ExrCompression::piz);
    auto in = OIIO::ImageInput::open((dir / "f.exr").string());
    ASSERT_TRUE(in) << OIIO::geterror();
    const auto& names = in->spec().channelnames;
    EXPECT_THAT(names, ::testing::UnorderedElementsAre("R", "G", "B", "A", "albedo.R", "albedo.G",
                                                       "albedo.B", "depth.Z"));
    // Read albedo.G through OIIO and compare with what we wrote.
    const int c = int(std::find(names.begin(), names.end(), "albedo.G") - names.begin());
    std::vector<float> g(7 * 5);
    ASSERT_TRUE(in->read_image(0, 0, c, c + 1, OIIO::TypeDesc::FLOAT, g.data()));
    for (size_t i = 0; i < g.size(); ++i) EXPECT_EQ(g[i], frame.layers[1].pixels[i * 3 + 1]);
}

TEST(Exr, AttributesRoundTrip) {
    ScratchDir dir;
    ExrImage frame = make_frame();
    const glm::mat4 camera_from_world =
        glm::rotate(glm::translate(glm::mat4(1.0f), glm::vec3(1.0f, -2.0f, 3.5f)), 0.7f,
                    glm::normalize(glm::vec3(1.0f, 2.0f, -0.5f)));
    frame.attributes = {{"worldToCamera", camera_from_world},
                        {"orbitrace:spp", 64},
                        {"orbitrace:shutter", 0.5f},
                        {"orbitrace:time_s", 1.0 / 3.0},
                        {"orbitrace:scene", std::string("scenes/cornell.gltf")},
                        {"orbitrace:camera_position", glm::vec3(0.25f, 1.5f, -4.0f)}};
    write_exr(dir / "a.exr", frame, ExrPixelType::half, ExrCompression::zip);
    const ExrImage back = read_exr(dir / "a.exr");
    for (const auto& [name, value] : frame.attributes) {
        SCOPED_TRACE(name);
        const ExrAttributeValue* got = back.find_attribute(name);
        ASSERT_NE(got, nullptr);
        EXPECT_EQ(*got, value);
    }
    EXPECT_EQ(back.attributes.size(), frame.attributes.size());
}

TEST(Exr, Mat4IsStoredAsM44fForImathRowVectors) {
    ScratchDir dir;
    ExrImage frame = make_frame();
    const glm::mat4 camera_from_world =
        glm::rotate(glm::translate(glm::mat4(1.0f), glm::vec3(1.0f, -2.0f, 3.5f)), 0.7f,
                    glm::normalize(glm::vec3(1.0f, 2.0f, -0.5f)));
    frame.attributes = {{"worldToCamera", camera_from_world}};
    write_exr(dir / "m.exr", frame, ExrPixelType::half, ExrCompression::zip);

    Imf::InputFile in((dir / "m.exr").c_str());
    const auto* attr = in.header().findTypedAttribute<Imf::M44fAttribute>("worldToCamera");
    ASSERT_NE(attr, nullptr) << "worldToCamera must be an m44f";
    EXPECT_STREQ(attr->typeName(), "m44f");
    // An Imath user multiplies row vectors on the left and gets what glm gets on the right.
    const glm::vec3 p_world(0.3f, -1.2f, 2.0f);
    const glm::vec3 expected = glm::vec3(camera_from_world * glm::vec4(p_world, 1.0f));
    Imath::V3f p_camera;
    attr->value().multVecMatrix(Imath::V3f(p_world.x, p_world.y, p_world.z), p_camera);
    EXPECT_NEAR(p_camera.x, expected.x, 1e-5f);
    EXPECT_NEAR(p_camera.y, expected.y, 1e-5f);
    EXPECT_NEAR(p_camera.z, expected.z, 1e-5f);
    // The translation sits in the last row, as Imath expects.
    EXPECT_EQ(attr->value()[3][0], camera_from_world[3][0]);
}

TEST(Exr, EveryCompressionIsReadable) {
    ScratchDir dir;
    // A smooth frame: DWAA is lossy on half colour channels, and close on smooth content.
    ExrImage frame;
    frame.width = 64;
    frame.height = 32;
    std::vector<float> rgba;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 64; ++x) rgba.insert(rgba.end(), {x / 64.0f, y / 32.0f, 0.5f, 1.0f});
    frame.layers.push_back({"", {"R", "G", "B", "A"}, rgba});
    for (ExrCompression c : {ExrCompression::none, ExrCompression::zip, ExrCompression::piz,
                             ExrCompression::dwaa}) {
        SCOPED_TRACE(to_string(c));
        const auto file = dir / (std::string("c_") + to_string(c) + ".exr");
        write_exr(file, frame, ExrPixelType::half, c);
        const ExrImage back = read_exr(file);
        ASSERT_EQ(back.layers.size(), 1u);
        double max_error = 0;
        for (size_t i = 0; i < rgba.size(); ++i)
            max_error = std::max(max_error, double(std::abs(back.layers[0].pixels[i] - rgba[i])));
        EXPECT_LT(max_error, c == ExrCompression::dwaa ? 0.02 : 1e-3);  // half: 2^-11 relative
        Imf::InputFile in(file.c_str());
        const Imf::Compression expected[] = {Imf::NO_COMPRESSION, Imf::ZIP_COMPRESSION,
                                             Imf::PIZ_COMPRESSION, Imf::DWAA_COMPRESSION};
        EXPECT_EQ(in.header().compression(), expected[int(c)]);
    }
}

TEST(Exr, ReadingOrdersChannelsRgbaWhateverTheFileOrder) {
    ScratchDir dir;
    // OIIO writes channels in the order we name them; EXR stores them sorted (A, B, G, R).
    auto out = OIIO::ImageOutput::create("exr");
    OIIO::ImageSpec spec(1, 1, 6, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"R", "G", "B", "A", "N.Y", "N.X"};
    const float px[6] = {1, 2, 3, 4, 5, 6};
    ASSERT_TRUE(out->open((dir / "o.exr").string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px));
    ASSERT_TRUE(out->close());
    const ExrImage back = read_exr(dir / "o.exr");
    ASSERT_EQ(back.layers.size(), 2u);
    EXPECT_THAT(back.layers[0].channels, ElementsAre("R", "G", "B", "A"));
    EXPECT_THAT(back.layers[0].pixels, ElementsAre(1, 2, 3, 4));
    EXPECT_EQ(back.layers[1].name, "N");
    EXPECT_THAT(back.layers[1].channels, ElementsAre("X", "Y"));
    EXPECT_THAT(back.layers[1].pixels, ElementsAre(6, 5));
}

TEST(Exr, ParseCompression) {
    EXPECT_EQ(parse_exr_compression("none"), ExrCompression::none);
    EXPECT_EQ(parse_exr_compression("zip"), ExrCompression::zip);
    EXPECT_EQ(parse_exr_compression("piz"), ExrCompression::piz);
    EXPECT_EQ(parse_exr_compression("dwaa"), ExrCompression::dwaa);
    try {
        parse_exr_compression("lzw");
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_STREQ(e.what(),
                     "EXR compression: unknown compression; expected none, zip, piz or dwaa, found 'lzw'");
    }
}

TEST(Exr, ReadErrorsNameTheFile) {
    ScratchDir dir;
    try {
        read_exr(dir / "missing.exr");
        FAIL();
    } catch (const InputError& e) {
        EXPECT_EQ(e.what(), (dir / "missing.exr").string() + ": EXR file does not exist");
    }
    { std::ofstream(dir / "junk.exr") << "not an exr at all"; }
    try {
        read_exr(dir / "junk.exr");
        FAIL();
    } catch (const InputError& e) {
        EXPECT_THAT(e.what(), HasSubstr((dir / "junk.exr").string() + ": cannot read OpenEXR file"));
    }
}

TEST(Exr, MalformedImagesAreRejectedBeforeWriting) {
    ScratchDir dir;
    ExrImage bad = make_frame();
    bad.layers[1].pixels.pop_back();
    EXPECT_THROW(write_exr(dir / "b.exr", bad, ExrPixelType::half, ExrCompression::zip),
                 std::invalid_argument);
    ExrImage reserved = make_frame();
    reserved.attributes = {{"compression", 1}};
    EXPECT_THROW(write_exr(dir / "b.exr", reserved, ExrPixelType::half, ExrCompression::zip),
                 std::invalid_argument);
    ExrImage duplicate = make_frame();
    duplicate.layers.push_back({"albedo", {"R"}, std::vector<float>(35)});
    EXPECT_THROW(write_exr(dir / "b.exr", duplicate, ExrPixelType::half, ExrCompression::zip),
                 std::invalid_argument);
    EXPECT_TRUE(test::list_dir(dir.path()).empty());
}

TEST(ExrAtomic, MissingFolderIsAnInputErrorNamingIt) {
    ScratchDir dir;
    const auto folder = dir / "no/such/folder";
    try {
        write_exr(folder / "f.exr", make_frame(), ExrPixelType::half, ExrCompression::zip);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_EQ(e.what(), folder.string() + ": cannot write output: the folder does not exist");
    }
    EXPECT_TRUE(test::list_dir(dir.path()).empty());
}

TEST(ExrAtomic, ReplacesAnExistingFile) {
    ScratchDir dir;
    { std::ofstream(dir / "f.exr") << "old contents"; }
    write_exr(dir / "f.exr", make_frame(), ExrPixelType::half, ExrCompression::zip);
    EXPECT_EQ(read_exr(dir / "f.exr").width, 7);
    EXPECT_THAT(test::list_dir(dir.path()), ElementsAre("f.exr"));
}

// The failure tests change the uid or the file size limit, so they run in a child process. It is
// a fresh exec of this binary rather than a bare fork: OIIO starts OpenEXR's thread pool, whose
// threads a forked child would wait on forever.
int child_main(const std::string& mode, const std::filesystem::path& dir, int size) {
    if (mode == "unwritable") {
        // Root ignores permission bits: become nobody first.
        if (geteuid() == 0 && setuid(65534) != 0) return 10;
        try {
            write_exr(dir / "f.exr", make_frame(), ExrPixelType::half, ExrCompression::zip);
            return 2;
        } catch (const InputError& e) {
            const std::string expected = dir.string() +
                ": cannot write to the output folder; expected a writable folder, found Permission denied";
            return e.what() == expected ? 0 : 3;
        } catch (...) {
            return 4;
        }
    }
    if (mode == "fsize") {
        ExrImage big;
        big.width = big.height = size;
        big.layers.push_back({"", {"R", "G", "B", "A"}, random_pixels(size_t(size) * size * 4, 9)});
        std::signal(SIGXFSZ, SIG_IGN);  // get EFBIG instead of being killed
        rlimit limit{16 * 1024, 16 * 1024};
        if (setrlimit(RLIMIT_FSIZE, &limit) != 0) return 10;
        try {
            write_exr(dir / "f.exr", big, ExrPixelType::float32, ExrCompression::none);
            return 2;
        } catch (const InputError&) {
            return 4;
        } catch (const std::runtime_error& e) {
            const std::string expected = "writing " + (dir / "f.exr").string() + ": File too large";
            return e.what() == expected ? 0 : 3;
        }
    }
    return 11;
}

TEST(ExrAtomicChild, DISABLED_Entry) {
    const char* mode = std::getenv("ORBITRACE_EXR_CHILD");
    const char* dir = std::getenv("ORBITRACE_EXR_CHILD_DIR");
    const char* size = std::getenv("ORBITRACE_EXR_CHILD_SIZE");
    if (!mode || !dir || !size) GTEST_SKIP() << "only run by run_child()";
    std::fflush(stdout);
    _exit(child_main(mode, dir, std::atoi(size)));
}

// Returns the child's exit code: 0 ok, 2 no throw, 3 wrong message, 4 wrong exception type.
int run_child(const std::string& mode, const std::filesystem::path& dir, int size = 0) {
    std::vector<std::string> env_strings = {"ORBITRACE_EXR_CHILD=" + mode,
                                            "ORBITRACE_EXR_CHILD_DIR=" + dir.string(),
                                            "ORBITRACE_EXR_CHILD_SIZE=" + std::to_string(size)};
    std::vector<char*> envp;
    for (std::string& e : env_strings) envp.push_back(e.data());
    for (char** e = environ; *e; ++e) envp.push_back(*e);
    envp.push_back(nullptr);
    std::string filter = "--gtest_filter=ExrAtomicChild.DISABLED_Entry";
    std::string disabled = "--gtest_also_run_disabled_tests";
    std::string brief = "--gtest_brief=1";
    char* argv[] = {filter.data(), filter.data(), disabled.data(), brief.data(), nullptr};
    pid_t pid = 0;
    if (posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv, envp.data()) != 0) return 20;
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 100 + WTERMSIG(status);
}

TEST(ExrAtomic, UnwritableFolderIsAnInputErrorAndLeavesNothing) {
    ScratchDir dir;
    std::filesystem::permissions(dir.path(), std::filesystem::perms(0555));
    EXPECT_EQ(run_child("unwritable", dir.path()), 0);
    std::filesystem::permissions(dir.path(), std::filesystem::perms::owner_all);
    EXPECT_TRUE(test::list_dir(dir.path()).empty());
}

// A file size limit makes write() fail with EFBIG partway through: the old frame must survive
// byte for byte and no temp file may remain. Two sizes: one fails while OpenEXR writes pixels,
// the other only at the final flush, after OutputFile's destructor has swallowed the error.
TEST(ExrAtomic, WriteFailureLeavesTheExistingFileUntouched) {
    for (int size : {256, 48}) {
        SCOPED_TRACE(size);
        ScratchDir dir;
        { std::ofstream(dir / "f.exr") << "previous frame"; }
        EXPECT_EQ(run_child("fsize", dir.path(), size), 0);
        EXPECT_THAT(test::list_dir(dir.path()), ElementsAre("f.exr"));
        const auto bytes = test::file_bytes(dir / "f.exr");
        EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "previous frame");
    }
}

// A live writer's temporary file holds a flock: no other process (another PID namespace,
// another host on a file system that forwards locks) may take it for an abandoned one. An
// unlocked file is removed when its writer was a dead process of this host, or when it is old.
TEST(TempFiles, OnlyAbandonedOnesAreRemoved) {
    ScratchDir dir;
    const auto frame = dir.path() / "f_0003.exr";
    char host[256] = {};
    ASSERT_EQ(::gethostname(host, sizeof host - 1), 0);
    auto make = [&](const std::string& tail, double age_s) {
        const auto p = dir.path() / (".f_0003.exr.tmp-" + tail);
        std::ofstream(p) << "half a frame";
        const auto t = std::filesystem::file_time_type::clock::now() - std::chrono::seconds(long(age_s));
        std::filesystem::last_write_time(p, t);
        return p;
    };
    const auto locked_old = make("otherhost-12-0", 3600);
    const int fd = ::open(locked_old.c_str(), O_RDONLY);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);  // a live writer elsewhere
    const auto other_recent = make("other-host.example-77-1", 5);   // unlocked, but may be live
    const auto other_old = make("other-host.example-77-2", 3600);    // unlocked and old
    const auto dead_local = make(std::string(host) + "-999999999-0", 5);  // this host, no such pid
    const auto legacy_dead = make("999999998-4", 5);                 // orbitrace 0.1's name
    const auto live_local = make(std::string(host) + "-" + std::to_string(::getpid()) + "-0", 5);
    const auto unrelated = make("x", 3600);
    std::filesystem::rename(unrelated, dir.path() / ".g_0003.exr.tmp-x");  // another frame's

    std::vector<std::filesystem::path> removed = remove_abandoned_temp_files(frame);
    std::sort(removed.begin(), removed.end());
    std::vector<std::filesystem::path> expected{other_old, dead_local, legacy_dead};
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(removed, expected);
    for (const auto& kept : {locked_old, other_recent, live_local, dir.path() / ".g_0003.exr.tmp-x"})
        EXPECT_TRUE(std::filesystem::exists(kept)) << kept;
    ::close(fd);  // the writer is gone: its old file goes next time
    EXPECT_EQ(remove_abandoned_temp_files(frame), std::vector<std::filesystem::path>{locked_old});
}

}  // namespace
}  // namespace orbitrace