// MikkTSpace tangents on meshes whose answer is known: a quad mapped the usual way, one mapped
// mirrored, and a strip whose two halves mirror the texture across a shared edge (a vertex there
// needs two tangents, so the mesh must be split).
#include "scene/scene.h"
#include "scene/tangents.h"

#include <gtest/gtest.h>

namespace orbitrace {
namespace {

// The unit quad in the XY plane facing +Z, corners (0,0) (1,0) (1,1) (0,1), two triangles.
const std::vector<vec3> kQuad = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
const std::vector<vec3> kUp(4, vec3(0, 0, 1));
const std::vector<uint32_t> kQuadIndices = {0, 1, 2, 0, 2, 3};

TEST(MikkTSpace, UsualMappingGivesTangentAlongUAndBitangentUpTheImage) {
    // glTF UV origin is the image's top-left: the quad's top edge (y = 1) has v = 0.
    const std::vector<vec2> uv = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
    const std::vector<vec4> t = mikktspace_corner_tangents(kQuad, kUp, uv, kQuadIndices);
    ASSERT_EQ(t.size(), 6u);
    for (const vec4& c : t) {
        EXPECT_NEAR(glm::distance(vec3(c), vec3(1, 0, 0)), 0.0f, 1e-6f);
        EXPECT_EQ(c.w, 1.0f);
        // glTF: bitangent = cross(N, T) * w points where the normal map's green does: up the image,
        // towards v = 0, which is +Y here.
        EXPECT_NEAR(glm::distance(glm::cross(vec3(0, 0, 1), vec3(c)) * c.w, vec3(0, 1, 0)), 0.0f, 1e-6f);
    }
}

TEST(MikkTSpace, MirroredMappingFlipsTheSign) {
    const std::vector<vec2> uv = {{1, 1}, {0, 1}, {0, 0}, {1, 0}};  // U runs right to left
    const std::vector<vec4> t = mikktspace_corner_tangents(kQuad, kUp, uv, kQuadIndices);
    for (const vec4& c : t) {
        EXPECT_NEAR(glm::distance(vec3(c), vec3(-1, 0, 0)), 0.0f, 1e-6f);
        EXPECT_EQ(c.w, -1.0f);
        EXPECT_NEAR(glm::distance(glm::cross(vec3(0, 0, 1), vec3(c)) * c.w, vec3(0, 1, 0)), 0.0f, 1e-6f);
    }
}

TEST(MikkTSpace, TangentsFollowTheTriangleAnglesAndStayPerpendicularToTheNormal) {
    // A tilted vertex normal: tangents are projected into its plane.
    const std::vector<vec3> n(4, glm::normalize(vec3(0.3f, 0.2f, 1.0f)));
    const std::vector<vec2> uv = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
    for (const vec4& c : mikktspace_corner_tangents(kQuad, n, uv, kQuadIndices)) {
        EXPECT_NEAR(glm::dot(vec3(c), n[0]), 0.0f, 1e-6f);
        EXPECT_NEAR(glm::length(vec3(c)), 1.0f, 1e-6f);
        EXPECT_GT(c.x, 0.9f);
    }
}

TEST(MikkTSpace, VertexOnAMirrorSeamIsSplit) {
    // Two quads side by side sharing the edge x = 1; the right one maps U mirrored, as a
    // symmetric model's two halves share one half of a texture.
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}, {2, 1, 0}};
    m.normals.assign(6, vec3(0, 0, 1));
    m.uv0 = {{0, 1}, {1, 1}, {1, 0}, {0, 0}, {0, 1}, {0, 0}};
    m.indices = {0, 1, 2, 0, 2, 3, 1, 4, 5, 1, 5, 2};
    m.triangle_material.assign(4, 0);
    m.triangle_primitive.assign(4, 0);
    generate_mikktspace_tangents(m, m.uv0);
    ASSERT_EQ(m.positions.size(), 8u);  // vertices 1 and 2 each got a second copy
    ASSERT_EQ(m.tangents.size(), 8u);
    ASSERT_EQ(m.normals.size(), 8u);
    ASSERT_EQ(m.uv0.size(), 8u);
    for (size_t tri = 0; tri < 4; ++tri) {
        const float want_w = tri < 2 ? 1.0f : -1.0f;
        const vec3 want_t = tri < 2 ? vec3(1, 0, 0) : vec3(-1, 0, 0);
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = m.indices[3 * tri + k];
            EXPECT_EQ(m.tangents[v].w, want_w) << "triangle " << tri;
            EXPECT_NEAR(glm::distance(vec3(m.tangents[v]), want_t), 0.0f, 1e-6f) << "triangle " << tri;
        }
    }
    for (size_t v = 6; v < 8; ++v) EXPECT_TRUE(m.positions[v] == vec3(1, 0, 0) || m.positions[v] == vec3(1, 1, 0));
}

TEST(MikkTSpace, ATriangleFanAndAnEdgeSharedByThousandsStayLinear) {
    // A TRIANGLE_FAN of 100k triangles (one vertex of valence 100k) and 50k triangles on one
    // edge: adjacency by sorted edges, not by scanning a vertex's corners (which was quadratic).
    Mesh m;
    const int n = 100000;
    m.positions.push_back(vec3(0.0f));
    m.uv0.push_back(vec2(0.5f));
    for (int i = 0; i <= n; ++i) {
        const float a = 6.2831853f * float(i) / float(n);
        m.positions.push_back(vec3(std::cos(a), std::sin(a), 0.0f));
        m.uv0.push_back(vec2(0.5f + 0.5f * std::cos(a), 0.5f - 0.5f * std::sin(a)));
    }
    for (int i = 0; i < n; ++i) m.indices.insert(m.indices.end(), {0u, uint32_t(i + 1), uint32_t(i + 2)});
    const uint32_t base = uint32_t(m.positions.size());
    m.positions.push_back(vec3(0, 0, 1));
    m.positions.push_back(vec3(1, 0, 1));
    m.uv0.push_back(vec2(0, 1));
    m.uv0.push_back(vec2(1, 1));
    for (int i = 0; i < n / 2; ++i) {
        m.positions.push_back(vec3(0.5f, 1.0f + float(i), 1.0f));
        m.uv0.push_back(vec2(0.5f, 0.0f));
        m.indices.insert(m.indices.end(), {base, base + 1, uint32_t(m.positions.size() - 1)});
    }
    m.normals.assign(m.positions.size(), vec3(0, 0, 1));
    generate_mikktspace_tangents(m, m.uv0);
    ASSERT_EQ(m.tangents.size(), m.positions.size());
    for (const vec4& t : m.tangents) ASSERT_NEAR(glm::length(vec3(t)), 1.0f, 1e-4f);
}

}  // namespace
}  // namespace orbitrace
