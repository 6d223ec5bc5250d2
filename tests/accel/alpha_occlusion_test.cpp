// occluded_opaque: shadow rays in scenes with alpha surfaces, where one occlusion query that
// only opaque surfaces stop says whether the segment is blocked and, if not, whether it crosses
// any MASK or BLEND surface (integrator/path_tracer.cpp then walks those).
#include "accel/accelerator.h"

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <array>
#include <span>
#include <vector>

namespace orbitrace {
namespace {

// Three quads facing +Z, one mesh with a material per triangle pair: opaque at z = 0 over
// x in [-1, 1], MASK at z = 1 over x in [-1, 1], BLEND at z = 2 over x in [0, 2]; y in [-1, 1].
Mesh three_quads() {
    Mesh m;
    auto quad = [&](float x0, float x1, float z, uint32_t material) {
        const uint32_t b = uint32_t(m.positions.size());
        m.positions.insert(m.positions.end(), {{x0, -1, z}, {x1, -1, z}, {x1, 1, z}, {x0, 1, z}});
        m.indices.insert(m.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
        m.triangle_material.insert(m.triangle_material.end(), {material, material});
        m.triangle_primitive.insert(m.triangle_primitive.end(), {0, 0});
    };
    quad(-1, 1, 0, 0);
    quad(-1, 1, 1, 1);
    quad(0, 2, 2, 2);
    m.normals.assign(m.positions.size(), vec3(0, 0, 1));
    return m;
}

// The quads baked (placed once) or as two instances, the second 10 m along +Y; plus an opaque
// mesh without alpha (no filter on it) far away, so the scene has both kinds of geometry.
Scene alpha_scene(bool instanced) {
    Scene s;
    s.materials.resize(3);
    s.materials[1].alpha_mode = AlphaMode::mask;
    s.materials[2].alpha_mode = AlphaMode::blend;
    s.meshes.push_back(three_quads());
    Mesh far;
    far.positions = {{-1, -1, -50}, {1, -1, -50}, {0, 1, -50}};
    far.normals.assign(3, vec3(0, 0, 1));
    far.indices = {0, 1, 2};
    far.triangle_material = {0};
    far.triangle_primitive = {0};
    s.meshes.push_back(far);
    if (instanced) {
        for (int k = 0; k < 2; ++k) {
            Instance inst;
            inst.mesh = 0;
            inst.identity = false;
            inst.world_from_object = glm::translate(mat4(1.0f), vec3(0.0f, 10.0f * float(k), 0.0f));
            s.instances.push_back(inst);
        }
    } else {
        s.instances.push_back(Instance{0});
    }
    s.instances.push_back(Instance{1});
    for (const Instance& inst : s.instances)
        for (const vec3& p : s.meshes[inst.mesh].positions) s.bounds.extend(vec3(inst.world_from_object * vec4(p, 1.0f)));
    return s;
}

struct Case {
    Ray ray;
    bool blocked, crosses;  // expected
};

// Rays down -Z from z = 5 at (x, y), reaching z = 5 - tmax.
std::vector<Case> cases(float y) {
    auto down = [&](float x, float tmax) { return Ray{vec3(x, y, 5.0f), vec3(0, 0, -1), tmax}; };
    const float inf = std::numeric_limits<float>::infinity();
    return {
        {down(0.5f, inf), true, true},      // BLEND, MASK, then opaque
        {down(0.5f, 4.5f), false, true},    // BLEND and MASK, stops above the opaque quad
        {down(-0.5f, 4.5f), false, true},   // MASK only
        {down(1.5f, inf), false, true},     // BLEND only, then nothing
        {down(-0.5f, 3.5f), false, false},  // stops above the MASK quad: nothing
        {down(-0.5f, 2.5f), false, false},
        {down(5.0f, inf), false, false},    // misses everything
    };
}

void expect_cases(const Scene& s, float y) {
    const auto embree = make_embree_accelerator(s);
    const std::vector<Case> cs = cases(y);
    std::vector<Ray> rays;
    for (const Case& c : cs) rays.push_back(c.ray);
    std::array<bool, 16> blocked{}, crosses{};
    embree->occluded_opaque_many(rays, std::span(blocked.data(), rays.size()), std::span(crosses.data(), rays.size()));
    for (size_t i = 0; i < cs.size(); ++i) {
        bool single_crosses = !cs[i].crosses;
        EXPECT_EQ(embree->occluded_opaque(cs[i].ray, single_crosses), cs[i].blocked) << "ray " << i << " y " << y;
        if (!cs[i].blocked) {
            EXPECT_EQ(single_crosses, cs[i].crosses) << "ray " << i << " y " << y;
        }
        EXPECT_EQ(blocked[i], cs[i].blocked) << "batched ray " << i << " y " << y;
        if (!cs[i].blocked) {
            EXPECT_EQ(crosses[i], cs[i].crosses) << "batched ray " << i << " y " << y;
        }
        // The ordinary occlusion query still counts every surface.
        EXPECT_EQ(embree->occluded(cs[i].ray), cs[i].crosses) << "ray " << i << " y " << y;
    }
}

TEST(AlphaOcclusion, OpaqueSurfacesBlockAlphaSurfacesAreNoted) {
    expect_cases(alpha_scene(false), 0.0f);
}

TEST(AlphaOcclusion, TheSameThroughInstances) {
    const Scene s = alpha_scene(true);
    expect_cases(s, 0.0f);
    expect_cases(s, 10.0f);
}

// The oracle knows no materials: it blocks nothing and asks for every ray to be walked, which
// the walk then decides exactly.
TEST(AlphaOcclusion, TheDefaultWalksEverything) {
    const Scene s = alpha_scene(false);
    const auto oracle = make_brute_force_accelerator(s);
    for (const Case& c : cases(0.0f)) {
        bool crosses = false;
        EXPECT_FALSE(oracle->occluded_opaque(c.ray, crosses));
        EXPECT_TRUE(crosses);
    }
}

}  // namespace
}  // namespace orbitrace
