// Embree 3 behind the Accelerator interface. Meshes placed once were baked into world space by
// the loader and go straight into the top-level scene; meshes placed several times get one child
// scene each and an Embree instance per placement. Geometry IDs equal Scene instance indices.
#include "accel/accelerator.h"

#include <embree3/rtcore.h>

#include <chrono>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>

namespace orbitrace {

namespace {

// Embree reports errors through a callback; we keep the first message and throw it after the
// call that failed (throwing through Embree's C frames is not allowed).
struct ErrorSink {
    std::mutex mutex;
    std::string message;
};

void on_embree_error(void* user, RTCError code, const char* str) {
    auto* sink = static_cast<ErrorSink*>(user);
    std::lock_guard lock(sink->mutex);
    if (sink->message.empty())
        sink->message = "Embree error " + std::to_string(int(code)) + ": " + (str ? str : "(no message)");
}

class EmbreeAccelerator final : public Accelerator {
public:
    EmbreeAccelerator(const Scene& scene, AccelStats* stats) {
        const auto start = std::chrono::steady_clock::now();
        m_device = rtcNewDevice(nullptr);
        if (!m_device) throw std::runtime_error("Embree: cannot create a device (error " +
                                                std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
        rtcSetDeviceErrorFunction(m_device, on_embree_error, &m_errors);
        m_scene = rtcNewScene(m_device);
        rtcSetSceneBuildQuality(m_scene, RTC_BUILD_QUALITY_HIGH);

        std::vector<RTCScene> child(scene.meshes.size(), nullptr);
        size_t instanced = 0;
        for (size_t i = 0; i < scene.instances.size(); ++i) {
            const Instance& inst = scene.instances[i];
            const Mesh& mesh = scene.meshes[inst.mesh];
            if (inst.identity) {
                RTCGeometry g = make_triangles(mesh);
                rtcAttachGeometryByID(m_scene, g, unsigned(i));
                rtcReleaseGeometry(g);  // the scene holds its own reference
                continue;
            }
            if (!child[inst.mesh]) {
                child[inst.mesh] = rtcNewScene(m_device);
                rtcSetSceneBuildQuality(child[inst.mesh], RTC_BUILD_QUALITY_HIGH);
                RTCGeometry g = make_triangles(mesh);
                rtcAttachGeometryByID(child[inst.mesh], g, 0);
                rtcReleaseGeometry(g);
                rtcCommitScene(child[inst.mesh]);
                check("committing an instanced mesh");
                ++instanced;
            }
            RTCGeometry g = rtcNewGeometry(m_device, RTC_GEOMETRY_TYPE_INSTANCE);
            rtcSetGeometryInstancedScene(g, child[inst.mesh]);
            rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, &inst.world_from_object[0][0]);
            rtcCommitGeometry(g);
            rtcAttachGeometryByID(m_scene, g, unsigned(i));
            rtcReleaseGeometry(g);
        }
        rtcCommitScene(m_scene);
        for (RTCScene c : child)
            if (c) rtcReleaseScene(c);  // instances keep them alive
        check("building the BVH");
        if (stats) {
            stats->build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            stats->triangles_stored = scene.stored_triangle_count();
            stats->triangles_rendered = scene.rendered_triangle_count();
            stats->instanced_meshes = instanced;
        }
    }

    ~EmbreeAccelerator() override {
        if (m_scene) rtcReleaseScene(m_scene);
        if (m_device) rtcReleaseDevice(m_device);
    }
    EmbreeAccelerator(const EmbreeAccelerator&) = delete;
    EmbreeAccelerator& operator=(const EmbreeAccelerator&) = delete;

    bool intersect(const Ray& ray, Hit& hit) const override {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        RTCRayHit rh;
        fill_ray(ray, rh.ray);
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(m_scene, &ctx, &rh);
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
        hit.t = rh.ray.tfar;
        hit.instance = rh.hit.instID[0] != RTC_INVALID_GEOMETRY_ID ? rh.hit.instID[0] : rh.hit.geomID;
        hit.prim = rh.hit.primID;
        hit.b1 = rh.hit.u;
        hit.b2 = rh.hit.v;
        return true;
    }

    bool occluded(const Ray& ray) const override {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        RTCRay r;
        fill_ray(ray, r);
        rtcOccluded1(m_scene, &ctx, &r);
        return r.tfar < 0.0f;  // Embree sets tfar = -inf on a hit
    }

private:
    static void fill_ray(const Ray& ray, RTCRay& r) {
        r.org_x = ray.origin.x; r.org_y = ray.origin.y; r.org_z = ray.origin.z;
        r.dir_x = ray.direction.x; r.dir_y = ray.direction.y; r.dir_z = ray.direction.z;
        r.tnear = 0.0f;
        r.tfar = ray.tmax;
        r.time = 0.0f;
        r.mask = 0xFFFFFFFFu;
        r.id = 0;
        r.flags = 0;
    }

    RTCGeometry make_triangles(const Mesh& mesh) {
        RTCGeometry g = rtcNewGeometry(m_device, RTC_GEOMETRY_TYPE_TRIANGLE);
        // New (Embree-owned) buffers: Embree pads them for its 16-byte vertex loads.
        auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                              3 * sizeof(float), mesh.positions.size()));
        auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                   3 * sizeof(uint32_t), mesh.triangle_count()));
        check("allocating geometry buffers");
        std::memcpy(v, mesh.positions.data(), mesh.positions.size() * sizeof(vec3));
        std::memcpy(idx, mesh.indices.data(), mesh.indices.size() * sizeof(uint32_t));
        rtcCommitGeometry(g);
        return g;
    }

    void check(const char* what) {
        std::lock_guard lock(m_errors.mutex);
        if (!m_errors.message.empty()) throw std::runtime_error(std::string("Embree failed while ") + what + ": " + m_errors.message);
    }

    ErrorSink m_errors;
    RTCDevice m_device = nullptr;
    RTCScene m_scene = nullptr;
};

}  // namespace

std::unique_ptr<Accelerator> make_embree_accelerator(const Scene& scene, AccelStats* stats) {
    return std::make_unique<EmbreeAccelerator>(scene, stats);
}

}  // namespace orbitrace
