// Morph targets at the mesh's default `weights`, or a node's `weights` instead (glTF 3.7.2.2).
#include "core/error.h"
#include "scene/gltf_loader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace orbitrace {
namespace {

const std::string kModels = ORBITRACE_TEST_MODELS_DIR;

std::string read_text(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// SimpleMorph's JSON with `from` replaced by `to`, loaded from memory beside its buffers.
Scene load_simple_morph(const std::string& from = "", const std::string& to = "") {
    std::string json = read_text(kModels + "/SimpleMorph/SimpleMorph.gltf");
    if (!from.empty()) {
        const size_t at = json.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        json.replace(at, from.size(), to);
    }
    LoadOptions quiet;
    quiet.warn = [](const std::string&) {};
    const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(json.data()), json.size());
    return load_gltf_memory(bytes, kModels + "/SimpleMorph", "SimpleMorph.gltf", quiet);
}

bool has_vertex(const Scene& s, vec3 p) {
    for (const Mesh& m : s.meshes)
        for (const vec3& q : m.positions)
            if (glm::distance(p, q) < 1e-6f) return true;
    return false;
}

// SimpleMorph: a triangle whose apex (0.5, 0.5) moves by (-1, 1) and (1, 1) in its two targets;
// the default weights 0.5, 0.5 put it at (0.5, 1.5).
TEST(Morph, SimpleMorphAtItsDefaultWeights) {
    const Scene s = load_simple_morph();
    EXPECT_TRUE(has_vertex(s, vec3(0.5f, 1.5f, 0.0f)));
    EXPECT_FALSE(has_vertex(s, vec3(0.5f, 0.5f, 0.0f)));  // the base shape
    EXPECT_NEAR(s.bounds.hi.y, 1.5f, 1e-6f);
}

TEST(Morph, NodeWeightsOverrideTheMeshsWeights) {
    const Scene s = load_simple_morph(R"("mesh":0)", R"("mesh":0, "weights": [1, 0])");
    EXPECT_TRUE(has_vertex(s, vec3(-0.5f, 1.5f, 0.0f)));
    EXPECT_NEAR(s.bounds.lo.x, -0.5f, 1e-6f);
}

TEST(Morph, WrongWeightCountIsNamed) {
    try {
        load_simple_morph(R"("mesh":0)", R"("mesh":0, "weights": [1])");
        FAIL() << "loaded one weight for two targets";
    } catch (const InputError& e) {
        EXPECT_STREQ(e.what(), "SimpleMorph.gltf:/nodes/0/weights: one weight per morph target expected; expected 2 weights, found 1");
    }
}

// MorphPrimitivesTest: weight 0.5 on targets that lift parts of a flat plane 0.2 up; plain and
// Draco-compressed give the same shape.
TEST(Morph, MorphPrimitivesTestIsLiftedInBothEncodings) {
    LoadOptions quiet;
    quiet.warn = [](const std::string&) {};
    for (const char* variant : {"glTF", "glTF-Draco"}) {
        SCOPED_TRACE(variant);
        const Scene s = load_gltf(kModels + "/MorphPrimitivesTest/" + variant + "/MorphPrimitivesTest.gltf", quiet);
        EXPECT_NEAR(s.bounds.hi.y, 0.1f, 1e-3f);
        EXPECT_NEAR(s.bounds.lo.y, 0.0f, 1e-3f);
    }
}

}  // namespace
}  // namespace orbitrace
