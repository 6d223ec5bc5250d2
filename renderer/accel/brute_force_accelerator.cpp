// The test oracle: every ray against every triangle, double-precision Moller-Trumbore.
#include "accel/accelerator.h"

namespace orbitrace {

namespace {

class BruteForceAccelerator final : public Accelerator {
public:
    explicit BruteForceAccelerator(const Scene& scene) : m_scene(scene) {}

    bool intersect(const Ray& ray, Hit& hit) const override { return trace(ray, &hit); }
    bool occluded(const Ray& ray) const override { return trace(ray, nullptr); }

private:
    bool trace(const Ray& ray, Hit* hit) const {
        double best = ray.tmax;
        bool found = false;
        const dvec3 o(ray.origin), d(ray.direction);
        for (size_t i = 0; i < m_scene.instances.size(); ++i) {
            const Instance& inst = m_scene.instances[i];
            const Mesh& mesh = m_scene.meshes[inst.mesh];
            const dmat4 m(inst.world_from_object);
            for (size_t t = 0; t < mesh.triangle_count(); ++t) {
                auto vtx = [&](int k) { return dvec3(m * dvec4(dvec3(mesh.positions[mesh.indices[3 * t + k]]), 1.0)); };
                const dvec3 p0 = vtx(0), e1 = vtx(1) - p0, e2 = vtx(2) - p0;
                const dvec3 pv = glm::cross(d, e2);
                const double det = glm::dot(e1, pv);
                if (std::abs(det) < 1e-30) continue;
                const double inv = 1.0 / det;
                const dvec3 tv = o - p0;
                const double u = glm::dot(tv, pv) * inv;
                if (u < 0.0 || u > 1.0) continue;
                const dvec3 qv = glm::cross(tv, e1);
                const double v = glm::dot(d, qv) * inv;
                if (v < 0.0 || u + v > 1.0) continue;
                const double tt = glm::dot(e2, qv) * inv;
                if (tt <= 0.0 || tt >= best) continue;
                if (!hit) return true;
                best = tt;
                found = true;
                *hit = {float(tt), uint32_t(i), uint32_t(t), float(u), float(v)};
            }
        }
        return found;
    }

    const Scene& m_scene;
};

}  // namespace

std::unique_ptr<Accelerator> make_brute_force_accelerator(const Scene& scene) {
    return std::make_unique<BruteForceAccelerator>(scene);
}

}  // namespace orbitrace
