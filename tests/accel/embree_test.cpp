// Embree against the brute-force oracle: the same closest hits and occlusion on random rays,
// for baked meshes and for instances.
#include "accel/accelerator.h"
#include "scene/gltf_loader.h"

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <random>

namespace orbitrace {
namespace {

void compare_on_random_rays(const Scene& scene, int rays, uint32_t seed) {
    const auto embree = make_embree_accelerator(scene);
    const auto oracle = make_brute_force_accelerator(scene);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    const vec3 c = scene.bounds.centre();
    const float r = scene.bounds.radius();
    int hits = 0;
    for (int i = 0; i < rays; ++i) {
        Ray ray;
        ray.origin = c + 1.5f * r * vec3(u(rng), u(rng), u(rng));
        const vec3 target = c + 0.5f * r * vec3(u(rng), u(rng), u(rng));
        ray.direction = glm::normalize(target - ray.origin);
        Hit a, b;
        const bool ha = embree->intersect(ray, a), hb = oracle->intersect(ray, b);
        ASSERT_EQ(ha, hb) << "seed " << seed << " ray " << i;
        ASSERT_EQ(embree->occluded(ray), ha);
        if (!ha) continue;
        ++hits;
        EXPECT_NEAR(a.t, b.t, 1e-4f * std::max(1.0f, b.t)) << "ray " << i;
        // Coplanar faces (a cube resting on the ground) may be reported either way, so check
        // that Embree's triangle and barycentrics really give the point at distance t.
        const Instance& inst = scene.instances[a.instance];
        const Mesh& mesh = scene.meshes[inst.mesh];
        auto vtx = [&](int k) { return vec3(inst.world_from_object * vec4(mesh.positions[mesh.indices[3 * a.prim + k]], 1.0f)); };
        const vec3 p = (1.0f - a.b1 - a.b2) * vtx(0) + a.b1 * vtx(1) + a.b2 * vtx(2);
        EXPECT_LT(glm::distance(p, ray.origin + a.t * ray.direction), 1e-4f * std::max(1.0f, a.t)) << "ray " << i;
        Ray shorter = ray;
        shorter.tmax = 0.5f * b.t;
        EXPECT_FALSE(embree->occluded(shorter));
    }
    EXPECT_GT(hits, rays / 4);
}

// The packet and stream calls give what the single-ray calls give (to float rounding: other
// kernels), including for a partial last packet (37 rays) and rays cut short by tmax.
void compare_batches_with_single_rays(const Scene& scene, uint32_t seed) {
    const auto embree = make_embree_accelerator(scene);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    const vec3 c = scene.bounds.centre();
    const float r = scene.bounds.radius();
    std::vector<Ray> rays(37);
    const vec3 eye = c + 1.5f * r * vec3(0.3f, 0.4f, 1.0f);
    for (size_t i = 0; i < rays.size(); ++i) {
        rays[i].origin = i % 2 ? eye : c + 1.5f * r * vec3(u(rng), u(rng), u(rng));
        rays[i].direction = glm::normalize(c + 0.5f * r * vec3(u(rng), u(rng), u(rng)) - rays[i].origin);
        if (i % 5 == 0) rays[i].tmax = r * (1.0f + u(rng));
    }
    std::vector<Hit> hits(rays.size());
    std::unique_ptr<bool[]> found(new bool[rays.size()]), blocked(new bool[rays.size()]);
    std::vector<Hit> many_hits(rays.size());
    std::unique_ptr<bool[]> many_found(new bool[rays.size()]);
    embree->intersect_coherent(rays, hits, {found.get(), rays.size()});
    embree->intersect_many(rays, many_hits, {many_found.get(), rays.size()});
    embree->occluded_many(rays, {blocked.get(), rays.size()});
    int n_found = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
        Hit single;
        const bool f = embree->intersect(rays[i], single);
        ASSERT_EQ(found[i], f) << "ray " << i;
        ASSERT_EQ(many_found[i], f) << "ray " << i;
        if (f) {
            EXPECT_EQ(many_hits[i].t, single.t) << "ray " << i;  // the same single-ray kernel
            EXPECT_EQ(many_hits[i].prim, single.prim) << "ray " << i;
            EXPECT_EQ(many_hits[i].instance, single.instance) << "ray " << i;
        }
        EXPECT_EQ(blocked[i], embree->occluded(rays[i])) << "ray " << i;
        if (!f) continue;
        ++n_found;
        EXPECT_NEAR(hits[i].t, single.t, 1e-6f * std::max(1.0f, single.t)) << "ray " << i;
        EXPECT_EQ(hits[i].instance, single.instance) << "ray " << i;
        EXPECT_EQ(hits[i].prim, single.prim) << "ray " << i;
        EXPECT_NEAR(hits[i].b1, single.b1, 1e-6f) << "ray " << i;
        EXPECT_NEAR(hits[i].b2, single.b2, 1e-6f) << "ray " << i;
    }
    EXPECT_GT(n_found, 5);
    EXPECT_LT(n_found, int(rays.size()));
}

TEST(Embree, BatchesMatchSingleRays) {
    compare_batches_with_single_rays(load_gltf(std::string(ORBITRACE_SOURCE_DIR) + "/scenes/blog_scene.gltf"), 3);
}

TEST(Embree, MatchesBruteForceOnBakedMeshes) {
    const Scene s = load_gltf(std::string(ORBITRACE_SOURCE_DIR) + "/scenes/blog_scene.gltf");
    compare_on_random_rays(s, 500, 7);
}

// The Cornell box's eight meshes (none holds half the triangles) get Embree's two-level build,
// the same triangles as one mesh the single-level SAH build (embree_accelerator.cpp): both
// against the oracle.
TEST(Embree, MatchesBruteForceOnOneMeshAndOnSeveral) {
    const Scene several = load_gltf(std::string(ORBITRACE_SOURCE_DIR) + "/scenes/cornell_box.gltf");
    ASSERT_GT(several.instances.size(), 1u);
    compare_on_random_rays(several, 500, 13);
    compare_batches_with_single_rays(several, 17);
    // The same triangles merged into one mesh.
    Scene one;
    one.materials = several.materials;
    Mesh merged;
    for (uint32_t i = 0; i < several.instances.size(); ++i) {
        const Instance& inst = several.instances[i];
        const Mesh& m = several.meshes[inst.mesh];
        const uint32_t base = uint32_t(merged.positions.size());
        for (const vec3& p : m.positions) merged.positions.push_back(vec3(inst.world_from_object * vec4(p, 1.0f)));
        for (uint32_t k : m.indices) merged.indices.push_back(base + k);
    }
    merged.normals.assign(merged.positions.size(), vec3(0, 1, 0));
    merged.triangle_material.assign(merged.indices.size() / 3, 0);
    merged.triangle_primitive.assign(merged.indices.size() / 3, 0);
    one.meshes.push_back(merged);
    one.instances.push_back(Instance{0});
    one.bounds = several.bounds;
    compare_on_random_rays(one, 500, 13);
    compare_batches_with_single_rays(one, 17);
}

TEST(Embree, MatchesBruteForceOnInstances) {
    // One mesh, three placements (one mirrored).
    Scene s;
    Mesh m;
    m.positions = {{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}, {0, 0, 1}};
    m.normals.assign(4, vec3(0, 0, 1));
    m.indices = {0, 1, 2, 0, 1, 3, 1, 2, 3, 2, 0, 3};
    m.triangle_material.assign(4, 0);
    s.meshes.push_back(m);
    s.materials.emplace_back();
    for (int k = 0; k < 3; ++k) {
        Instance inst;
        inst.mesh = 0;
        inst.identity = false;
        inst.world_from_object = glm::translate(mat4(1.0f), vec3(2.5f * k, 0.3f * k, 0.0f)) *
                                 glm::scale(mat4(1.0f), vec3(k == 2 ? -1.0f : 1.0f, 1.0f + 0.5f * k, 1.0f));
        inst.mirrored = k == 2;
        s.instances.push_back(inst);
        for (const vec3& p : m.positions) s.bounds.extend(vec3(inst.world_from_object * vec4(p, 1.0f)));
    }
    compare_on_random_rays(s, 2000, 11);
    compare_batches_with_single_rays(s, 5);
}

}  // namespace
}  // namespace orbitrace
