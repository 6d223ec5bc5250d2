// Renderer throughput against Embree's own limit, on the Cornell box and on generated meshes of
// 10k / 100k / 1M triangles (one mesh, or the same count as 16 instances):
//   build/orbitrace_bench [--benchmark_filter=...] [--benchmark_format=json]
// Render/<scene>/threads:T  a 64x64, 16 spp frame; counter rays_per_s = closest + shadow rays
// Raw/<scene>               the same number of rays, an equivalent mix (camera rays, cosine
//                           bounces from their hits, shadow rays towards the lights) traced with
//                           nothing else in the loop; counter rays_per_s
// Build/<scene>             BVH build
// After the runs, a table gives Render rays/s / Raw rays/s per scene (single-threaded).
#include "core/sampling.h"
#include "integrator/render.h"
#include "scene/gltf_loader.h"

#include <benchmark/benchmark.h>
#include <glm/gtc/matrix_transform.hpp>

#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace orbitrace {
namespace {

// A sphere of about `triangles` triangles, as one mesh or as 16 instances of a 16x smaller one,
// over a ground quad, lit by an emissive quad.
Scene generated_scene(int triangles, bool instanced) {
    Scene s;
    s.materials.resize(2);
    s.materials[0].metallic = 0.0f;
    s.materials[0].specular = 0.0f;
    s.materials[0].base_color = vec4(0.7f, 0.7f, 0.7f, 1.0f);
    s.materials[1] = s.materials[0];
    s.materials[1].emissive = vec3(10.0f);
    auto add_mesh = [&](Mesh m) {
        m.normals.resize(m.positions.size(), vec3(0, 1, 0));
        s.meshes.push_back(std::move(m));
        return uint32_t(s.meshes.size() - 1);
    };
    const int per_mesh = instanced ? triangles / 16 : triangles;
    const int seg = std::max(4, int(std::sqrt(per_mesh / 2.0)));
    Mesh sphere;
    for (int j = 0; j <= seg; ++j)
        for (int i = 0; i <= seg; ++i) {
            const float th = kPi * j / seg, ph = 2.0f * kPi * i / seg;
            const vec3 n(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph));
            sphere.positions.push_back(n * (instanced ? 0.22f : 1.0f));
            sphere.normals.push_back(n);
        }
    for (int j = 0; j < seg; ++j)
        for (int i = 0; i < seg; ++i) {
            const uint32_t a = j * (seg + 1) + i, b = a + seg + 1;
            sphere.indices.insert(sphere.indices.end(), {a, a + 1, b, a + 1, b + 1, b});
        }
    sphere.triangle_material.assign(sphere.indices.size() / 3, 0);
    sphere.triangle_primitive.assign(sphere.indices.size() / 3, 0);
    const uint32_t sm = add_mesh(std::move(sphere));
    auto quad = [&](float y, float h, uint32_t material, bool down) {
        Mesh q;
        q.positions = {{-h, y, -h}, {h, y, -h}, {h, y, h}, {-h, y, h}};
        q.indices = down ? std::vector<uint32_t>{0, 1, 2, 0, 2, 3} : std::vector<uint32_t>{0, 2, 1, 0, 3, 2};
        q.triangle_material.assign(2, material);
        q.triangle_primitive.assign(2, 0);
        return add_mesh(std::move(q));
    };
    const uint32_t ground = quad(-1.0f, 4.0f, 0, false), lamp = quad(3.0f, 0.8f, 1, true);
    if (instanced) {
        for (int k = 0; k < 16; ++k) {
            Instance inst;
            inst.mesh = sm;
            inst.identity = false;
            inst.world_from_object = glm::translate(mat4(1.0f), vec3(-0.75f + 0.5f * (k % 4), 0.0f, -0.75f + 0.5f * (k / 4)));
            s.instances.push_back(inst);
        }
    } else {
        s.instances.push_back(Instance{sm});
    }
    s.instances.push_back(Instance{ground});
    s.instances.push_back(Instance{lamp});
    for (const Instance& inst : s.instances)
        for (const vec3& p : s.meshes[inst.mesh].positions)
            s.bounds.extend(inst.identity ? p : vec3(inst.world_from_object * vec4(p, 1.0f)));
    return s;
}

struct BenchScene {
    std::unique_ptr<Scene> scene;
    Environment env = Environment::constant(vec3(0.0f));
    std::unique_ptr<Renderer> renderer;
    FrameCamera camera;
};

BenchScene& bench_scene(const std::string& name) {
    static std::map<std::string, BenchScene> cache;
    auto it = cache.find(name);
    if (it != cache.end()) return it->second;
    BenchScene b;
    if (name == "cornell") {
        LoadOptions quiet;
        quiet.warn = [](const std::string&) {};
        b.scene = std::make_unique<Scene>(load_gltf(std::string(ORBITRACE_SOURCE_DIR) + "/scenes/cornell_box.gltf", quiet));
        b.camera.pose = b.scene->cameras.at(0).pose;
        b.camera.projection.yfov_rad = b.scene->cameras.at(0).yfov_rad;
    } else {
        const bool inst = name.find("inst") != std::string::npos;
        const int tris = name.find("1M") != std::string::npos ? 1'000'000 : name.find("100k") != std::string::npos ? 100'000 : 10'000;
        b.scene = std::make_unique<Scene>(generated_scene(tris, inst));
        const dvec3 eye(0.0, 1.0, 4.0);
        b.camera.pose = {eye, look_at(eye, dvec3(0.0), dvec3(0, 1, 0))};
        b.camera.projection.yfov_rad = radians(45.0);
    }
    b.camera.projection.width = b.camera.projection.height = 64;
    b.renderer = std::make_unique<Renderer>(*b.scene, b.env);
    return cache.emplace(name, std::move(b)).first->second;
}

RenderSettings bench_settings(int threads) {
    RenderSettings st;
    st.width = st.height = 64;
    st.spp = 16;
    st.max_depth = 8;
    st.threads = threads;
    return st;
}

void Render(benchmark::State& state, const std::string& name) {
    BenchScene& b = bench_scene(name);
    const RenderSettings st = bench_settings(int(state.range(0)));
    uint64_t rays = 0, samples = 0;
    for (auto _ : state) {
        const RenderOutput out = b.renderer->render(b.camera, st);
        rays += out.stats.closest_rays + out.stats.shadow_rays;
        samples += out.stats.camera_rays;
    }
    state.counters["rays_per_s"] = benchmark::Counter(double(rays), benchmark::Counter::kIsRate);
    state.counters["samples_per_s"] = benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
}

// An equivalent ray mix: per camera ray, a cosine bounce from its hit and a shadow ray towards
// a random point of the scene's upper half (the lights are there in every bench scene).
void Raw(benchmark::State& state, const std::string& name) {
    BenchScene& b = bench_scene(name);
    const Accelerator& accel = b.renderer->accelerator();
    std::vector<Ray> closest, shadow;
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const dmat3 r = glm::mat3_cast(b.camera.pose.orientation);
    for (int i = 0; i < 64 * 64 * 16; ++i) {
        const dvec3 dc = b.camera.projection.direction_camera(64.0 * u(rng), 64.0 * u(rng));
        Ray ray{vec3(b.camera.pose.position), glm::normalize(vec3(r * dc))};
        closest.push_back(ray);
        Hit hit;
        if (!accel.intersect(ray, hit)) continue;
        const vec3 p = ray.origin + hit.t * ray.direction;
        const Frame f = Frame::from_normal(-ray.direction);
        closest.push_back({p - 1e-3f * ray.direction, f.to_world(sample_cosine_hemisphere({u(rng), u(rng)}))});
        const Bounds bb = b.scene->bounds;
        const vec3 target = bb.lo + (bb.hi - bb.lo) * vec3(u(rng), 0.5f + 0.5f * u(rng), u(rng));
        const vec3 d = target - p;
        shadow.push_back({p - 1e-3f * ray.direction, glm::normalize(d), glm::length(d)});
    }
    uint64_t rays = 0;
    for (auto _ : state) {
        for (const Ray& ray : closest) {
            Hit hit;
            benchmark::DoNotOptimize(accel.intersect(ray, hit));
        }
        for (const Ray& ray : shadow) benchmark::DoNotOptimize(accel.occluded(ray));
        rays += closest.size() + shadow.size();
    }
    state.counters["rays_per_s"] = benchmark::Counter(double(rays), benchmark::Counter::kIsRate);
}

void Build(benchmark::State& state, const std::string& name) {
    BenchScene& b = bench_scene(name);
    for (auto _ : state) benchmark::DoNotOptimize(make_embree_accelerator(*b.scene));
    state.counters["triangles"] = double(b.scene->rendered_triangle_count());
}

const char* kScenes[] = {"cornell", "mesh10k", "mesh100k", "mesh1M", "inst10k", "inst100k", "inst1M"};

// Collects rays_per_s of every run for the ratio table.
class RatioReporter : public benchmark::ConsoleReporter {
public:
    std::map<std::string, double> rate;
    void ReportRuns(const std::vector<Run>& runs) override {
        for (const Run& r : runs) {
            auto it = r.counters.find("rays_per_s");
            if (it != r.counters.end()) rate[r.benchmark_name()] = it->second;
        }
        ConsoleReporter::ReportRuns(runs);
    }
};

}  // namespace
}  // namespace orbitrace

int main(int argc, char** argv) {
    using namespace orbitrace;
    for (const char* s : kScenes) {
        const std::string name = s;
        benchmark::RegisterBenchmark(("Render/" + name).c_str(), [name](benchmark::State& st) { Render(st, name); })
            ->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
        benchmark::RegisterBenchmark(("Raw/" + name).c_str(), [name](benchmark::State& st) { Raw(st, name); })
            ->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark(("Build/" + name).c_str(), [name](benchmark::State& st) { Build(st, name); })
            ->Unit(benchmark::kMillisecond);
    }
    benchmark::Initialize(&argc, argv);
    RatioReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    std::printf("\n%-10s %16s %16s %8s %12s\n", "scene", "render rays/s", "raw rays/s", "ratio", "2T/1T");
    for (const char* s : kScenes) {
        const std::string n = s;
        const double r1 = reporter.rate["Render/" + n + "/threads:1/real_time"];
        const double r2 = reporter.rate["Render/" + n + "/threads:2/real_time"];
        const double raw = reporter.rate["Raw/" + n];
        if (r1 > 0 && raw > 0) std::printf("%-10s %16.3e %16.3e %8.3f %12.2f\n", s, r1, raw, r1 / raw, r2 / r1);
    }
    benchmark::Shutdown();
    return 0;
}
