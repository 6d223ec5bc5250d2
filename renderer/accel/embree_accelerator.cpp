// Embree 3 behind the Accelerator interface. Meshes placed once were baked into world space by
// the loader and go straight into the top-level scene; meshes placed several times get one child
// scene each and an Embree instance per placement. Geometry IDs equal Scene instance indices.
#include "accel/accelerator.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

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

// One reference to an Embree object (Embree counts them): released when the handle goes, so a
// build that throws half-way leaves nothing behind. Handing an object to another (attaching a
// geometry, instancing a scene) makes Embree take its own reference; the handle's is still
// released here.
template <class Handle, void (*Release)(Handle)>
class EmbreeRef {
public:
    EmbreeRef() = default;
    explicit EmbreeRef(Handle h) : m_handle(h) {}
    ~EmbreeRef() { reset(); }
    EmbreeRef(EmbreeRef&& other) noexcept : m_handle(std::exchange(other.m_handle, nullptr)) {}
    EmbreeRef& operator=(EmbreeRef&& other) noexcept {
        if (this != &other) {
            reset();
            m_handle = std::exchange(other.m_handle, nullptr);
        }
        return *this;
    }
    EmbreeRef(const EmbreeRef&) = delete;
    EmbreeRef& operator=(const EmbreeRef&) = delete;

    Handle get() const { return m_handle; }
    explicit operator bool() const { return m_handle != nullptr; }

private:
    void reset() {
        if (m_handle) Release(std::exchange(m_handle, nullptr));
    }
    Handle m_handle = nullptr;
};
using DeviceRef = EmbreeRef<RTCDevice, rtcReleaseDevice>;
using SceneRef = EmbreeRef<RTCScene, rtcReleaseScene>;
using GeometryRef = EmbreeRef<RTCGeometry, rtcReleaseGeometry>;

// Build quality, chosen on the recorded rays of bench/ (replayed, and whole frames):
// - A scene of separate objects, none of which holds half the triangles: LOW, which for a
//   static scene is Embree's two-level build: a SAH BVH per mesh (each geometry keeps the
//   default MEDIUM), then one over the meshes' BVHs, whose tops it opens where they overlap.
//   Objects stay whole instead of being mixed into shared leaves: whole frames 11 % faster on
//   the Cornell box (eight meshes; Embree's SAH cost 3.98 against 4.59), 3 % on the blog scene,
//   5-7 % on 16 instances of a sphere.
// - Otherwise MEDIUM, one SAH BVH over every triangle (without spatial splits). The two-level
//   build was 2-4 % slower on the generated 10 k-1 M triangle spheres over two quads, where one
//   mesh is nearly everything. HIGH (spatial splits) was no faster per ray on the blog scene,
//   AlphaBlendModeTest and the 1 M-triangle MetalRoughSpheres and 12 % slower on the Cornell
//   box, whose large wall triangles spatial splits cut into many references.
// The scene is built once per animation, so build time does not decide this. The closest hit
// is the same whatever the tree (short of exact ties in t), so the image is too.
RTCBuildQuality scene_build_quality(const Scene& scene) {
    size_t total = 0, largest = 0;
    for (const Instance& inst : scene.instances) {
        const size_t n = scene.meshes[inst.mesh].triangle_count();
        total += n;
        largest = std::max(largest, n);
    }
    const bool separate_objects = scene.instances.size() > 1 && 2 * largest < total;
    return separate_objects ? RTC_BUILD_QUALITY_LOW : RTC_BUILD_QUALITY_MEDIUM;
}
constexpr RTCBuildQuality kMeshBuildQuality = RTC_BUILD_QUALITY_MEDIUM;

// The context every query passes: Embree's first (Embree hands the filter below this pointer
// back), then what the filter reads. crosses_alpha is null for the ordinary queries, where every
// surface counts, and set by occluded_opaque, indexed by the ray's id.
struct QueryContext {
    RTCIntersectContext embree;
    bool* crosses_alpha = nullptr;
};

// Occlusion filter of the meshes with alpha surfaces (issue 23): in occluded_opaque's queries a
// hit on a MASK or BLEND triangle does not end the ray (valid = 0: Embree goes on looking) and
// is noted, so one occlusion query answers "blocked by an opaque surface" and, when not,
// whether the alpha surfaces on the segment must be walked. Instanced meshes' hits name their
// instance in instID (geometry IDs equal Scene instance indices), the others in geomID.
void alpha_occlusion_filter(const RTCFilterFunctionNArguments* args) {
    const auto* ctx = reinterpret_cast<const QueryContext*>(args->context);
    if (!ctx->crosses_alpha) return;
    const Scene& scene = *static_cast<const Scene*>(args->geometryUserPtr);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] == 0) continue;
        const unsigned inst = RTCHitN_instID(args->hit, args->N, i, 0);
        const uint32_t instance = inst != RTC_INVALID_GEOMETRY_ID ? inst : RTCHitN_geomID(args->hit, args->N, i);
        if (!scene.materials[scene.material_of(instance, RTCHitN_primID(args->hit, args->N, i))].has_alpha()) continue;
        args->valid[i] = 0;
        ctx->crosses_alpha[RTCRayN_id(args->ray, args->N, i)] = true;
    }
}

// Per mesh, whether any of its triangles has a material with alpha in any of its placements
// (KHR_materials_variants may give one placement other materials than another).
std::vector<bool> meshes_with_alpha(const Scene& scene) {
    std::vector<bool> alpha(scene.meshes.size(), false);
    for (uint32_t i = 0; i < scene.instances.size(); ++i) {
        const uint32_t m = scene.instances[i].mesh;
        for (uint32_t t = 0; t < scene.meshes[m].triangle_count() && !alpha[m]; ++t)
            alpha[m] = scene.materials[scene.material_of(i, t)].has_alpha();
    }
    return alpha;
}

class EmbreeAccelerator final : public Accelerator {
public:
    EmbreeAccelerator(const Scene& scene, AccelStats* stats) : m_mesh_alpha(meshes_with_alpha(scene)), m_scene_data(scene) {
        const auto start = std::chrono::steady_clock::now();
        // ORBITRACE_EMBREE_CONFIG passes Embree's own device configuration string through (e.g.
        // "verbose=1" or "isa=avx2"), for experiments; unset is Embree's default.
        m_device = DeviceRef(rtcNewDevice(std::getenv("ORBITRACE_EMBREE_CONFIG")));
        if (!m_device) throw std::runtime_error("Embree: cannot create a device (error " +
                                                std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
        rtcSetDeviceErrorFunction(m_device.get(), on_embree_error, &m_errors);
        m_scene = SceneRef(rtcNewScene(m_device.get()));
        check("creating the scene");
        rtcSetSceneBuildQuality(m_scene.get(), scene_build_quality(scene));

        // Meshes placed several times: one child scene each, released at the end of the build
        // (the instances keep them alive) or when it throws.
        std::vector<SceneRef> child(scene.meshes.size());
        size_t instanced = 0;
        for (size_t i = 0; i < scene.instances.size(); ++i) {
            const Instance& inst = scene.instances[i];
            const Mesh& mesh = scene.meshes[inst.mesh];
            if (inst.identity) {
                const GeometryRef g = make_triangles(mesh, m_mesh_alpha[inst.mesh]);
                rtcAttachGeometryByID(m_scene.get(), g.get(), unsigned(i));
                continue;
            }
            if (!child[inst.mesh]) {
                child[inst.mesh] = SceneRef(rtcNewScene(m_device.get()));
                check("creating an instanced mesh's scene");
                rtcSetSceneBuildQuality(child[inst.mesh].get(), kMeshBuildQuality);
                const GeometryRef g = make_triangles(mesh, m_mesh_alpha[inst.mesh]);
                rtcAttachGeometryByID(child[inst.mesh].get(), g.get(), 0);
                rtcCommitScene(child[inst.mesh].get());
                check("committing an instanced mesh");
                ++instanced;
            }
            const GeometryRef g(rtcNewGeometry(m_device.get(), RTC_GEOMETRY_TYPE_INSTANCE));
            check("creating an instance");
            rtcSetGeometryInstancedScene(g.get(), child[inst.mesh].get());
            rtcSetGeometryTransform(g.get(), 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, &inst.world_from_object[0][0]);
            rtcCommitGeometry(g.get());
            rtcAttachGeometryByID(m_scene.get(), g.get(), unsigned(i));
        }
        rtcCommitScene(m_scene.get());
        check("building the BVH");
        if (stats) {
            stats->build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            stats->triangles_stored = scene.stored_triangle_count();
            stats->triangles_rendered = scene.rendered_triangle_count();
            stats->instanced_meshes = instanced;
        }
    }

    EmbreeAccelerator(const EmbreeAccelerator&) = delete;
    EmbreeAccelerator& operator=(const EmbreeAccelerator&) = delete;

    bool intersect(const Ray& ray, Hit& hit) const override {
        QueryContext ctx = context(RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT);
        RTCRayHit rh;
        fill_ray_hit(ray, rh);
        rtcIntersect1(m_scene.get(), &ctx.embree, &rh);
        return read_hit(rh, hit);
    }

    bool occluded(const Ray& ray) const override {
        QueryContext ctx = context(RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT);
        RTCRay r;
        fill_ray(ray, r);
        rtcOccluded1(m_scene.get(), &ctx.embree, &r);
        return r.tfar < 0.0f;  // Embree sets tfar = -inf on a hit
    }

    bool occluded_opaque(const Ray& ray, bool& crosses_alpha) const override {
        QueryContext ctx = context(RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT);
        crosses_alpha = false;
        ctx.crosses_alpha = &crosses_alpha;
        RTCRay r;
        fill_ray(ray, r);
        rtcOccluded1(m_scene.get(), &ctx.embree, &r);
        return r.tfar < 0.0f;
    }

    void intersect_coherent(std::span<const Ray> rays, std::span<Hit> hits, std::span<bool> found) const override {
        QueryContext ctx = context(RTC_INTERSECT_CONTEXT_FLAG_COHERENT);
        for (size_t base = 0; base < rays.size(); base += kPacketSize) {
            const size_t n = std::min<size_t>(kPacketSize, rays.size() - base);
            alignas(64) int valid[kPacketSize];
            alignas(64) RTCRayHit16 rh;
            for (size_t k = 0; k < size_t(kPacketSize); ++k) {
                valid[k] = k < n ? -1 : 0;
                const Ray& r = rays[base + std::min(k, n - 1)];
                rh.ray.org_x[k] = r.origin.x; rh.ray.org_y[k] = r.origin.y; rh.ray.org_z[k] = r.origin.z;
                rh.ray.dir_x[k] = r.direction.x; rh.ray.dir_y[k] = r.direction.y; rh.ray.dir_z[k] = r.direction.z;
                rh.ray.tnear[k] = 0.0f;
                rh.ray.tfar[k] = r.tmax;
                rh.ray.time[k] = 0.0f;
                rh.ray.mask[k] = 0xFFFFFFFFu;
                rh.ray.id[k] = unsigned(k);
                rh.ray.flags[k] = 0;
                rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
            }
            rtcIntersect16(valid, m_scene.get(), &ctx.embree, &rh);
            for (size_t k = 0; k < n; ++k) {
                found[base + k] = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
                if (!found[base + k]) continue;
                Hit& h = hits[base + k];
                h.t = rh.ray.tfar[k];
                h.instance = rh.hit.instID[0][k] != RTC_INVALID_GEOMETRY_ID ? rh.hit.instID[0][k] : rh.hit.geomID[k];
                h.prim = rh.hit.primID[k];
                h.b1 = rh.hit.u[k];
                h.b2 = rh.hit.v[k];
            }
        }
    }

    void intersect_many(std::span<const Ray> rays, std::span<Hit> hits, std::span<bool> found) const override {
        QueryContext ctx = context(RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT);
        RTCRayHit chunk[kStreamChunk];
        for (size_t base = 0; base < rays.size(); base += kStreamChunk) {
            const size_t n = std::min(kStreamChunk, rays.size() - base);
            for (size_t k = 0; k < n; ++k) fill_ray_hit(rays[base + k], chunk[k]);
            rtcIntersect1M(m_scene.get(), &ctx.embree, chunk, unsigned(n), sizeof(RTCRayHit));
            for (size_t k = 0; k < n; ++k) found[base + k] = read_hit(chunk[k], hits[base + k]);
        }
    }

    void occluded_many(std::span<const Ray> rays, std::span<bool> blocked) const override {
        QueryContext ctx = context(RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT);
        RTCRay chunk[kStreamChunk];
        for (size_t base = 0; base < rays.size(); base += kStreamChunk) {
            const size_t n = std::min(kStreamChunk, rays.size() - base);
            for (size_t k = 0; k < n; ++k) fill_ray(rays[base + k], chunk[k]);
            rtcOccluded1M(m_scene.get(), &ctx.embree, chunk, unsigned(n), sizeof(RTCRay));
            for (size_t k = 0; k < n; ++k) blocked[base + k] = chunk[k].tfar < 0.0f;
        }
    }

    void occluded_opaque_many(std::span<const Ray> rays, std::span<bool> blocked, std::span<bool> crosses_alpha) const override {
        QueryContext ctx = context(RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT);
        RTCRay chunk[kStreamChunk];
        std::fill(crosses_alpha.begin(), crosses_alpha.end(), false);
        for (size_t base = 0; base < rays.size(); base += kStreamChunk) {
            const size_t n = std::min(kStreamChunk, rays.size() - base);
            for (size_t k = 0; k < n; ++k) {
                fill_ray(rays[base + k], chunk[k]);
                chunk[k].id = unsigned(k);  // the filter's index into crosses_alpha
            }
            ctx.crosses_alpha = crosses_alpha.data() + base;
            rtcOccluded1M(m_scene.get(), &ctx.embree, chunk, unsigned(n), sizeof(RTCRay));
            for (size_t k = 0; k < n; ++k) blocked[base + k] = chunk[k].tfar < 0.0f;
        }
    }

private:
    static constexpr size_t kStreamChunk = 64;  // rays per rtcIntersect1M / rtcOccluded1M call

    static QueryContext context(RTCIntersectContextFlags flags) {
        QueryContext ctx;
        rtcInitIntersectContext(&ctx.embree);
        ctx.embree.flags = flags;
        return ctx;
    }
    static void fill_ray_hit(const Ray& ray, RTCRayHit& rh) {
        fill_ray(ray, rh.ray);
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    }
    static bool read_hit(const RTCRayHit& rh, Hit& hit) {
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
        hit.t = rh.ray.tfar;
        hit.instance = rh.hit.instID[0] != RTC_INVALID_GEOMETRY_ID ? rh.hit.instID[0] : rh.hit.geomID;
        hit.prim = rh.hit.primID;
        hit.b1 = rh.hit.u;
        hit.b2 = rh.hit.v;
        return true;
    }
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

    // with_alpha: the mesh has triangles with alpha, which occluded_opaque's filter looks at.
    GeometryRef make_triangles(const Mesh& mesh, bool with_alpha) {
        GeometryRef g(rtcNewGeometry(m_device.get(), RTC_GEOMETRY_TYPE_TRIANGLE));
        check("creating a triangle mesh");
        // New (Embree-owned) buffers: Embree pads them for its 16-byte vertex loads.
        auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g.get(), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                              3 * sizeof(float), mesh.positions.size()));
        auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(g.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                   3 * sizeof(uint32_t), mesh.triangle_count()));
        check("allocating geometry buffers");
        std::memcpy(v, mesh.positions.data(), mesh.positions.size() * sizeof(vec3));
        std::memcpy(idx, mesh.indices.data(), mesh.indices.size() * sizeof(uint32_t));
        if (with_alpha) {
            rtcSetGeometryUserData(g.get(), const_cast<Scene*>(&m_scene_data));
            rtcSetGeometryOccludedFilterFunction(g.get(), alpha_occlusion_filter);
        }
        rtcCommitGeometry(g.get());
        return g;
    }

    void check(const char* what) {
        std::lock_guard lock(m_errors.mutex);
        if (!m_errors.message.empty()) throw std::runtime_error(std::string("Embree failed while ") + what + ": " + m_errors.message);
    }

    // In this order: the scene is released before the device, and the error sink the device
    // reports to outlives both.
    std::vector<bool> m_mesh_alpha;
    const Scene& m_scene_data;  // read by the alpha filter
    ErrorSink m_errors;
    DeviceRef m_device;
    SceneRef m_scene;
};

}  // namespace

std::unique_ptr<Accelerator> make_embree_accelerator(const Scene& scene, AccelStats* stats) {
    return std::make_unique<EmbreeAccelerator>(scene, stats);
}

}  // namespace orbitrace
