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

TEST(Embree, MatchesBruteForceOnBakedMeshes) {
    const Scene s = load_gltf(std::string(ORBITRACE_SOURCE_DIR) + "/scenes/blog_scene.gltf");
    compare_on_random_rays(s, 500, 7);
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
}

}  // namespace
}  // namespace orbitrace
