// What issue 6 asks the benchmarks to measure, on the Cornell box (256x256, 64 spp, max depth 8),
// the blog scene (its glTF camera) and generated spheres of 10k / 100k / 1M triangles as one mesh
// ("meshNk") or as 16 instances ("instNk"); kScenes gives each scene's frame settings.
//   bash bench/run_all.sh                       everything, JSON + markdown table in bench/results/
//   build/orbitrace_bench [--benchmark_filter=...] [--benchmark_min_time=0.1] [--benchmark_repetitions=3]
// Per scene, in this order (the order matters for the memory figures, see Memory):
//   Memory/<scene>/threads:T  peak resident memory of building a Renderer and rendering one frame
//   Build/<scene>             Embree BVH build alone (make_embree_accelerator)
//   Frame/<scene>/threads:T   one frame rendered, then the rays that frame traced (recorded once
//                             by a Renderer over accel/RecordingAccelerator) replayed through raw Embree with
//                             the same thread count: rtcIntersect1 for camera and bounce rays,
//                             rtcOccluded1 for shadow rays (with the alpha filter for occluded_opaque's). Render and replay alternate in every
//                             iteration, so the ratio is measured side by side. Time = the render;
//                             cores_used = process CPU seconds per render second (shows when
//                             other work on the machine took a core from a 2-thread render);
//                             ratio_cpu = the ratio from the two CPU times instead of wall time.
//   Packets/<scene>           the recorded camera rays one per call and as the renderer's
//                             packets of 16; the recorded bounce and shadow rays one per call and
//                             in the renderer's batches of up to 64 (rtcIntersect1M / rtcOccluded1M),
//                             1 thread
//   Scaling/<scene>           the frame rendered with 1 and with 2 threads in alternating pairs,
//                             the 1-thread renders pinned to each CPU in turn: 2-thread samples/s
//                             over the CPUs' mean 1-thread samples/s, measured side by side
//   TextureFilter/<scene>     (textured, blog) the frame with and without MIP lookups for bounce
//                             rays (RenderSettings::texture_mips), alternating, least CPU s each
// and at the end: Animation/blog/W/H/SPP  an 8-frame orbit rendered and written as EXR the way
//                             `orbitrace render --path` does, against the same frames rendered alone.
// Rates are plain counters (count / seconds, computed here), so they do not depend on Google
// Benchmark's time base. bench/results_table.py turns the JSON into the README's table.
#include "accel/recording_accelerator.h"
#include "camera/camera_path.h"
#include "core/sampling.h"
#include "output/frame_output.h"
#include "output/frame_writer.h"
#include "imageio/exr.h"
#include "integrator/render.h"
#include "scene/gltf_loader.h"
#include "sequence/sequence.h"

#include <benchmark/benchmark.h>
#include <embree3/rtcore_config.h>
#include <glm/gtc/matrix_transform.hpp>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <xmmintrin.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace orbitrace {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
double process_cpu_seconds() {  // all threads of the process
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
std::string source_path(const std::string& rel) { return std::string(ORBITRACE_SOURCE_DIR) + "/" + rel; }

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

// A benchmarked scene and the frame it is rendered at.
struct SceneSpec {
    const char* name;
    int width, height, spp, max_depth;
};
// Cornell at the settings; the blog scene at its camera's 4:3; the generated scenes small.
const SceneSpec kScenes[] = {
    {"cornell", 256, 256, 64, 8},  {"blog", 256, 192, 16, 8},    {"mesh10k", 64, 64, 16, 8},
    {"mesh100k", 64, 64, 16, 8},   {"mesh1M", 64, 64, 16, 8},     {"inst10k", 64, 64, 16, 8},
    {"inst100k", 64, 64, 16, 8},   {"inst1M", 64, 64, 16, 8},
    // Issue 23's textured courtyard, generated outside git by bench/make_textured_scene.py (its
    // glTF camera); skipped with a message when it has not been generated.
    {"textured", 320, 240, 16, 8},
};
const char* kTexturedScene = "bench/data/textured/textured.gltf";

Scene load_quietly(const std::string& rel) {
    LoadOptions quiet;
    quiet.warn = [](const std::string&) {};
    quiet.allow_outside_uris = rel == kTexturedScene;  // it names the sample models where they are
    return load_gltf(source_path(rel), quiet);
}

struct BenchScene {
    SceneSpec spec;
    std::unique_ptr<Scene> scene;
    Environment env = Environment::constant(vec3(0.0f));  // the CLI's default: black
    FrameCamera camera;
    std::unique_ptr<Renderer> renderer;  // built on first use
    std::unique_ptr<RayLog> log;         // the rays of one frame, recorded on first use
    RenderStats log_stats;               // what that recording render counted

    RenderSettings settings(int threads) const {
        RenderSettings st;
        st.width = spec.width;
        st.height = spec.height;
        st.spp = spec.spp;
        st.max_depth = spec.max_depth;
        st.threads = threads;
        return st;
    }
};

// One scene at a time: switching scenes frees the previous one (and hands the memory back to the
// system), so that Memory's baseline holds only the scene it measures.
BenchScene& bench_scene(const std::string& name) {
    static std::unique_ptr<BenchScene> current;
    if (current && name == current->spec.name) return *current;
    current.reset();
    malloc_trim(0);
    const SceneSpec* spec = nullptr;
    for (const SceneSpec& s : kScenes)
        if (name == s.name) spec = &s;
    if (!spec) throw std::invalid_argument("unknown bench scene " + name);
    auto b = std::make_unique<BenchScene>();
    b->spec = *spec;
    if (name == "cornell" || name == "blog" || name == "textured") {
        b->scene = std::make_unique<Scene>(load_quietly(name == "cornell" ? "scenes/cornell_box.gltf"
                                                        : name == "blog"  ? "scenes/blog_scene.gltf"
                                                                          : kTexturedScene));
        b->camera.pose = b->scene->cameras.at(0).pose;  // the scene's first glTF camera
        b->camera.projection.yfov_rad = b->scene->cameras.at(0).yfov_rad;
    } else {
        const bool inst = name.find("inst") != std::string::npos;
        const int tris = name.find("1M") != std::string::npos ? 1'000'000 : name.find("100k") != std::string::npos ? 100'000 : 10'000;
        b->scene = std::make_unique<Scene>(generated_scene(tris, inst));
        const dvec3 eye(0.0, 1.0, 4.0);
        b->camera.pose = {eye, look_at(eye, dvec3(0.0), dvec3(0, 1, 0))};
        b->camera.projection.yfov_rad = radians(45.0);
    }
    b->camera.projection.width = spec->width;
    b->camera.projection.height = spec->height;
    current = std::move(b);
    return *current;
}

const Renderer& renderer_of(BenchScene& b) {
    if (!b.renderer) b.renderer = std::make_unique<Renderer>(*b.scene, b.env);
    return *b.renderer;
}

// Recorded single-threaded, so tiles (and their rays) come in a fixed order: a second Renderer
// whose queries go through a RecordingAccelerator around the first one's Embree BVH.
const RayLog& ray_log_of(BenchScene& b) {
    if (!b.log) {
        auto recorder = std::make_unique<RecordingAccelerator>(renderer_of(b).accelerator());
        RecordingAccelerator& rec = *recorder;
        const Renderer recording(*b.scene, b.env, std::move(recorder));
        b.log_stats = recording.render(b.camera, b.settings(1)).stats;
        b.log = std::make_unique<RayLog>(rec.take_log());
    }
    return *b.log;
}

// Rays counted by RenderStats minus rays recorded (each should be 0): camera, closest, shadow.
struct CountCheck {
    int64_t camera = 0, closest = 0, shadow = 0;
    bool ok() const { return camera == 0 && closest == 0 && shadow == 0; }
};
CountCheck check_counts(const RenderStats& s, const RayLog& log) {
    return {int64_t(s.camera_rays) - int64_t(log.camera.size()),
            int64_t(s.closest_rays) - int64_t(log.camera.size() + log.closest.size()),
            int64_t(s.shadow_rays) - int64_t(log.shadow.size() + log.shadow_opaque.size())};
}

long status_kb(const char* field) {  // a "VmXxx:  123 kB" line of /proc/self/status
    std::ifstream in("/proc/self/status");
    std::string line;
    const std::string key = std::string(field) + ":";
    while (std::getline(in, line))
        if (line.rfind(key, 0) == 0) return std::strtol(line.c_str() + key.size(), nullptr, 10);
    return -1;
}

bool reset_peak_rss() {  // VmHWM := VmRSS
    std::ofstream out("/proc/self/clear_refs");
    out << "5";
    out.flush();
    return bool(out);
}

std::atomic<uint64_t> g_sink{0};  // keeps the replayed queries' answers alive

// Flush-to-zero and denormals-are-zero while replaying, as Embree asks of its callers and as the
// renderer's tiles run; the thread's previous mode is restored.
class DenormalsAreZero {
public:
    DenormalsAreZero() : m_saved(_mm_getcsr()) { _mm_setcsr(m_saved | 0x8040u); }
    ~DenormalsAreZero() { _mm_setcsr(m_saved); }
    DenormalsAreZero(const DenormalsAreZero&) = delete;
    DenormalsAreZero& operator=(const DenormalsAreZero&) = delete;

private:
    unsigned m_saved;
};

// Replays a ray log through the single-ray calls (rtcIntersect1 / rtcOccluded1); seconds taken.
double replay_raw(const Accelerator& accel, const RayLog& log, tbb::task_arena* arena) {
    const auto t0 = Clock::now();
    if (!arena) {
        const DenormalsAreZero ftz;
        uint64_t n = 0;
        Hit hit;
        for (const Ray& r : log.camera) n += accel.intersect(r, hit);
        for (const Ray& r : log.closest) n += accel.intersect(r, hit);
        for (const Ray& r : log.shadow) n += accel.occluded(r);
        bool crosses = false;
        for (const Ray& r : log.shadow_opaque) n += accel.occluded_opaque(r, crosses) + crosses;
        g_sink += n;
    } else {
        arena->execute([&] {
            auto closest = [&](const std::vector<Ray>& rays) {
                tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
                    const DenormalsAreZero ftz;
                    uint64_t n = 0;
                    Hit hit;
                    for (size_t i = r.begin(); i != r.end(); ++i) n += accel.intersect(rays[i], hit);
                    g_sink += n;
                });
            };
            closest(log.camera);
            closest(log.closest);
            tbb::parallel_for(tbb::blocked_range<size_t>(0, log.shadow.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
                const DenormalsAreZero ftz;
                uint64_t n = 0;
                for (size_t i = r.begin(); i != r.end(); ++i) n += accel.occluded(log.shadow[i]);
                g_sink += n;
            });
            tbb::parallel_for(tbb::blocked_range<size_t>(0, log.shadow_opaque.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
                const DenormalsAreZero ftz;
                uint64_t n = 0;
                bool crosses = false;
                for (size_t i = r.begin(); i != r.end(); ++i) n += accel.occluded_opaque(log.shadow_opaque[i], crosses) + crosses;
                g_sink += n;
            });
        });
    }
    return seconds_since(t0);
}

// Peak resident memory (VmHWM) from building the Renderer to the end of one rendered frame. The
// peak is reset (clear_refs 5) just before the Renderer is built, when the process holds the
// program, its libraries, Google Benchmark and the loaded Scene only; base_mb is that resident
// size, renderer_mb = peak_mb - base_mb what the Renderer and the frame added.
void Memory(benchmark::State& state, const std::string& name) {
    BenchScene& b = bench_scene(name);
    b.renderer.reset();
    b.log.reset();
    malloc_trim(0);
    const RenderSettings st = b.settings(int(state.range(0)));
    double base = 0, peak = 0, build = 0;
    for (auto _ : state) {
        base = status_kb("VmRSS");
        if (!reset_peak_rss()) {
            state.SkipWithError("cannot write /proc/self/clear_refs");
            return;
        }
        const Renderer r(*b.scene, b.env);
        build = r.accel_stats().build_seconds;
        benchmark::DoNotOptimize(r.render(b.camera, st).rgba.data());
        peak = status_kb("VmHWM");
    }
    state.counters["peak_mb"] = peak / 1024.0;
    state.counters["base_mb"] = base / 1024.0;
    state.counters["renderer_mb"] = (peak - base) / 1024.0;
    state.counters["bvh_build_s"] = build;
}

void Build(benchmark::State& state, const std::string& name) {
    BenchScene& b = bench_scene(name);
    double seconds = 0;
    for (auto _ : state) {
        AccelStats stats;
        benchmark::DoNotOptimize(make_embree_accelerator(*b.scene, &stats));
        seconds += stats.build_seconds;
    }
    state.counters["build_s"] = seconds / double(state.iterations());
    state.counters["triangles"] = double(b.scene->rendered_triangle_count());
}

void RenderFrame(benchmark::State& state, const std::string& name) {
    BenchScene& b = bench_scene(name);
    const int threads = int(state.range(0));
    const Renderer& r = renderer_of(b);
    const RayLog& log = ray_log_of(b);
    const RenderSettings st = b.settings(threads);
    tbb::task_arena arena(threads);
    double render_s = 0, render_cpu_s = 0, raw_s = 0, raw_cpu_s = 0;
    uint64_t camera = 0, closest = 0, shadow = 0, frames = 0;
    CountCheck counted = check_counts(b.log_stats, log), worst;
    for (auto _ : state) {
        const double c0 = process_cpu_seconds();
        const auto t0 = Clock::now();
        const RenderOutput out = r.render(b.camera, st);
        const double s = seconds_since(t0);
        render_cpu_s += process_cpu_seconds() - c0;
        state.SetIterationTime(s);
        render_s += s;
        const double r0 = process_cpu_seconds();
        raw_s += replay_raw(r.accelerator(), log, threads > 1 ? &arena : nullptr);
        raw_cpu_s += process_cpu_seconds() - r0;
        camera += out.stats.camera_rays;
        closest += out.stats.closest_rays;
        shadow += out.stats.shadow_rays;
        ++frames;
        const CountCheck c = check_counts(out.stats, log);  // every frame traces the recorded rays
        if (!c.ok()) worst = c;
    }
    const double rays = double(closest + shadow), recorded = double(log.camera.size() + log.closest.size() + log.shadow.size() + log.shadow_opaque.size());
    auto& k = state.counters;
    k["s_per_frame"] = render_s / double(frames);
    k["samples_per_s"] = double(camera) / render_s;
    k["closest_rays_per_s"] = double(closest) / render_s;
    k["shadow_rays_per_s"] = double(shadow) / render_s;
    k["rays_per_s"] = rays / render_s;
    k["raw_rays_per_s"] = recorded * double(frames) / raw_s;
    k["ratio"] = (rays / render_s) / (recorded * double(frames) / raw_s);
    // The same from CPU seconds (render CPU / replay CPU): on a machine shared with other work
    // the two wall-clock times are slowed by different amounts, their CPU times much less so.
    k["ratio_cpu"] = (rays / render_cpu_s) / (recorded * double(frames) / raw_cpu_s);
    k["rays_per_frame"] = rays / double(frames);
    // CPU seconds of the process per second of a render: how many cores the render really got
    // (with other work on the machine, 2 threads may get less than 2).
    k["cores_used"] = render_cpu_s / render_s;
    k["recorded_rays"] = recorded;
    k["width"] = st.width;
    k["height"] = st.height;
    k["spp"] = st.spp;
    k["max_depth"] = st.max_depth;
    k["triangles"] = double(b.scene->rendered_triangle_count());
    // Counted minus recorded rays, of the recording render and of any timed frame that differed.
    k["count_diff_camera"] = double(counted.ok() ? worst.camera : counted.camera);
    k["count_diff_closest"] = double(counted.ok() ? worst.closest : counted.closest);
    k["count_diff_shadow"] = double(counted.ok() ? worst.shadow : counted.shadow);
}

// The CPUs this process may run on (sched_getaffinity), in order.
std::vector<int> allowed_cpus() {
    cpu_set_t set;
    CPU_ZERO(&set);
    std::vector<int> cpus;
    if (sched_getaffinity(0, sizeof(set), &set) == 0)
        for (int c = 0; c < CPU_SETSIZE; ++c)
            if (CPU_ISSET(c, &set)) cpus.push_back(c);
    return cpus;
}

// Runs f with the calling thread pinned to `cpu` (a 1-thread render runs on the calling thread:
// its task_arena has the one slot), then restores the thread's mask.
template <class F>
void on_cpu(int cpu, F&& f) {
    cpu_set_t saved, one;
    const bool pinned = pthread_getaffinity_np(pthread_self(), sizeof(saved), &saved) == 0;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    if (pinned) pthread_setaffinity_np(pthread_self(), sizeof(one), &one);
    f();
    if (pinned) pthread_setaffinity_np(pthread_self(), sizeof(saved), &saved);
}

// 2 threads against 1, side by side: each iteration renders the frame with 1 and with 2 threads
// in pairs (the order alternating from pair to pair) until the 1-thread renders add up to 0.3 s,
// so the VM's speed drifting over minutes, which separate Frame/threads:1 and threads:2
// benchmarks would see as a change in scaling, falls on both halves of a pair alike. The
// 1-thread renders take the CPUs in turn, each pinned to one: on this VM the two cores' speeds
// differ by several per cent and the gap moves (another tenant on one of them), so a 1-thread
// render left to the scheduler measures whichever core it landed on. The 2-thread speed is set
// against the mean of the cores' 1-thread speeds, which is what perfect scaling would reach.
// Time = the 2-thread renders.
void Scaling(benchmark::State& state, const std::string& name) {
    BenchScene& b = bench_scene(name);
    const Renderer& r = renderer_of(b);
    const RenderSettings one = b.settings(1), two = b.settings(2);
    std::vector<int> cpus = allowed_cpus();
    if (cpus.empty()) cpus.push_back(-1);  // unknown: leave the renders unpinned
    std::vector<double> one_s_on(cpus.size(), 0.0);
    std::vector<uint64_t> one_frames_on(cpus.size(), 0);
    double two_s = 0, two_cpu_s = 0;
    uint64_t pairs = 0, two_frames = 0;
    auto timed = [&](const RenderSettings& st) {
        const auto t0 = Clock::now();
        benchmark::DoNotOptimize(r.render(b.camera, st));
        return seconds_since(t0);
    };
    for (auto _ : state) {
        double iteration_one = 0, iteration_two = 0;
        do {
            const size_t c = size_t(pairs % cpus.size());
            auto render_one = [&] {
                double s = 0;
                if (cpus[c] < 0) s = timed(one);
                else on_cpu(cpus[c], [&] { s = timed(one); });
                one_s_on[c] += s;
                ++one_frames_on[c];
                iteration_one += s;
            };
            auto render_two = [&] {
                const double c0 = process_cpu_seconds();
                const double s = timed(two);
                two_cpu_s += process_cpu_seconds() - c0;
                two_s += s;
                ++two_frames;
                iteration_two += s;
            };
            if ((pairs / cpus.size()) % 2 == 0) {
                render_one();
                render_two();
            } else {
                render_two();
                render_one();
            }
            ++pairs;
        } while (iteration_one < 0.3);
        state.SetIterationTime(iteration_two);
    }
    double mean_one_speed = 0, slowest = 0, fastest = 0;  // frames per second on each CPU
    size_t measured = 0;
    for (size_t c = 0; c < cpus.size(); ++c) {
        if (!one_frames_on[c]) continue;
        const double speed = double(one_frames_on[c]) / one_s_on[c];
        mean_one_speed += speed;
        slowest = measured ? std::min(slowest, speed) : speed;
        fastest = measured ? std::max(fastest, speed) : speed;
        ++measured;
    }
    mean_one_speed /= double(measured);
    auto& k = state.counters;
    k["scaling"] = (double(two_frames) / two_s) / mean_one_speed;  // samples/s of 2 threads over 1
    k["one_thread_core_spread"] = fastest / slowest;  // 1-thread speed, fastest core over slowest
    k["pairs"] = double(pairs);
    k["cores_used"] = two_cpu_s / two_s;
}

void Packets(benchmark::State& state, const std::string& name) {
    BenchScene& b = bench_scene(name);
    const Accelerator& accel = renderer_of(b).accelerator();
    const RayLog& log = ray_log_of(b);
    const size_t spp = size_t(b.spec.spp), k16 = size_t(Accelerator::kPacketSize);
    if (log.camera.size() % spp != 0) {
        state.SkipWithError("camera rays are not whole pixels");
        return;
    }
    std::vector<Hit> hits(k16);
    std::unique_ptr<bool[]> found(new bool[k16]), blocked(new bool[log.shadow.size() + 1]);
    constexpr size_t kBatch = 64;
    std::vector<Hit> many_hits(kBatch);
    std::unique_ptr<bool[]> many_found(new bool[kBatch]);
    double cam1 = 0, cam16 = 0, bo1 = 0, bom = 0, sh1 = 0, shm = 0;
    int64_t hit_diff = 0, block_diff = 0, bounce_diff = 0;
    const DenormalsAreZero ftz;
    for (auto _ : state) {
        uint64_t h1 = 0, h16 = 0, b1 = 0, bm = 0, c1 = 0, cm = 0;
        auto t0 = Clock::now();
        Hit hit;
        for (const Ray& r : log.camera) h1 += accel.intersect(r, hit);
        cam1 += seconds_since(t0);
        t0 = Clock::now();
        // As the renderer groups them: each pixel's rays, in runs of up to 16.
        for (size_t p = 0; p < log.camera.size(); p += spp)
            for (size_t s = 0; s < spp; s += k16) {
                const size_t n = std::min(k16, spp - s);
                accel.intersect_coherent({log.camera.data() + p + s, n}, {hits.data(), n}, {found.get(), n});
                for (size_t i = 0; i < n; ++i) h16 += found[i];
            }
        cam16 += seconds_since(t0);
        t0 = Clock::now();
        for (const Ray& r : log.closest) c1 += accel.intersect(r, hit);
        bo1 += seconds_since(t0);
        t0 = Clock::now();
        // The renderer's batches: one call per bounce for up to 64 paths (one pixel's group).
        for (size_t base = 0; base < log.closest.size(); base += kBatch) {
            const size_t n = std::min(kBatch, log.closest.size() - base);
            accel.intersect_many({log.closest.data() + base, n}, {many_hits.data(), n}, {many_found.get(), n});
            for (size_t i = 0; i < n; ++i) cm += many_found[i];
        }
        bom += seconds_since(t0);
        t0 = Clock::now();
        for (const Ray& r : log.shadow) b1 += accel.occluded(r);
        sh1 += seconds_since(t0);
        t0 = Clock::now();
        for (size_t base = 0; base < log.shadow.size(); base += kBatch) {
            const size_t n = std::min(kBatch, log.shadow.size() - base);
            accel.occluded_many({log.shadow.data() + base, n}, {blocked.get() + base, n});
        }
        shm += seconds_since(t0);
        for (size_t i = 0; i < log.shadow.size(); ++i) bm += blocked[i];
        hit_diff = int64_t(h16) - int64_t(h1);
        block_diff = int64_t(bm) - int64_t(b1);
        bounce_diff = int64_t(cm) - int64_t(c1);
        g_sink += h1 + b1;
    }
    const double it = double(state.iterations()), nc = double(log.camera.size()) * it, ns = double(log.shadow.size()) * it;
    auto& k = state.counters;
    k["camera_single_rays_per_s"] = nc / cam1;
    k["camera_packet16_rays_per_s"] = nc / cam16;
    k["camera_packet_speedup"] = cam1 / cam16;
    const double nb = double(log.closest.size()) * it;
    k["bounce_single_rays_per_s"] = nb / bo1;
    k["bounce_1M_rays_per_s"] = nb / bom;
    k["bounce_1M_speedup"] = bo1 / bom;
    k["bounce_diff"] = double(bounce_diff);
    k["shadow_single_rays_per_s"] = ns / sh1;
    k["shadow_1M_rays_per_s"] = ns / shm;
    k["shadow_1M_speedup"] = sh1 / shm;
    k["camera_rays"] = double(log.camera.size());
    k["shadow_rays"] = double(log.shadow.size());
    // Batched minus single-ray answers (hits / occluded rays found): both should be 0.
    k["hit_diff"] = double(hit_diff);
    k["blocked_diff"] = double(block_diff);
}

// An N-frame orbit of the blog scene through the sequence API, as `orbitrace render --path` runs
// it: render_sequence builds one Renderer, then per frame renders, makes the EXR and writes it
// (half, zip, atomic with fsync; in the background while the next frame renders) into a
// temporary folder. Against: the same N frames, each rendered by Renderer::render alone (on a
// Renderer built beforehand). The two sides take turns being first, pass by pass, so changing
// machine load falls on both alike. Args: width, height, spp.
constexpr int kAnimFrames = 8;

void Animation(benchmark::State& state) {
    std::string dir_template = (fs::temp_directory_path() / "orbitrace_bench_XXXXXX").string();
    if (!mkdtemp(dir_template.data())) {
        state.SkipWithError("cannot create a temporary folder");
        return;
    }
    const fs::path dir = dir_template;
    SequenceSpec spec;
    spec.scene = source_path("scenes/blog_scene.gltf");
    spec.camera = PathFileCamera{source_path("camera_paths/blog_orbit_y.json")};
    spec.frames = "0-" + std::to_string(kAnimFrames - 1);
    spec.output = (dir / "frame_####.exr").string();
    spec.width = int(state.range(0));
    spec.height = int(state.range(1));
    spec.spp = int(state.range(2));
    spec.threads = 0;  // the CLI's default: all cores
    const SequenceJob job = prepare_sequence(spec, [](const std::string&) {});
    const Renderer alone(*job.scene, job.environment);
    double seq_s = 0, build_s = 0, exr_s = 0, seq_render_s = 0, alone_s = 0;
    SequenceCallbacks cb;
    cb.scene_ready = [&](const Renderer&, double seconds) { build_s += seconds; };
    double pass_render_s = 0;
    cb.frame_rendered = [&](int, int, const fs::path&, const RenderStats& stats) { pass_render_s += stats.seconds; };
    std::atomic<bool> cancel{false};  // as the CLI passes its signal flag
    auto sequence = [&] {
        pass_render_s = 0;
        const auto t0 = Clock::now();
        const double build_before = build_s;
        render_sequence(job, ExistingFrames::overwrite, &cancel, cb);
        const double pass_s = seconds_since(t0);
        seq_s += pass_s;
        seq_render_s += pass_render_s;
        exr_s += pass_s - pass_render_s - (build_s - build_before);  // inspecting, writing, waiting for the writer
        return pass_s;
    };
    auto frames_alone = [&] {
        const auto t0 = Clock::now();
        for (int f : job.frames) benchmark::DoNotOptimize(alone.render(job.camera_for(f), job.settings).rgba.data());
        alone_s += seconds_since(t0);
    };
    int64_t pass = 0;
    for (auto _ : state) {
        double pass_s = 0;
        if (pass % 2 == 1) frames_alone();
        pass_s = sequence();
        if (pass % 2 == 0) frames_alone();
        state.SetIterationTime(pass_s);
        ++pass;
    }
    std::error_code ec;
    fs::remove_all(dir, ec);
    const RenderSettings& st = job.settings;
    auto& k = state.counters;
    k["frames"] = kAnimFrames;
    k["width"] = st.width;
    k["height"] = st.height;
    k["spp"] = st.spp;
    k["threads"] = double(tbb::this_task_arena::max_concurrency());
    k["sequence_s"] = seq_s / double(pass);
    k["frames_alone_s"] = alone_s / double(pass);
    k["overhead"] = seq_s / alone_s;  // goal <= 1.02
    k["overhead_without_build"] = (seq_s - build_s) / alone_s;
    k["build_s"] = build_s / double(pass);
    k["exr_s"] = exr_s / double(pass);  // the sequence minus its build and renders: inspecting outputs, writing, waiting
    k["sequence_render_s"] = seq_render_s / double(pass);
    k["render_overhead"] = seq_render_s / alone_s;  // the renders inside the sequence vs alone
}

// TextureFilter/<scene>: the frame rendered with RenderSettings::texture_mips on (the default,
// bounce rays read MIP levels) and off (--texture-filter exact) in alternating pairs, 1 thread;
// per setting the least CPU seconds of its renders (the machine is shared: the least is the
// render that lost the least to other work).
void TextureFilter(benchmark::State& state, const std::string& name) {
    BenchScene& b = bench_scene(name);
    const Renderer& r = renderer_of(b);
    RenderSettings mip = b.settings(1), exact = mip;
    mip.texture_mips = true;
    exact.texture_mips = false;
    double best[2] = {1e30, 1e30}, wall = 0;
    for (auto _ : state) {
        for (int k = 0; k < 2; ++k) {
            const double c0 = process_cpu_seconds();
            const auto t0 = Clock::now();
            benchmark::DoNotOptimize(r.render(b.camera, k == 0 ? mip : exact).rgba.data());
            wall += seconds_since(t0);
            best[k] = std::min(best[k], process_cpu_seconds() - c0);
        }
        state.SetIterationTime(wall);
        wall = 0;
    }
    auto& k = state.counters;
    k["mip_cpu_s"] = best[0];
    k["exact_cpu_s"] = best[1];
    k["exact_over_mip"] = best[1] / best[0];
}

}  // namespace
}  // namespace orbitrace

int main(int argc, char** argv) {
    using namespace orbitrace;
    for (const SceneSpec& s : kScenes) {
        const std::string name = s.name;
        if (name == "textured" && !std::filesystem::exists(source_path(kTexturedScene))) {
            std::fprintf(stderr, "orbitrace_bench: textured scene skipped: %s not found (python3 bench/make_textured_scene.py makes it)\n",
                         kTexturedScene);
            continue;
        }
        benchmark::RegisterBenchmark(("Memory/" + name).c_str(), [name](benchmark::State& st) { Memory(st, name); })
            ->Arg(1)->Arg(2)->ArgName("threads")->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();
        benchmark::RegisterBenchmark(("Build/" + name).c_str(), [name](benchmark::State& st) { Build(st, name); })
            ->Unit(benchmark::kMillisecond)->UseRealTime();
        benchmark::RegisterBenchmark(("Frame/" + name).c_str(), [name](benchmark::State& st) { RenderFrame(st, name); })
            ->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseManualTime();
        benchmark::RegisterBenchmark(("Packets/" + name).c_str(), [name](benchmark::State& st) { Packets(st, name); })
            ->Unit(benchmark::kMillisecond)->UseRealTime();
        benchmark::RegisterBenchmark(("Scaling/" + name).c_str(), [name](benchmark::State& st) { Scaling(st, name); })
            ->Iterations(2)->Unit(benchmark::kMillisecond)->UseManualTime();
        if (name == "textured" || name == "blog")
            benchmark::RegisterBenchmark(("TextureFilter/" + name).c_str(), [name](benchmark::State& st) { TextureFilter(st, name); })
                ->Iterations(3)->Unit(benchmark::kMillisecond)->UseManualTime();
    }
    // A small frame, where the per-frame EXR write weighs most, and the blog frame at 64 spp.
    benchmark::RegisterBenchmark("Animation/blog", [](benchmark::State& st) { Animation(st); })
        ->Args({160, 120, 16})->Iterations(4)->Unit(benchmark::kMillisecond)->UseManualTime();
    benchmark::RegisterBenchmark("Animation/blog", [](benchmark::State& st) { Animation(st); })
        ->Args({256, 192, 64})->Iterations(2)->Unit(benchmark::kMillisecond)->UseManualTime();
    benchmark::AddCustomContext("embree_version", RTC_VERSION_STRING);
    benchmark::AddCustomContext("hardware_threads", std::to_string(std::thread::hardware_concurrency()));
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
