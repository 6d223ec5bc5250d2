// The denoiser's measurements (issue 17): relMSE = mean of (x - ref)^2 / (ref^2 + 0.01) against
// orbitrace's own 4096-spp render of the same scene at 128x128, of a 16-spp --denoise frame and of
// raw frames at 16, 256 and 1024 spp; and the denoiser's cost in ms per megapixel.
//   build/orbitrace_denoise_bench [--refs DIR] [--threads T] [--size N] [--images DIR]
// --images writes each scene's raw 16-spp, denoised and reference frames there (the README figure).
// The 4096-spp references take minutes on 2 cores: they are made once into DIR (default
// bench/refs/, gitignored) and read from there afterwards. They use seed 1, the measured frames
// seed 0, so a frame's samples are not a prefix of the reference's.
#include "camera/camera.h"
#include "denoise/denoise.h"
#include "imageio/diff.h"
#include "imageio/exr.h"
#include "integrator/render.h"
#include "scene/gltf_loader.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

using namespace orbitrace;
namespace fs = std::filesystem;

namespace {

struct BenchScene {
    std::string name, file;
    vec3 env;        // constant sky radiance
    bool own_camera;  // the file's camera, else one framing the bounds from the front-right-above
};

// The issue's measure, (x - ref)^2 / (ref^2 + 0.01), as `orbitrace diff` computes it.
double rel_mse(const std::vector<vec3>& x, const std::vector<vec3>& ref) {
    auto image = [](const std::vector<vec3>& v) {
        Image im{int(v.size()), 1, 3, {}};
        im.pixels.reserve(v.size() * 3);
        for (const vec3& p : v) im.pixels.insert(im.pixels.end(), {p.x, p.y, p.z});
        return im;
    };
    return compare_images(image(x), image(ref), 0.0).relmse;
}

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

double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

int main(int argc, char** argv) {
    fs::path refs = fs::path(ORBITRACE_SOURCE_DIR) / "bench/refs", images;
    int threads = 0, size = 128;
    bool quick = false;  // --quick: no 256 / 1024-spp renders (for tuning the denoiser's settings)
    DenoiseSettings ds;
    for (int i = 1; i < argc; i += 2) {
        if (!std::strcmp(argv[i], "--quick")) {
            quick = true;
            --i;
            continue;
        }
        if (i + 1 >= argc) break;
        if (!std::strcmp(argv[i], "--refs")) refs = argv[i + 1];
        else if (!std::strcmp(argv[i], "--k")) ds.k[0] = float(std::atof(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--k-wide")) ds.k[1] = float(std::atof(argv[i + 1]));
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
        else {
            std::fprintf(stderr, "usage: %s [--refs DIR] [--threads T] [--size N] [--images DIR] [--quick] "
                         "[--k K --window R --patch R --alpha A --plane S --normal S --albedo S]\n", argv[0]);
            return 2;
        }
    }
    fs::create_directories(refs);
    if (!images.empty()) fs::create_directories(images);
    const std::string src = ORBITRACE_SOURCE_DIR;
    // DamagedHelmet is not in the repository (and this machine has no copy): NormalTangentTest,
    // textured and normal-mapped, stands in for "a textured model in --env 1,1,1".
    const std::vector<BenchScene> scenes = {
        {"cornell_box", src + "/scenes/cornell_box.gltf", vec3(0.0f), true},
        {"blog_scene", src + "/scenes/blog_scene.gltf", vec3(0.0f), true},
        {"NormalTangentTest (env 1,1,1)", src + "/tests/data/models/NormalTangentTest/NormalTangentTest.gltf", vec3(1.0f), false},
    };
    std::printf("| scene (%dx%d) | raw 16 spp | **16 spp + denoise** | raw 256 spp | raw 1024 spp | denoise ms/MP |\n", size, size);
    std::printf("|---|---|---|---|---|---|\n");
    double total_ms = 0.0, total_mp = 0.0;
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
        if (fs::exists(ref_file)) {
            const ExrImage img = read_exr(ref_file);
            for (size_t i = 0; i < ref.size(); ++i)
                ref[i] = vec3(img.layers[0].pixels[i * 4], img.layers[0].pixels[i * 4 + 1], img.layers[0].pixels[i * 4 + 2]);
        } else {
            std::fprintf(stderr, "rendering the 4096-spp reference %s ...\n", ref_file.c_str());
            RenderSettings rs = st;
            rs.spp = 4096;
            rs.seed = 1;
            const RenderOutput out = renderer.render(cam, rs);
            ref = rgb(out);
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
        if (!images.empty()) {
            write_rgb(images / (stem + "_raw16.exr"), rgb(frame), size);
            write_rgb(images / (stem + "_ref.exr"), ref, size);
        }
        ds.threads = threads;
        const auto t0 = std::chrono::steady_clock::now();
        denoise_render_output(frame, ds);
        const double ms = 1e3 * seconds_since(t0);
        total_ms += ms;
        total_mp += double(size) * size * 1e-6;
        const double den = rel_mse(rgb(frame), ref);
        if (!images.empty()) write_rgb(images / (stem + "_denoised16.exr"), rgb(frame), size);
        RenderSettings s256 = st, s1024 = st;
        s256.spp = 256;
        s1024.spp = 1024;
        const double raw256 = quick ? 0.0 : rel_mse(rgb(renderer.render(cam, s256)), ref);
        const double raw1024 = quick ? 0.0 : rel_mse(rgb(renderer.render(cam, s1024)), ref);
        std::printf("| %s | %.5f | **%.5f** | %.5f | %.5f | %.0f |\n", bs.name.c_str(), raw16, den, raw256, raw1024,
                    ms / (double(size) * size * 1e-6));
        std::fflush(stdout);
    }
    std::printf("\ndenoiser: %.0f ms per megapixel (mean over the scenes, %s threads)\n", total_ms / total_mp,
                threads ? std::to_string(threads).c_str() : "all");
    return 0;
}
