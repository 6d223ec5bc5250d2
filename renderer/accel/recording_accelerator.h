// A decorator Accelerator that records every ray asked of it and answers with the accelerator it
// wraps: bench/ renders a frame through it once and replays the frame's exact ray mix against raw
// Embree. Recording costs a lock and a copy per query, so only the bench's recording render pays
// for it; the renderer itself records nothing.
#pragma once

#include "accel/accelerator.h"

#include <mutex>
#include <vector>

namespace orbitrace {

// The rays, by the query that asked them, in the order they were asked.
struct RayLog {
    std::vector<Ray> camera;   // intersect_coherent: the renderer's camera-ray packets
    std::vector<Ray> closest;  // intersect and intersect_many: bounce rays, alpha skips, alpha shadow walks
    std::vector<Ray> shadow;   // occluded and occluded_many
    std::vector<Ray> shadow_opaque;  // occluded_opaque and occluded_opaque_many (scenes with alpha surfaces)
};

class RecordingAccelerator final : public Accelerator {
public:
    // `inner` answers the queries and must outlive the recorder.
    explicit RecordingAccelerator(const Accelerator& inner) : m_inner(inner) {}

    bool intersect(const Ray& ray, Hit& hit) const override;
    bool occluded(const Ray& ray) const override;
    void intersect_coherent(std::span<const Ray> rays, std::span<Hit> hits, std::span<bool> found) const override;
    void intersect_many(std::span<const Ray> rays, std::span<Hit> hits, std::span<bool> found) const override;
    void occluded_many(std::span<const Ray> rays, std::span<bool> blocked) const override;
    bool occluded_opaque(const Ray& ray, bool& crosses_alpha) const override;
    void occluded_opaque_many(std::span<const Ray> rays, std::span<bool> blocked, std::span<bool> crosses_alpha) const override;

    // The rays recorded so far; the log starts again empty. Queries from several threads are
    // all recorded, in the order they took the lock: record single-threaded for a fixed order.
    RayLog take_log();

private:
    void record(std::vector<Ray> RayLog::*list, std::span<const Ray> rays) const;

    const Accelerator& m_inner;
    mutable std::mutex m_mutex;
    mutable RayLog m_log;
};

}  // namespace orbitrace
