// The denoiser's measurements (issue 17): relMSE = mean of (x - ref)^2 / (ref^2 + 0.01) against
// orbitrace's own 4096-spp render of the same scene at 128x128, of a 16-spp --denoise frame and of
// raw frames at 16, 256 and 1024 spp; and the denoiser's cost in ms per megapixel.
//   build/orbitrace_denoise_bench [--refs DIR] [--threads T] [--size N] [--images DIR] [--quick]
//                                 [--static-hold] [--textured FILE] [denoiser settings]
// --images writes each scene's raw 16-spp, denoised and reference frames there (the README figure).
// --textured adds a textured model of your own (a glTF file anywhere) in a uniform sky of 1.
// --static-hold adds the issue's static-hold measure (8 frames, denoise --temporal 3) on the
// Cornell box. Per scene, stderr tells where the error is (partly covered, emitter, edge pixels).
// The raw 256 / 1024-spp relMSEs are kept beside the references once measured.
// The 4096-spp references take minutes on 2 cores: they are made once into DIR (default
// bench/refs/, gitignored) and read from there afterwards. They use seed 1, the measured frames
// seed 0, so a frame's samples are not a prefix of the reference's.
#include "camera/camera.h"
#include "denoise/denoise.h"
#include "output/frame_output.h"
#include "imageio/diff.h"
#include "imageio/exr.h"
#include "integrator/render.h"
#include "scene/gltf_loader.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <string>
#include <vector>

#include <sys/resource.h>

using namespace orbitrace;
namespace fs = std::filesystem;

namespace {

struct BenchScene {
    std::string name, file;
    vec3 env;        // constant sky radiance
    bool own_camera;  // the file's camera, else one framing the bounds from the front-right-above
};


float mean3(const vec3& v) { return (v.x + v.y + v.z) / 3.0f; }

std::vector<vec3> rgb(const RenderOutput& out) {
    std::vector<vec3> v(out.rgba.size());
    for (size_t i = 0; i < v.size(); ++i) v[i] = vec3(out.rgba[i]);
    return v;
}

void write_rgb(const fs::path& file, const std::vector<vec3>& rgb, int size) {
    ExrImage img;
    img.width = img.height = size;
    ExrLayer main{"", {"R", "G", "B", "A"}, {}};
    for (const vec3& p : rgb) main.pixels.insert(main.pixels.end(), {p.r, p.g, p.b, 1.0f});
    img.layers.push_back(std::move(main));
    write_exr(file, img, ExrPixelType::float32, ExrCompression::zip);
}

// Where the error is: the relMSE summed over four kinds of pixel, each divided by the pixel count
// (so the four add up to the relMSE): partly covered (0 < A < 1, a silhouette against the sky),
// on an emitter (the camera ray saw emission on a surface: a lamp, its edge), at a feature edge (a 4-neighbour of another hit state, a normal turned by more than ~18 degrees,
// or a depth step of over 3 footprints), and the rest.
struct ErrorSplit {
    double partial = 0.0, emitter = 0.0, edge = 0.0, interior = 0.0;
};

ErrorSplit error_split(const RenderOutput& frame, const std::vector<vec3>& x, const std::vector<vec3>& ref) {
    ErrorSplit e;
    const int w = frame.width, h = frame.height;
    for (int y = 0; y < h; ++y)
        for (int xx = 0; xx < w; ++xx) {
            const size_t i = size_t(y) * w + xx;
            double err = 0.0;
            for (int c = 0; c < 3; ++c) {
                const double d = double(x[i][c]) - ref[i][c];
                err += d * d / (double(ref[i][c]) * ref[i][c] + 0.01) / 3.0;
            }
            err /= double(x.size());
            const float a = frame.rgba[i].a;
            if (a > 0.0f && a < 1.0f) {
                e.partial += err;
                continue;
            }
            if (a > 0.0f && glm::dot(frame.emitted[i], vec3(1.0f)) > 0.0f) {
                e.emitter += err;
                continue;
            }
            bool edge = false;
            const int nx[4] = {xx - 1, xx + 1, xx, xx}, ny[4] = {y, y, y - 1, y + 1};
            float step = std::numeric_limits<float>::infinity();
            for (int k = 0; k < 4; ++k) {
                if (nx[k] < 0 || ny[k] < 0 || nx[k] >= w || ny[k] >= h) continue;
                const size_t j = size_t(ny[k]) * w + nx[k];
                if ((frame.rgba[j].a > 0.0f) != (a > 0.0f)) edge = true;
                if (a > 0.0f && frame.rgba[j].a > 0.0f) {
                    if (glm::dot(frame.normal[i], frame.normal[j]) < 0.95f) edge = true;
                    step = std::min(step, glm::length(frame.position[j] - frame.position[i]));
                }
            }
            for (int k = 0; k < 4 && a > 0.0f && std::isfinite(step); ++k) {
                if (nx[k] < 0 || ny[k] < 0 || nx[k] >= w || ny[k] >= h) continue;
                const size_t j = size_t(ny[k]) * w + nx[k];
                if (frame.rgba[j].a > 0.0f && glm::length(frame.position[j] - frame.position[i]) > 3.0f * step) edge = true;
            }
            (edge ? e.edge : e.interior) += err;
        }
    return e;
}

// Per pixel, the relative error |x - ref| / sqrt(ref^2 + 0.01) (channel RMS) times `gain`, as a grey
// image for --images (the error maps: compare the denoised frame's with the raw one's).
std::vector<vec3> error_map(const std::vector<vec3>& x, const std::vector<vec3>& ref, float gain) {
    std::vector<vec3> m(x.size());
    for (size_t i = 0; i < x.size(); ++i) {
        double e = 0.0;
        for (int c = 0; c < 3; ++c) {
            const double d = double(x[i][c]) - ref[i][c];
            e += d * d / (double(ref[i][c]) * ref[i][c] + 0.01) / 3.0;
        }
        m[i] = vec3(gain * float(std::sqrt(e)));
    }
    return m;
}

// The part of the partly covered pixels' relMSE that is the coverage's alone: with the reference's
// coverage c and per-hit radiance S (from its value and the sky's, E, what a sky sample saw), a
// frame that had everything right but its coverage c' would be off by (c' - c)(S - E). No filter
// that keeps each pixel's own coverage gets below this (the sky is not filtered, and the surface
// part is scaled by c'). E is the frame's emitted light over its sky share: right for a sky; on a
// partly covered lamp (emission seen by hits) it is not, so the figure is for the scenes in a sky.
double coverage_floor(const RenderOutput& frame, const std::vector<vec4>& ref, const std::vector<float>& cover) {
    double sum = 0.0;
    for (size_t i = 0; i < ref.size(); ++i) {
        const float a = cover[i], c = ref[i].a;
        // over the pixels partly covered in the frame (the re-estimate also gives some all-hit or
        // all-sky pixels a coverage: DenoiseSettings::coverage_whole; they are not counted here)
        const float raw = frame.rgba[i].a;
        if (!(a > 0.0f && a < 1.0f) || !(raw > 0.0f && raw < 1.0f) || !(c > 0.01f && c < 0.99f)) continue;
        const vec3 sky = frame.emitted[i] / (1.0f - frame.rgba[i].a);
        const vec3 r(ref[i]);
        const vec3 s = (r - (1.0f - c) * sky) / c;
        for (int ch = 0; ch < 3; ++ch) {
            const double d = double(a - c) * (s[ch] - sky[ch]);
            sum += d * d / (double(r[ch]) * r[ch] + 0.01) / 3.0;
        }
    }
    return sum / double(ref.size());
}

// The process's CPU time (every thread's), s: on a machine others load, the wall clock says little.
double cpu_seconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The issue's static-hold measure: 8 frames of 16 spp of the unmoving camera (the noise is keyed on
// the frame), each denoised as `orbitrace denoise --temporal 3` does it (the frame's EXR with its
// layers albedo, normal, position, halves, and frames f-3 ... f+3 of the 8 as neighbours, float
// precision). Prints the mean over pixels and channels of the standard deviation across the 8
// frames, raw and denoised, and every denoised frame's relMSE.
std::string static_hold(const Renderer& renderer, const FrameCamera& cam, const RenderSettings& st, const std::vector<vec3>& ref,
                 double raw256, const DenoiseSettings& ds) {
    constexpr int kFrames = 8, kRadius = 3;
    std::vector<ExrImage> frames;
    std::vector<std::vector<vec3>> raw, den;
    const std::vector<std::string> aovs = {"albedo", "normal", "position", "halves"};
    for (int f = 0; f < kFrames; ++f) {
        FrameCamera c = cam;
        c.frame = f;
        RenderSettings s = st;
        s.spp = 16;
        s.aovs = s.half_buffers = true;
        const RenderOutput out = renderer.render(c, s);
        raw.push_back(rgb(out));
        FrameInfo info;
        info.frame = f;
        info.spp = 16;
        info.pose = cam.pose;
        info.projection = cam.projection;
        frames.push_back(make_frame_exr(out, info, aovs));
    }
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::vector<vec3>> guide;  // each frame's, once, as `orbitrace denoise --temporal` makes them
    for (int f = 0; f < kFrames; ++f) guide.push_back(temporal_guide(frames[size_t(f)], "frame", ds));
    for (int f = 0; f < kFrames; ++f) {
        std::vector<const ExrImage*> neighbours;
        TemporalGuides guides;
        guides.own = &guide[size_t(f)];
        for (int g = std::max(0, f - kRadius); g <= std::min(kFrames - 1, f + kRadius); ++g)
            if (g != f) {
                neighbours.push_back(&frames[size_t(g)]);
                guides.neighbours.push_back(&guide[size_t(g)]);
            }
        const ExrImage clean = denoise_frame_exr(frames[size_t(f)], "frame", ds, neighbours, &guides);
        std::vector<vec3> v(ref.size());
        for (size_t i = 0; i < v.size(); ++i)
            v[i] = vec3(clean.layers[0].pixels[i * 4], clean.layers[0].pixels[i * 4 + 1], clean.layers[0].pixels[i * 4 + 2]);
        den.push_back(std::move(v));
    }
    const double seconds = seconds_since(t0);
    auto mean_std = [&](const std::vector<std::vector<vec3>>& fr) {
        double sum = 0.0;
        for (size_t i = 0; i < ref.size(); ++i)
            for (int c = 0; c < 3; ++c) {
                double m = 0.0, m2 = 0.0;
                for (const auto& x : fr) {
                    m += x[i][c];
                    m2 += double(x[i][c]) * x[i][c];
                }
                m /= kFrames;
                sum += std::sqrt(std::max(0.0, (m2 - kFrames * m * m) / (kFrames - 1)));
            }
        return sum / (3.0 * double(ref.size()));
    };
    const double sd_raw = mean_std(raw), sd_den = mean_std(den);
    std::string text;
    char line[256];
    auto print = [&](const char* format, auto... args) {
        std::snprintf(line, sizeof line, format, args...);
        text += line;
    };
    text = "\nstatic hold, Cornell box, 8 frames of 16 spp, denoise --temporal 3:\n";
    print("mean per-pixel standard deviation across the frames: raw %.5f, denoised %.5f (ratio %.3f, goal <= 0.25)\n",
                sd_raw, sd_den, sd_den / sd_raw);
    double worst = 0.0;
    text += "relMSE of each denoised frame:";
    for (const auto& x : den) {
        const double e = rel_mse(x, ref);
        worst = std::max(worst, e);
        print(" %.5f", e);
    }
    print("\nworst %.5f, raw 256 spp %.5f (goal: worst <= raw 256 spp); %.0f ms per frame\n", worst, raw256,
                1e3 * seconds / kFrames);
    return text;
}

}  // namespace

int main(int argc, char** argv) {
    fs::path refs = fs::path(ORBITRACE_SOURCE_DIR) / "bench/refs", images;
    int threads = 0, size = 128;
    std::string textured;  // --textured FILE: a textured model of your own, rendered in --env 1,1,1 as well
    bool quick = false;
    bool hold = false;  // --static-hold: also the static-hold measure on the Cornell box  // --quick: no 256 / 1024-spp renders (for tuning the denoiser's settings)
    DenoiseSettings ds;
    for (int i = 1; i < argc; i += 2) {
        if (!std::strcmp(argv[i], "--quick") || !std::strcmp(argv[i], "--static-hold")) {
            (argv[i][2] == 'q' ? quick : hold) = true;
            --i;
            continue;
        }
        if (i + 1 >= argc) break;
        if (!std::strcmp(argv[i], "--refs")) refs = argv[i + 1];
        else if (!std::strcmp(argv[i], "--k")) ds.k[0] = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--k-wide")) ds.k[1] = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--k2")) ds.k[2] = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--k3")) ds.k[3] = float(std::atof(argv[i + 1]));
        else if (!std::strncmp(argv[i], "--gate", 6) && argv[i][6] >= '0' && argv[i][6] <= '3' && !argv[i][7])
            ds.gate[size_t(argv[i][6] - '0')] = float(std::atof(argv[i + 1]));
        else if (!std::strncmp(argv[i], "--spatial", 9) && argv[i][9] >= '0' && argv[i][9] <= '3' && !argv[i][10])
            ds.spatial[size_t(argv[i][9] - '0')] = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--select")) ds.selection_radius = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--sure")) ds.sure = std::atoi(argv[i + 1]) != 0;
        else if (!std::strcmp(argv[i], "--combine")) ds.combine = std::atoi(argv[i + 1]) != 0;
        else if (!std::strcmp(argv[i], "--combine-margin")) ds.combine_margin = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--combine-ridge")) ds.combine_ridge = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--raw-factor")) ds.raw_factor = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--one-way")) ds.coverage_one_way = std::atoi(argv[i + 1]) != 0;
        else if (!std::strcmp(argv[i], "--raw")) ds.raw_candidate = std::atoi(argv[i + 1]) != 0;
        else if (!std::strcmp(argv[i], "--cover-demod")) ds.coverage_demodulate = std::atoi(argv[i + 1]) != 0;
        else if (!std::strcmp(argv[i], "--coverage")) ds.coverage_sigma = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--cov-radius")) ds.coverage_radius = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--cov-order")) ds.coverage_order = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--cov-normal")) ds.coverage_normal_sigma = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--cov-gradient")) ds.coverage_gradient_sigma = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--cov-spatial")) ds.coverage_spatial = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--cov-residual")) ds.coverage_residual = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--split-radius")) ds.split_radius = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--split-spatial")) ds.split_spatial = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--split-gap")) ds.split_gap = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--crease-radius")) ds.crease_radius = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--crease-spatial")) ds.crease_spatial = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--crease-blend")) ds.crease_blend = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--crease-cap")) ds.crease_cap = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--emitter-edges")) ds.emitter_edges = std::atoi(argv[i + 1]) != 0;
        else if (!std::strcmp(argv[i], "--cov-corners")) ds.coverage_corners = std::atoi(argv[i + 1]) != 0;
        else if (!std::strcmp(argv[i], "--cov-whole")) ds.coverage_whole = std::atoi(argv[i + 1]) != 0;
        else if (!std::strcmp(argv[i], "--corner-residual")) ds.corner_residual = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--emitter-corners")) ds.emitter_corners = std::atoi(argv[i + 1]) != 0;
        else if (!std::strcmp(argv[i], "--emitter-dark")) ds.emitter_dark = std::atoi(argv[i + 1]) != 0;
        else if (!std::strcmp(argv[i], "--split-order")) ds.split_order = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--window")) ds.window_radius = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--patch")) ds.patch_radius = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--alpha")) ds.alpha = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--plane")) ds.plane_sigma = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--normal")) ds.normal_sigma = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--albedo")) ds.albedo_sigma = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--features")) ds.feature_radius = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--size")) size = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--images")) images = argv[i + 1];
        else if (!std::strcmp(argv[i], "--textured")) textured = argv[i + 1];
        else {
            std::fprintf(stderr, "usage: %s [--refs DIR] [--threads T] [--size N] [--images DIR] [--quick] "
                         "[--textured FILE] [--k K --window R --patch R --alpha A --plane S --normal S --albedo S]\n", argv[0]);
            return 2;
        }
    }
    fs::create_directories(refs);
    if (!images.empty()) fs::create_directories(images);
    const std::string src = ORBITRACE_SOURCE_DIR;
    // DamagedHelmet is not in the repository (and this machine has no copy): NormalTangentTest,
    // textured and normal-mapped, stands in for "a textured model in --env 1,1,1".
    std::vector<BenchScene> scenes = {
        {"cornell_box", src + "/scenes/cornell_box.gltf", vec3(0.0f), true},
        {"blog_scene", src + "/scenes/blog_scene.gltf", vec3(0.0f), true},
        {"NormalTangentTest (env 1,1,1)", src + "/tests/data/models/NormalTangentTest/NormalTangentTest.gltf", vec3(1.0f), false},
    };
    if (!textured.empty()) scenes.push_back({fs::path(textured).stem().string() + " (env 1,1,1)", textured, vec3(1.0f), false});
    std::printf("| scene (%dx%d) | raw 16 spp | **16 spp + denoise** | raw 256 spp | raw 1024 spp | denoise ms/MP |\n", size, size);
    std::printf("|---|---|---|---|---|---|\n");
    double total_ms = 0.0, total_cpu_ms = 0.0, total_mp = 0.0;
    std::string hold_text;
    for (const BenchScene& bs : scenes) {
        LoadOptions opt;
        opt.warn = [](const std::string&) {};
        const Scene scene = load_gltf(bs.file, opt);
        const Environment env = Environment::constant(bs.env);
        const Renderer renderer(scene, env);
        FrameCamera cam;
        cam.projection.width = cam.projection.height = size;
        if (bs.own_camera && !scene.cameras.empty()) {
            cam.pose = scene.cameras[0].pose;
            cam.projection.yfov_rad = scene.cameras[0].yfov_rad;
        } else {
            cam.projection.yfov_rad = radians(40.0);
            const dvec3 c(scene.bounds.centre());
            const dvec3 eye = c + fit_distance(scene.bounds.radius(), cam.projection.yfov_rad, 1.0) *
                                      glm::normalize(dvec3(0.5, 0.35, 1.0));
            cam.pose = {eye, look_at(eye, c, dvec3(0.0, 1.0, 0.0))};
        }
        RenderSettings st;
        st.width = st.height = size;
        st.threads = threads;

        std::string stem = bs.name.substr(0, bs.name.find(' '));
        const fs::path ref_file = refs / (stem + "_" + std::to_string(size) + "_4096spp_seed1.exr");
        std::vector<vec3> ref(size_t(size) * size);
        std::vector<vec4> ref_rgba(ref.size());
        if (fs::exists(ref_file)) {
            const ExrImage img = read_exr(ref_file);
            for (size_t i = 0; i < ref.size(); ++i) {
                const float* px = &img.layers[0].pixels[i * 4];
                ref_rgba[i] = vec4(px[0], px[1], px[2], px[3]);
                ref[i] = vec3(ref_rgba[i]);
            }
        } else {
            std::fprintf(stderr, "rendering the 4096-spp reference %s ...\n", ref_file.c_str());
            RenderSettings rs = st;
            rs.spp = 4096;
            rs.seed = 1;
            const RenderOutput out = renderer.render(cam, rs);
            ref = rgb(out);
            ref_rgba = out.rgba;
            ExrImage img;
            img.width = img.height = size;
            ExrLayer main{"", {"R", "G", "B", "A"}, {}};
            for (const vec4& p : out.rgba) main.pixels.insert(main.pixels.end(), {p.r, p.g, p.b, p.a});
            img.layers.push_back(std::move(main));
            write_exr(ref_file, img, ExrPixelType::float32, ExrCompression::zip);
        }

        RenderSettings s16 = st;
        s16.spp = 16;
        s16.aovs = s16.half_buffers = true;
        RenderOutput frame = renderer.render(cam, s16);
        const double raw16 = rel_mse(rgb(frame), ref);
        const ErrorSplit split_raw = error_split(frame, rgb(frame), ref);
        if (!images.empty()) {
            write_rgb(images / (stem + "_raw16.exr"), rgb(frame), size);
            write_rgb(images / (stem + "_ref.exr"), ref, size);
        }
        ds.threads = threads;
        // The coverage the denoiser gives the partly covered pixels (DenoiseSettings::coverage_radius),
        // against the reference's: mean squared error over the pixels partly covered in both.
        std::vector<float> raw_cover(ref.size());
        for (size_t i = 0; i < ref.size(); ++i) raw_cover[i] = frame.rgba[i].a;
        DenoiseInput cin;
        cin.width = cin.height = size;
        cin.normal = frame.normal;
        cin.coverage = raw_cover;
        cin.emitted = frame.emitted;
        cin.samples = 16.0f;
        const auto tc = std::chrono::steady_clock::now();
        const std::vector<float> cover = refined_coverage(cin, ds);
        const double cover_ms = 1e3 * seconds_since(tc);
        double cover_err[2] = {0.0, 0.0}, cover_bias = 0.0;
        int cover_count = 0;
        for (size_t i = 0; i < ref.size(); ++i) {
            if (!(raw_cover[i] > 0.0f && raw_cover[i] < 1.0f) || !(ref_rgba[i].a > 0.01f && ref_rgba[i].a < 0.99f)) continue;
            cover_err[0] += double(raw_cover[i] - ref_rgba[i].a) * (raw_cover[i] - ref_rgba[i].a);
            cover_err[1] += double(cover[i] - ref_rgba[i].a) * (cover[i] - ref_rgba[i].a);
            cover_bias += double(cover[i] - ref_rgba[i].a);
            ++cover_count;
        }
        const int n_cover = std::max(1, cover_count);
        int whole = 0;  // all-hit / all-sky pixels the re-estimate gave a coverage (coverage_whole)
        double whole_err[2] = {0.0, 0.0};
        for (size_t i = 0; i < ref.size(); ++i) {
            if ((raw_cover[i] > 0.0f && raw_cover[i] < 1.0f) || cover[i] == raw_cover[i]) continue;
            ++whole;
            whole_err[0] += double(raw_cover[i] - ref_rgba[i].a) * (raw_cover[i] - ref_rgba[i].a);
            whole_err[1] += double(cover[i] - ref_rgba[i].a) * (cover[i] - ref_rgba[i].a);
        }
        std::fprintf(stderr, "%s: %d all-hit / all-sky pixels given a coverage by the edge fit: coverage MSE raw %.5f, re-estimated %.5f\n",
                     stem.c_str(), whole, whole_err[0] / std::max(1, whole), whole_err[1] / std::max(1, whole));
        if (!images.empty()) {  // |c - c_ref| x 5 in R for the raw coverage, in G for the re-estimated one
            std::vector<vec3> m(ref.size());
            for (size_t i = 0; i < ref.size(); ++i)
                m[i] = vec3(5.0f * std::abs(raw_cover[i] - ref_rgba[i].a), 5.0f * std::abs(cover[i] - ref_rgba[i].a), 0.2f * ref_rgba[i].a);
            write_rgb(images / (stem + "_cover_err.exr"), m, size);
        }
        std::fprintf(stderr, "%s: coverage of the %d partly covered pixels: MSE raw %.5f, re-estimated %.5f (mean error %+.4f); "
                     "the coverage's own relMSE raw %.6f, re-estimated %.6f; %.1f ms\n", stem.c_str(), cover_count, cover_err[0] / n_cover,
                     cover_err[1] / n_cover, cover_bias / n_cover, coverage_floor(frame, ref_rgba, raw_cover),
                     coverage_floor(frame, ref_rgba, cover), cover_ms);
        const auto t0 = std::chrono::steady_clock::now();
        const double cpu0 = cpu_seconds();
        denoise_render_output(frame, ds);
        const double ms = 1e3 * seconds_since(t0), cpu_ms = 1e3 * (cpu_seconds() - cpu0);
        total_cpu_ms += cpu_ms;
        total_ms += ms;
        total_mp += double(size) * size * 1e-6;
        const double den = rel_mse(rgb(frame), ref);
        const ErrorSplit split_den = error_split(frame, rgb(frame), ref);
        std::fprintf(stderr, "%s: relMSE in partly covered / emitter / edge / other pixels: raw 16 spp %.6f / %.6f / %.6f / %.6f, "
                     "denoised %.6f / %.6f / %.6f / %.6f\n", stem.c_str(), split_raw.partial, split_raw.emitter, split_raw.edge,
                     split_raw.interior, split_den.partial, split_den.emitter, split_den.edge, split_den.interior);
        {  // the pixels the film split between two surfaces (RenderOutput::split), covered: their share
            double e_raw = 0.0, e_den = 0.0;
            int count = 0;
            for (size_t i = 0; i < ref.size(); ++i) {
                if (!(frame.split[i] > 0.0f && frame.split[i] < 1.0f) || frame.rgba[i].a < 1.0f) continue;
                ++count;
                for (int c = 0; c < 3; ++c) {
                    const double r2 = double(ref[i][c]) * ref[i][c] + 0.01, dr = frame.noisy[i][c] - ref[i][c], dd = frame.rgba[i][c] - ref[i][c];
                    e_raw += dr * dr / r2 / 3.0;
                    e_den += dd * dd / r2 / 3.0;
                }
            }
            std::fprintf(stderr, "%s: %d covered pixels split between two surfaces: their relMSE share raw 16 spp %.6f, denoised %.6f\n",
                         stem.c_str(), count, e_raw / double(ref.size()), e_den / double(ref.size()));
            // by the distance (Chebyshev, px) to the nearest split pixel: 1, 2, 3
            double ring[4] = {0, 0, 0, 0};
            int rc[4] = {0, 0, 0, 0};
            for (int y = 0; y < size; ++y)
                for (int x = 0; x < size; ++x) {
                    const size_t i = size_t(y) * size + x;
                    if (frame.split[i] > 0.0f || frame.rgba[i].a < 1.0f) continue;
                    int d = 4;
                    for (int dy = -3; dy <= 3; ++dy)
                        for (int dx = -3; dx <= 3; ++dx) {
                            const int qx = x + dx, qy = y + dy;
                            if (qx < 0 || qy < 0 || qx >= size || qy >= size) continue;
                            const size_t j = size_t(qy) * size + qx;
                            if (frame.split[j] > 0.0f && frame.split[j] < 1.0f && frame.rgba[j].a >= 1.0f) d = std::min(d, std::max(std::abs(dx), std::abs(dy)));
                        }
                    double e = 0.0;
                    for (int c = 0; c < 3; ++c) {
                        const double dd = frame.rgba[i][c] - ref[i][c];
                        e += dd * dd / (double(ref[i][c]) * ref[i][c] + 0.01) / 3.0;
                    }
                    ring[d - 1] += e / double(ref.size());
                    ++rc[d - 1];
                }
            std::fprintf(stderr, "%s: unsplit covered pixels 1 / 2 / 3 / more px from a split one: %d / %d / %d / %d pixels, relMSE share %.6f / %.6f / %.6f / %.6f\n",
                         stem.c_str(), rc[0], rc[1], rc[2], rc[3], ring[0], ring[1], ring[2], ring[3]);
        }
        std::fprintf(stderr, "%s: of the partly covered pixels' relMSE, the coverage's own error is %.6f\n", stem.c_str(),
                     coverage_floor(frame, ref_rgba, raw_cover));
        if (!images.empty()) {
            write_rgb(images / (stem + "_denoised16.exr"), rgb(frame), size);
            write_rgb(images / (stem + "_err_raw16.exr"), error_map(frame.noisy, ref, 5.0f), size);
            write_rgb(images / (stem + "_err_denoised16.exr"), error_map(rgb(frame), ref, 5.0f), size);
            std::vector<vec3> sgn(ref.size());  // the denoised error's sign: too bright in R, too dark in G
            for (size_t i = 0; i < ref.size(); ++i) {
                const float d = mean3(vec3(frame.rgba[i]) - ref[i]) / std::sqrt(mean3(ref[i] * ref[i]) + 0.01f) * 5.0f;
                sgn[i] = vec3(std::max(d, 0.0f), std::max(-d, 0.0f), 0.0f);
            }
            write_rgb(images / (stem + "_err_signed.exr"), sgn, size);
        }
        RenderSettings s256 = st, s1024 = st;
        s256.spp = 256;
        s1024.spp = 1024;
        // The raw frames' relMSE depends only on the scene, the size and the reference: kept beside
        // the reference once measured.
        auto raw = [&](const RenderSettings& s) {
            const fs::path cache = refs / (stem + "_" + std::to_string(size) + "_raw" + std::to_string(s.spp) + "spp_relmse.txt");
            double v = 0.0;
            if (std::ifstream in(cache); in >> v) return v;
            v = rel_mse(rgb(renderer.render(cam, s)), ref);
            std::ofstream(cache) << std::setprecision(17) << v << "\n";
            return v;
        };
        const double raw256 = quick ? 0.0 : raw(s256);
        const double raw1024 = quick ? 0.0 : raw(s1024);
        std::printf("| %s | %.6f | **%.6f** | %.6f | %.6f | %.0f |\n", bs.name.c_str(), raw16, den, raw256, raw1024,
                    ms / (double(size) * size * 1e-6));
        std::fflush(stdout);
        if (hold && stem == "cornell_box") hold_text = static_hold(renderer, cam, st, ref, quick ? 0.0 : raw256, ds);
    }
    std::printf("\ndenoiser: %.0f ms per megapixel (mean over the scenes, %s threads); %.0f ms of CPU time per megapixel\n",
                total_ms / total_mp, threads ? std::to_string(threads).c_str() : "all", total_cpu_ms / total_mp);
    std::printf("%s", hold_text.c_str());
    return 0;
}
