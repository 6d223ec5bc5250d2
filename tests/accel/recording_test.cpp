// The recording decorator: it answers exactly what the accelerator it wraps answers, and logs
// every ray by the query that asked it, in order.
#include "accel/recording_accelerator.h"
#include "scene/gltf_loader.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

namespace orbitrace {
namespace {

bool same_ray(const Ray& a, const Ray& b) { return std::memcmp(&a, &b, sizeof(Ray)) == 0; }

TEST(RecordingAccelerator, AnswersAsTheWrappedOneAndLogsEveryRayByQuery) {
    const Scene scene = load_gltf(std::string(ORBITRACE_SOURCE_DIR) + "/scenes/cornell_box.gltf");
    const auto inner = make_brute_force_accelerator(scene);
    RecordingAccelerator rec(*inner);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    const vec3 c = scene.bounds.centre();
    const float r = scene.bounds.radius();
    std::vector<Ray> rays(40);
    for (Ray& ray : rays) {
        ray.origin = c + 0.4f * r * vec3(u(rng), u(rng), u(rng));
        ray.direction = glm::normalize(vec3(u(rng), u(rng), u(rng)));
        ray.tmax = 0.8f * r;
    }
    int hits = 0;
    for (size_t i = 0; i < 10; ++i) {
        Hit a, b;
        const bool ha = rec.intersect(rays[i], a), hb = inner->intersect(rays[i], b);
        ASSERT_EQ(ha, hb);
        hits += ha;
        if (ha) {
            EXPECT_EQ(a.t, b.t);
        }
        EXPECT_EQ(rec.occluded(rays[i + 10]), inner->occluded(rays[i + 10]));
    }
    EXPECT_GT(hits, 0);
    std::vector<Hit> h(20), h_inner(20);
    bool found[20], found_inner[20], blocked[10], blocked_inner[10];
    rec.intersect_coherent({rays.data() + 20, 10}, {h.data(), 10}, {found, 10});
    rec.intersect_many({rays.data() + 30, 10}, {h.data() + 10, 10}, {found + 10, 10});
    rec.occluded_many({rays.data(), 10}, {blocked, 10});
    inner->intersect_coherent({rays.data() + 20, 10}, {h_inner.data(), 10}, {found_inner, 10});
    inner->intersect_many({rays.data() + 30, 10}, {h_inner.data() + 10, 10}, {found_inner + 10, 10});
    inner->occluded_many({rays.data(), 10}, {blocked_inner, 10});
    for (int i = 0; i < 20; ++i) {
        ASSERT_EQ(found[i], found_inner[i]);
        if (found[i]) {
            EXPECT_EQ(h[size_t(i)].t, h_inner[size_t(i)].t);
        }
    }
    for (int i = 0; i < 10; ++i) EXPECT_EQ(blocked[i], blocked_inner[i]);

    const RayLog log = rec.take_log();
    ASSERT_EQ(log.camera.size(), 10u);   // intersect_coherent
    ASSERT_EQ(log.closest.size(), 20u);  // intersect, then intersect_many
    ASSERT_EQ(log.shadow.size(), 20u);   // occluded, then occluded_many
    for (size_t i = 0; i < 10; ++i) {
        EXPECT_TRUE(same_ray(log.camera[i], rays[20 + i]));
        EXPECT_TRUE(same_ray(log.closest[i], rays[i]));
        EXPECT_TRUE(same_ray(log.closest[10 + i], rays[30 + i]));
        EXPECT_TRUE(same_ray(log.shadow[i], rays[10 + i]));
        EXPECT_TRUE(same_ray(log.shadow[10 + i], rays[i]));
    }
    const RayLog empty = rec.take_log();  // taking the log starts a new one
    EXPECT_TRUE(empty.camera.empty() && empty.closest.empty() && empty.shadow.empty());
}

}  // namespace
}  // namespace orbitrace
