// Issue 23's evaluation: orbitrace's compact in-memory textures against OpenImageIO's
// TextureSystem over tiled, MIP-mapped .tx files made by maketx (the production renderers' answer).
//   build/texture_lookup_bench [DIR] [LOOKUPS]
// DIR holds the images (default bench/data/textured/textures, from bench/make_textured_scene.py;
// the program says so and exits 0 when it is missing). For both, one thread:
//   prepare  compact: decode every image (read_texture_memory; the loader does this concurrently)
//            tx:      maketx every image into DIR/../tx (ImageBufAlgo::make_texture), once; later
//                     runs find them (the cache beside the scene the issue suggests)
//   memory   compact: texel bytes held; tx: the ImageCache's memory after the lookups
//   lookups  bilinear lookups at the finest level, N uniformly random (texture, u, v) (bounce rays:
//            incoherent) and N along rows of one texture at a time (camera rays: coherent);
//            ns per lookup
// Prints one markdown table.
#include "imageio/texture_image.h"
#include "scene/texture.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imagecache.h>
#include <OpenImageIO/texture.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace orbitrace;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Lookup {
    uint32_t texture;
    float u, v;
};

std::vector<Lookup> incoherent(size_t n, size_t textures) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<Lookup> out(n);
    for (Lookup& l : out) l = {uint32_t(rng() % textures), u(rng), u(rng)};
    return out;
}

// Rows of 256 steps of 1/2048 across one texture, then the next texture.
std::vector<Lookup> coherent(size_t n, size_t textures) {
    std::vector<Lookup> out(n);
    for (size_t i = 0; i < n; ++i) {
        const size_t row = i / 256, t = (row / 64) % textures;
        out[i] = {uint32_t(t), 0.1f + float(i % 256) / 2048.0f, 0.1f + float(row % 64) / 2048.0f};
    }
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    const fs::path dir = argc > 1 ? fs::path(argv[1]) : fs::path(ORBITRACE_SOURCE_DIR) / "bench/data/textured/textures";
    const size_t n = argc > 2 ? size_t(std::stoul(argv[2])) : size_t(4) << 20;
    std::vector<fs::path> files;
    if (fs::is_directory(dir))
        for (const auto& e : fs::directory_iterator(dir))
            if (e.path().extension() == ".jpg" || e.path().extension() == ".png") files.push_back(e.path());
    if (files.empty()) {
        std::fprintf(stderr, "texture_lookup_bench: skipped: no images in %s (python3 bench/make_textured_scene.py makes them)\n",
                     dir.c_str());
        return 0;
    }
    std::sort(files.begin(), files.end());

    // Compact textures.
    auto t0 = std::chrono::steady_clock::now();
    std::vector<Texture> compact;
    size_t compact_bytes = 0, texels = 0;
    for (const fs::path& f : files) {
        std::ifstream in(f, std::ios::binary);
        const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        const TextureImage img = read_texture_memory(bytes, f.string());
        Texture t;
        t.width = img.width;
        t.height = img.height;
        if (img.rgba8) t.rgba8 = make_tiled_rgba8(img.rgba8.get(), img.width, img.height);
        t.rgba32f = img.rgba32f;
        t.srgb = img.rgba8 != nullptr;
        compact_bytes += t.texel_bytes();
        texels += size_t(t.width) * size_t(t.height);
        compact.push_back(std::move(t));
    }
    const double compact_prepare = seconds_since(t0);

    // maketx, once.
    const fs::path tx_dir = dir.parent_path() / "tx";
    fs::create_directories(tx_dir);
    std::vector<OIIO::ustring> tx;
    t0 = std::chrono::steady_clock::now();
    int made = 0;
    for (const fs::path& f : files) {
        const fs::path out = tx_dir / (f.stem().string() + ".tx");
        if (!fs::exists(out)) {
            OIIO::ImageSpec config;
            config.attribute("maketx:filtername", "box");
            OIIO::ImageBuf src(f.string());
            if (!OIIO::ImageBufAlgo::make_texture(OIIO::ImageBufAlgo::MakeTxTexture, src, out.string(), config)) {
                std::fprintf(stderr, "texture_lookup_bench: maketx %s failed: %s\n", f.c_str(), OIIO::geterror().c_str());
                return 1;
            }
            ++made;
        }
        tx.emplace_back(out.string());
    }
    const double tx_prepare = seconds_since(t0);

    OIIO::TextureSystem* ts = OIIO::TextureSystem::create(false);
    OIIO::TextureSystem::Perthread* thread = ts->get_perthread_info();
    std::vector<OIIO::TextureSystem::TextureHandle*> handles;
    for (const OIIO::ustring& f : tx) handles.push_back(ts->get_texture_handle(f, thread));
    OIIO::TextureOpt opt;
    opt.interpmode = OIIO::TextureOpt::InterpBilinear;
    opt.mipmode = OIIO::TextureOpt::MipModeNoMIP;

    std::printf("| %zu images, %.1f M texels | prepare s | memory MB | incoherent ns/lookup | coherent ns/lookup |\n", files.size(),
                double(texels) * 1e-6);
    std::printf("|---|---|---|---|---|\n");
    float sink = 0.0f;
    double ns[2][2] = {};
    for (int pattern = 0; pattern < 2; ++pattern) {
        const std::vector<Lookup> look = pattern == 0 ? incoherent(n, files.size()) : coherent(n, files.size());
        auto c0 = std::chrono::steady_clock::now();
        for (const Lookup& l : look) sink += compact[l.texture].sample(vec2(l.u, l.v)).g;
        ns[0][pattern] = seconds_since(c0) * 1e9 / double(n);
        c0 = std::chrono::steady_clock::now();
        for (const Lookup& l : look) {
            float rgba[4];
            ts->texture(handles[l.texture], thread, opt, l.u, l.v, 0, 0, 0, 0, 4, rgba);
            sink += rgba[1];
        }
        ns[1][pattern] = seconds_since(c0) * 1e9 / double(n);
    }
    size_t cache_bytes = 0;
    ts->imagecache()->getattribute("stat:cache_memory_used", OIIO::TypeDesc::INT64, &cache_bytes);
    std::printf("| compact in memory (8-bit, sRGB table) | %.2f (decode, 1 thread) | %.0f | %.1f | %.1f |\n", compact_prepare,
                double(compact_bytes) / (1 << 20), ns[0][0], ns[0][1]);
    std::printf("| OIIO TextureSystem, .tx (cache %s) | %.2f (maketx of %d) | %.0f (cache) | %.1f | %.1f |\n", "default 256 MB",
                tx_prepare, made, double(cache_bytes) / (1 << 20), ns[1][0], ns[1][1]);
    std::fprintf(stderr, "(checksum %g)\n", double(sink));
    OIIO::TextureSystem::destroy(ts);
    return 0;
}
