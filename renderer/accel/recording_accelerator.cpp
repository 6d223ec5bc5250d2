#include "accel/recording_accelerator.h"

#include <utility>

namespace orbitrace {

void RecordingAccelerator::record(std::vector<Ray> RayLog::*list, std::span<const Ray> rays) const {
    std::lock_guard lock(m_mutex);
    std::vector<Ray>& to = m_log.*list;
    to.insert(to.end(), rays.begin(), rays.end());
}

bool RecordingAccelerator::intersect(const Ray& ray, Hit& hit) const {
    record(&RayLog::closest, {&ray, 1});
    return m_inner.intersect(ray, hit);
}

bool RecordingAccelerator::occluded(const Ray& ray) const {
    record(&RayLog::shadow, {&ray, 1});
    return m_inner.occluded(ray);
}

void RecordingAccelerator::intersect_coherent(std::span<const Ray> rays, std::span<Hit> hits, std::span<bool> found) const {
    record(&RayLog::camera, rays);
    m_inner.intersect_coherent(rays, hits, found);
}

void RecordingAccelerator::intersect_many(std::span<const Ray> rays, std::span<Hit> hits, std::span<bool> found) const {
    record(&RayLog::closest, rays);
    m_inner.intersect_many(rays, hits, found);
}

void RecordingAccelerator::occluded_many(std::span<const Ray> rays, std::span<bool> blocked) const {
    record(&RayLog::shadow, rays);
    m_inner.occluded_many(rays, blocked);
}

bool RecordingAccelerator::occluded_opaque(const Ray& ray, bool& crosses_alpha) const {
    record(&RayLog::shadow_opaque, {&ray, 1});
    return m_inner.occluded_opaque(ray, crosses_alpha);
}

void RecordingAccelerator::occluded_opaque_many(std::span<const Ray> rays, std::span<bool> blocked,
                                                std::span<bool> crosses_alpha) const {
    record(&RayLog::shadow_opaque, rays);
    m_inner.occluded_opaque_many(rays, blocked, crosses_alpha);
}

RayLog RecordingAccelerator::take_log() {
    std::lock_guard lock(m_mutex);
    return std::exchange(m_log, RayLog{});
}

}  // namespace orbitrace
