// The sequence API in-process: prepare_sequence's checks (errors name the flag that sets the
// field), the camera sources, and render_sequence's handling of what is already on disk.
#include "sequence/sequence.h"

#include "core/error.h"
#include "imageio/exr.h"
#include "scratch.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>

namespace orbitrace {
namespace {

namespace fs = std::filesystem;

std::string source(const std::string& rel) { return std::string(ORBITRACE_SOURCE_DIR) + "/" + rel; }

SequenceSpec small_spec(const fs::path& out_dir) {
    SequenceSpec s;
    s.scene = source("scenes/blog_scene.gltf");
    s.camera = PathFileCamera{source("camera_paths/blog_orbit_y.json")};
    s.frames = "0-2";
    s.width = 16;
    s.height = 12;
    s.spp = 2;
    s.output = (out_dir / "frame_####.exr").string();
    return s;
}

const WarningSink kQuiet = [](const std::string&) {};

// The InputError's message, or "" if `f` did not throw one.
template <class F>
std::string input_error_of(F&& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

TEST(PrepareSequence, ErrorsNameTheFlagThatSetsTheField) {
    const fs::path dir = test::scratch_dir("seq_errors");
    struct Case {
        const char* flag;
        void (*edit)(SequenceSpec&);
    };
    const Case cases[] = {
        {"--spp", [](SequenceSpec& s) { s.spp = 0; }},
        {"--width", [](SequenceSpec& s) { s.width = -3; }},
        {"--threads", [](SequenceSpec& s) { s.threads = 5000; }},
        {"--shutter", [](SequenceSpec& s) { s.shutter = 2.0; }},
        {"--yfov-deg", [](SequenceSpec& s) { s.yfov_deg = 190.0; }},
        {"--aov", [](SequenceSpec& s) { s.aovs = {"albedo", "motion"}; }},
        {"--env-strength", [](SequenceSpec& s) { s.environment.strength = -1.0; }},
        {"--out", [](SequenceSpec& s) { s.output += ".png"; }},
        {"--frames", [](SequenceSpec& s) { s.frames = "5-2"; }},
        {"--orbit-elevation", [](SequenceSpec& s) { s.camera = OrbitCamera{"y", 95.0, 24.0}; }},
        {"--orbit", [](SequenceSpec& s) { s.camera = OrbitCamera{"w:3", 20.0, 24.0}; }},
        {"--orbit", [](SequenceSpec& s) { s.camera = OrbitCamera{"y:1e-300", 20.0, 24.0}; }},  // 3.6e302 frames
        {"--camera-rotation", [](SequenceSpec& s) { s.camera = FixedCamera{dvec3(0, 0, 3), dquat(2.0, 0.0, 0.0, 0.0)}; }},
        {"--fps", [](SequenceSpec& s) { s.camera = GltfAnimationCamera{"", 0.0}; }},
    };
    for (const Case& c : cases) {
        SequenceSpec s = small_spec(dir / "out");
        c.edit(s);
        const std::string message = input_error_of([&] { prepare_sequence(s, kQuiet); });
        EXPECT_NE(message.find(c.flag), std::string::npos) << c.flag << ": '" << message << "'";
    }
    // Nothing was created for the failed jobs: the output folder appears only once every check passed.
    EXPECT_FALSE(fs::exists(dir / "out"));
    prepare_sequence(small_spec(dir / "out"), kQuiet);
    EXPECT_TRUE(fs::is_directory(dir / "out"));
}

TEST(PrepareSequence, CameraSources) {
    const fs::path dir = test::scratch_dir("seq_sources");
    SequenceSpec s = small_spec(dir);
    SequenceJob job = prepare_sequence(s, kQuiet);
    ASSERT_TRUE(job.path);
    EXPECT_EQ(job.frames, (std::vector<int>{0, 1, 2}));
    EXPECT_EQ(job.fingerprint.camera.rfind("path ", 0), 0u) << job.fingerprint.camera;

    s.frames.clear();
    s.camera = OrbitCamera{"y:90", 20.0, 24.0};
    job = prepare_sequence(s, kQuiet);
    ASSERT_TRUE(job.path);
    EXPECT_EQ(job.path->frame_count(), 4);  // 360 / 90
    EXPECT_EQ(job.fingerprint.camera, "orbit y:90 elevation=20");

    s.camera = FixedCamera{dvec3(0.0, 1.0, 6.0), std::nullopt};  // looks at the bounds' centre
    s.output = (dir / "one.exr").string();
    job = prepare_sequence(s, kQuiet);
    EXPECT_FALSE(job.path);
    EXPECT_EQ(job.frames, (std::vector<int>{0}));
    const dvec3 forward = job.fixed_pose.orientation * dvec3(0.0, 0.0, -1.0);
    const dvec3 to_centre = glm::normalize(dvec3(job.scene->bounds.centre()) - job.fixed_pose.position);
    EXPECT_GT(glm::dot(forward, to_centre), 0.9999);

    s.camera = FramingCamera{};
    job = prepare_sequence(s, kQuiet);
    EXPECT_EQ(job.fingerprint.camera, "framing");
    s.camera = SceneFileCamera{};
    job = prepare_sequence(s, kQuiet);
    EXPECT_EQ(job.fingerprint.camera, "gltf camera 0");  // blog_scene.gltf has a camera
}

TEST(PrepareSequence, EnvironmentSources) {
    EXPECT_EQ(std::get<vec3>(parse_environment_source("0.5")), vec3(0.5f));
    EXPECT_EQ(std::get<vec3>(parse_environment_source("1,2,3")), vec3(1.0f, 2.0f, 3.0f));
    EXPECT_TRUE(std::holds_alternative<StudioEnvironment>(parse_environment_source("studio")));
    EXPECT_EQ(std::get<fs::path>(parse_environment_source("sky.hdr")), fs::path("sky.hdr"));
    EXPECT_NE(input_error_of([] { parse_environment_source("1,2", "golden.json: /cases/0/env"); }).find("golden.json: /cases/0/env"),
              std::string::npos);
    EXPECT_NE(input_error_of([] { parse_environment_source("-1"); }).find("--env"), std::string::npos);
}

TEST(RenderSequence, WritesResumesRefusesAndOverwrites) {
    const fs::path dir = test::scratch_dir("seq_render");
    const SequenceJob job = prepare_sequence(small_spec(dir), kQuiet);
    int written = 0;
    SequenceCallbacks cb;
    cb.warning = kQuiet;
    cb.frame_written = [&](int, const fs::path& file, const RenderStats&) {
        ++written;
        EXPECT_TRUE(fs::exists(file));
    };
    SequenceResult r = render_sequence(job, ExistingFrames::refuse, nullptr, cb);
    EXPECT_EQ(r.rendered, 3);
    EXPECT_EQ(written, 3);
    EXPECT_EQ(r.last_written, 2);
    for (int f : job.frames) EXPECT_EQ(inspect_output(job, f), OutputState::complete);

    // Refused before any work: the frames are there.
    EXPECT_NE(input_error_of([&] { render_sequence(job, ExistingFrames::refuse, nullptr, cb); }).find("frame already exists"),
              std::string::npos);
    // Resume keeps them; a stale frame (another seed) is re-rendered, or refused when strict.
    r = render_sequence(job, ExistingFrames::resume, nullptr, cb);
    EXPECT_EQ(r.rendered, 0);
    EXPECT_EQ(r.skipped, 3);
    SequenceSpec other = small_spec(dir);
    other.seed = 7;
    const SequenceJob job7 = prepare_sequence(other, kQuiet);
    EXPECT_EQ(inspect_output(job7, 1), OutputState::stale);
    EXPECT_NE(input_error_of([&] { render_sequence(job7, ExistingFrames::resume_strict, nullptr, cb); }).find("seed 0 -> 7"),
              std::string::npos);
    r = render_sequence(job7, ExistingFrames::resume, nullptr, cb);
    EXPECT_EQ(r.rendered, 3);
    r = render_sequence(job7, ExistingFrames::overwrite, nullptr, cb);
    EXPECT_EQ(r.rendered, 3);
    EXPECT_EQ(r.skipped, 0);
}

// A frame an older build made for the same inputs: its header has the fingerprint of those days
// (no orbitrace:imageRevision, the digest without it). Resume re-renders it and says why, since
// the same settings now give other pixels; a frame of this build resumes.
TEST(RenderSequence, FramesOfAnOlderImageRevisionAreStale) {
    const fs::path dir = test::scratch_dir("seq_revision");
    SequenceSpec spec = small_spec(dir);
    spec.frames = "0";
    const SequenceJob job = prepare_sequence(spec, kQuiet);
    SequenceCallbacks cb;
    cb.warning = kQuiet;
    render_sequence(job, ExistingFrames::refuse, nullptr, cb);
    const fs::path file = job.output_for(0);
    ExrImage img = read_exr(file);
    ASSERT_NE(img.find_attribute("orbitrace:imageRevision"), nullptr);
    EXPECT_EQ(std::get<std::string>(*img.find_attribute("orbitrace:imageRevision")), std::to_string(kImageRevision));
    std::string why;
    EXPECT_EQ(inspect_output(job, 0, &why), OutputState::complete) << why;

    Fingerprint legacy = job.fingerprint;
    legacy.image_revision = 1;
    std::erase_if(img.attributes, [](const auto& a) { return a.first == "orbitrace:imageRevision"; });
    for (auto& [key, value] : img.attributes)
        if (key == "orbitrace:fingerprint") value = legacy.digest();
    ExrImage tampered = img;  // the revision claimed without the digest that goes with it
    write_exr(file, img, ExrPixelType::half, ExrCompression::zip);
    EXPECT_EQ(inspect_output(job, 0, &why), OutputState::stale);
    EXPECT_NE(why.find("image revision 1 -> " + std::to_string(kImageRevision)), std::string::npos) << why;
    EXPECT_NE(input_error_of([&] { render_sequence(job, ExistingFrames::resume_strict, nullptr, cb); }).find("image revision 1"),
              std::string::npos);

    tampered.attributes.emplace_back("orbitrace:imageRevision", std::to_string(kImageRevision));
    write_exr(file, tampered, ExrPixelType::half, ExrCompression::zip);
    EXPECT_EQ(inspect_output(job, 0, &why), OutputState::stale);
    EXPECT_NE(why.find("no valid fingerprint"), std::string::npos) << why;

    const SequenceResult r = render_sequence(job, ExistingFrames::resume, nullptr, cb);
    EXPECT_EQ(r.rendered, 1);
    EXPECT_EQ(inspect_output(job, 0, &why), OutputState::complete) << why;
}

// Revision 3 changed the albedo AOV, the denoiser's features and denoised beauties only: a
// beauty-only frame of revision 2 has this build's pixels and resumes; one with an albedo layer
// (or halves) is re-rendered, and says why. Revision 1 -> 2 changed every beauty (above).
TEST(RenderSequence, AnOlderRevisionsFrameResumesWhereNoChangeSinceTouchedIt) {
    const fs::path dir = test::scratch_dir("seq_revision_kept");
    SequenceCallbacks cb;
    cb.warning = kQuiet;
    auto as_revision = [](const SequenceJob& job, int revision) {
        const fs::path file = job.output_for(0);
        ExrImage img = read_exr(file);
        Fingerprint older = job.fingerprint;
        older.image_revision = revision;
        for (auto& [key, value] : img.attributes) {
            if (key == "orbitrace:fingerprint") value = older.digest();
            if (key == "orbitrace:imageRevision") value = std::to_string(revision);
        }
        write_exr(file, img, ExrPixelType::half, ExrCompression::zip);
    };
    for (const bool albedo : {false, true}) {
        SequenceSpec spec = small_spec(dir / (albedo ? "albedo" : "beauty"));
        spec.frames = "0";
        if (albedo) spec.aovs = {"albedo"};
        const SequenceJob job = prepare_sequence(spec, kQuiet);
        render_sequence(job, ExistingFrames::refuse, nullptr, cb);
        as_revision(job, 2);
        std::string why;
        const OutputState state = inspect_output(job, 0, &why);
        if (albedo) {
            EXPECT_EQ(state, OutputState::stale);
            EXPECT_NE(why.find("image revision 2 -> " + std::to_string(kImageRevision)), std::string::npos) << why;
            EXPECT_EQ(render_sequence(job, ExistingFrames::resume, nullptr, cb).rendered, 1);
        } else {
            EXPECT_EQ(state, OutputState::complete) << why;
            const SequenceResult r = render_sequence(job, ExistingFrames::resume, nullptr, cb);
            EXPECT_EQ(r.rendered, 0);
            EXPECT_EQ(r.skipped, 1);
            as_revision(job, 1);  // the light tree's step changed every beauty
            EXPECT_EQ(inspect_output(job, 0, &why), OutputState::stale);
        }
    }
    EXPECT_TRUE(revision_changes_frames(2, "width=16;aovs="));
    EXPECT_FALSE(revision_changes_frames(3, "width=16;aovs=depth,normal"));
    EXPECT_TRUE(revision_changes_frames(3, "width=16;aovs=albedo,normal"));
    EXPECT_TRUE(revision_changes_frames(3, "width=16;aovs=halves"));
    EXPECT_TRUE(revision_changes_frames(3, "width=16;aovs=;denoise=nfor8"));
    EXPECT_TRUE(revision_changes_frames(4, "width=16;aovs="));  // a revision this build does not know
}

TEST(RenderSequence, CancelledBeforeTheFirstFrameWritesNothing) {
    const fs::path dir = test::scratch_dir("seq_cancel");
    const SequenceJob job = prepare_sequence(small_spec(dir), kQuiet);
    const std::atomic<bool> cancel{true};
    const SequenceResult r = render_sequence(job, ExistingFrames::refuse, &cancel, {});
    EXPECT_TRUE(r.cancelled);
    EXPECT_EQ(r.rendered, 0);
    EXPECT_TRUE(fs::is_empty(dir));
}

TEST(RenderSequence, InMemoryFrameEqualsTheWrittenOne) {
    const fs::path dir = test::scratch_dir("seq_memory");
    SequenceSpec s = small_spec(dir);
    s.frames = "1";
    s.pixel_type = ExrPixelType::float32;
    const SequenceJob job = prepare_sequence(s, kQuiet);
    render_sequence(job);
    const ExrImage written = read_exr(job.output_for(1));
    const Renderer renderer(*job.scene, job.environment);
    const ExrImage memory = render_frame_image(job, renderer, 1);
    ASSERT_EQ(written.width, memory.width);
    const ExrLayer* a = written.find_layer("");
    const ExrLayer* b = memory.find_layer("");
    ASSERT_TRUE(a && b);
    ASSERT_EQ(a->pixels.size(), b->pixels.size());
    for (size_t i = 0; i < a->pixels.size(); ++i) ASSERT_EQ(a->pixels[i], b->pixels[i]) << i;
    EXPECT_FALSE(memory.find_attribute("capDate"));  // timeless
}

// --path gltf on an orthographic camera's node keeps the camera's projection: the animation's
// first frame (the camera at its rest pose) is pixel for pixel the still render of that camera,
// and the view rectangle's aspect (xmag / ymag = 2) sets the height. It rendered in perspective.
TEST(PrepareSequence, GltfAnimationOfAnOrthographicCameraStaysOrthographic) {
    const fs::path dir = test::scratch_dir("seq_ortho_path");
    // A triangle (0,0,0) (1,0,0) (0,1,0); the camera at z = 10, xmag 1, ymag 0.5, moving 2 m along
    // +X in 1 s (buffer 1: times 0, 1; translations (0,0,10), (2,0,10)).
    const std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
      "nodes": [{"mesh": 0, "translation": [-0.5, -0.25, 0]}, {"camera": 0, "translation": [0, 0, 10], "name": "cam"}],
      "cameras": [{"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 0.5, "znear": 0.01, "zfar": 100}}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
      "animations": [{"channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}}],
                      "samplers": [{"input": 2, "output": 3}]}],
      "buffers": [{"byteLength": 44, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA="},
                  {"byteLength": 32, "uri": "data:application/octet-stream;base64,AAAAAAAAgD8AAAAAAAAAAAAAIEEAAABAAAAAAAAAIEE="}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6},
                      {"buffer": 1, "byteOffset": 0, "byteLength": 8}, {"buffer": 1, "byteOffset": 8, "byteLength": 24}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"},
                    {"bufferView": 2, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]},
                    {"bufferView": 3, "componentType": 5126, "count": 2, "type": "VEC3"}]})";
    const fs::path scene = dir / "ortho_anim.gltf";
    std::ofstream(scene) << json;
    SequenceSpec s;
    s.scene = scene;
    s.width = 32;
    s.spp = 4;
    s.pixel_type = ExrPixelType::float32;
    s.environment.source = vec3(1.0f);
    s.output = (dir / "still.exr").string();
    s.camera = SceneFileCamera{};
    const SequenceJob still = prepare_sequence(s, kQuiet);
    ASSERT_TRUE(still.projection.orthographic());

    s.camera = GltfAnimationCamera{"", 24.0};
    s.output = (dir / "anim_####.exr").string();
    const SequenceJob anim = prepare_sequence(s, kQuiet);
    ASSERT_TRUE(anim.path);
    EXPECT_EQ(anim.path->frame_count(), 25);
    EXPECT_TRUE(anim.projection.orthographic());
    EXPECT_EQ(anim.projection.ortho_ymag, 0.5);
    EXPECT_EQ(anim.projection.height, 16);  // 32 / (xmag / ymag)
    EXPECT_NE(anim.fingerprint.settings.find("orthoYmag=0.5"), std::string::npos) << anim.fingerprint.settings;

    const Renderer renderer(*still.scene, still.environment);
    const ExrImage a = render_frame_image(still, renderer, 0);
    const ExrImage b = render_frame_image(anim, renderer, 0);
    ASSERT_EQ(a.width, b.width);
    ASSERT_EQ(a.height, b.height);
    const ExrLayer* la = a.find_layer("");
    const ExrLayer* lb = b.find_layer("");
    ASSERT_TRUE(la && lb);
    ASSERT_EQ(la->pixels.size(), lb->pixels.size());
    for (size_t i = 0; i < la->pixels.size(); ++i) ASSERT_EQ(la->pixels[i], lb->pixels[i]) << i;
    // A node without a camera (here the mesh's) keeps rendering in perspective.
    s.camera = GltfAnimationCamera{"0", 24.0};
    EXPECT_FALSE(prepare_sequence(s, kQuiet).projection.orthographic());
}

}  // namespace
}  // namespace orbitrace
