// Ray queries against a Scene: Embree's BVH for rendering, and a brute-force oracle that tests
// check it against. The only module that includes Embree.
#pragma once

#include "core/ray.h"
#include "scene/scene.h"

#include <cstdint>
#include <memory>
#include <span>

namespace orbitrace {

struct Hit {
    float t = 0.0f;
    uint32_t instance = 0;  // index into Scene::instances
    uint32_t prim = 0;      // triangle index within the instance's mesh
    float b1 = 0.0f, b2 = 0.0f;  // barycentric weights of the triangle's vertices 1 and 2
};

class Accelerator {
public:
    virtual ~Accelerator() = default;
    // Closest hit with t in (0, ray.tmax); false when the ray escapes.
    virtual bool intersect(const Ray& ray, Hit& hit) const = 0;
    // Any hit with t in (0, ray.tmax).
    virtual bool occluded(const Ray& ray) const = 0;

    // Batches, answering exactly what the single-ray calls answer. found[i] / blocked[i] say
    // whether ray i hit; hits[i] is filled where found. intersect_coherent suits rays that
    // travel together (one pixel's camera rays): Embree traces them as packets of
    // kPacketSize. intersect_many and occluded_many suit any set of rays (bounce and shadow
    // rays of many paths): one call for the lot saves Embree's per-call overhead.
    static constexpr int kPacketSize = 16;
    virtual void intersect_coherent(std::span<const Ray> rays, std::span<Hit> hits, std::span<bool> found) const {
        for (size_t i = 0; i < rays.size(); ++i) found[i] = intersect(rays[i], hits[i]);
    }
    virtual void intersect_many(std::span<const Ray> rays, std::span<Hit> hits, std::span<bool> found) const {
        for (size_t i = 0; i < rays.size(); ++i) found[i] = intersect(rays[i], hits[i]);
    }
    virtual void occluded_many(std::span<const Ray> rays, std::span<bool> blocked) const {
        for (size_t i = 0; i < rays.size(); ++i) blocked[i] = occluded(rays[i]);
    }

    // Shadow rays in a scene with alpha surfaces (Material::has_alpha: MASK or BLEND), which may
    // let light through: true (blocked) when a surface without alpha lies on the ray; otherwise
    // crosses_alpha says whether any surface with alpha does, and only then must the caller
    // walk the hits one by one. This default knows no materials: nothing is blocked and every
    // ray is to be walked, which gives the same answers, only slower.
    virtual bool occluded_opaque(const Ray&, bool& crosses_alpha) const {
        crosses_alpha = true;
        return false;
    }
    virtual void occluded_opaque_many(std::span<const Ray> rays, std::span<bool> blocked, std::span<bool> crosses_alpha) const {
        for (size_t i = 0; i < rays.size(); ++i) {
            bool crosses = false;
            blocked[i] = occluded_opaque(rays[i], crosses);
            crosses_alpha[i] = crosses;
        }
    }
};

struct AccelStats {
    double build_seconds = 0.0;
    size_t triangles_stored = 0;
    size_t triangles_rendered = 0;
    size_t instanced_meshes = 0;
};

// Builds and commits Embree's BVH once. Embree errors become std::runtime_error with Embree's
// message. The scene must outlive the accelerator (vertex data is copied, the rest is not).
std::unique_ptr<Accelerator> make_embree_accelerator(const Scene& scene, AccelStats* stats = nullptr);

// O(n) per ray, exact Moller-Trumbore: a reference for tests only.
std::unique_ptr<Accelerator> make_brute_force_accelerator(const Scene& scene);

}  // namespace orbitrace
