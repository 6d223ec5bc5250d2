// The denoiser (renderer/denoise): it beats raw renders at 4x the samples on the Cornell box,
// keeps depth edges and albedo texture, is bit-identical for any thread count; and what it needs
// from the renderer (half-buffers, --seed-mode fixed) changes nothing it should not.
#include "cli/cli_util.h"
#include "core/sampler.h"
#include "denoise/denoise.h"
#include "imageio/exr.h"
#include "output/frame_output.h"
#include "integrator/render_util.h"

#include <fstream>

#include <cstring>
#include <limits>

namespace orbitrace::test {

namespace {

std::vector<vec3> rgb(const RenderOutput& out) { return test::rgb_of(out); }

RenderOutput render_cornell(int spp, bool for_denoise, uint32_t seed = 0) {
    static const Scene scene = load_quiet(source_path("scenes/cornell_box.gltf"));
    static const Environment env = Environment::constant(vec3(0.0f));
    static const Renderer renderer(scene, env);
    RenderSettings s = settings(64, 64, spp);
    s.seed = seed;
    s.aovs = s.half_buffers = for_denoise;
    return renderer.render(scene_camera(scene, 64, 64), s);
}

// A frame whose two half-buffers are the same `half` (noise-free: only the outline's sampling is
// under test), with its features, coverage and emitted light; `samples` per pixel (0: unknown).
DenoiseInput outline_frame(int w, int h, const std::vector<vec3>& half, const std::vector<vec3>& albedo,
                           const std::vector<vec3>& normal, const std::vector<vec3>& position,
                           const std::vector<float>& coverage, const std::vector<vec3>& emitted, float samples) {
    DenoiseInput in;
    in.width = w;
    in.height = h;
    in.half[0] = in.half[1] = half;
    in.albedo = albedo;
    in.normal = normal;
    in.position = position;
    in.coverage = coverage;
    in.emitted = emitted;
    in.samples = samples;
    return in;
}

// A deterministic noise factor with mean 1: uniform in [1 - a, 1 + a].
float noise(uint32_t i, uint32_t salt, float a) { return 1.0f + a * (2.0f * to_unit_float(hash_combine(salt, i)) - 1.0f); }

// A synthetic frame seen straight on (normals towards the camera, +Z), positions one footprint
// (0.01) apart: `depth(x, y)` and `albedo(x, y)` give the scene, `irradiance` the demodulated
// light, and each half-buffer gets its own noise of relative amplitude `a`.
struct SyntheticFrame {
    int w = 48, h = 48;
    std::vector<vec3> half[2], albedo, normal, position, truth;
    std::vector<float> coverage;
    template <class Depth, class Albedo, class Light>
    SyntheticFrame(Depth depth, Albedo alb, Light irradiance, float a) {
        const size_t n = size_t(w) * h;
        for (auto& v : half) v.resize(n);
        albedo.resize(n);
        normal.assign(n, vec3(0.0f, 0.0f, 1.0f));
        position.resize(n);
        truth.resize(n);
        coverage.assign(n, 1.0f);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const size_t i = size_t(y) * w + x;
                const float z = depth(x, y);
                position[i] = vec3(0.01f * x * z, -0.01f * y * z, -z);
                albedo[i] = vec3(alb(x, y));
                truth[i] = albedo[i] * irradiance(x, y);
                for (int k = 0; k < 2; ++k) half[k][i] = truth[i] * noise(uint32_t(i), 17u + uint32_t(k), a);
            }
    }
    DenoiseInput input() const {
        DenoiseInput in;
        in.width = w;
        in.height = h;
        in.half[0] = half[0];
        in.half[1] = half[1];
        in.albedo = albedo;
        in.normal = normal;
        in.position = position;
        in.coverage = coverage;
        return in;
    }
    std::vector<vec3> noisy() const {
        std::vector<vec3> v(truth.size());
        for (size_t i = 0; i < v.size(); ++i) v[i] = 0.5f * (half[0][i] + half[1][i]);
        return v;
    }
};

// How many of pixel i's (x, y) 16 stratified jittered samples (4x4 strata, as the film's sampler
// lays them out) fall where inside(px, py) holds.
template <class Inside>
int stratified_hits(size_t i, int x, int y, const Inside& inside) {
    int hits = 0;
    for (int k = 0; k < 16; ++k) {
        const float jx = to_unit_float(hash_combine(uint32_t(i), uint32_t(2 * k))), jy = to_unit_float(hash_combine(uint32_t(i), uint32_t(2 * k + 1)));
        hits += inside(float(x) + (float(k % 4) + jx) / 4.0f, float(y) + (float(k / 4) + jy) / 4.0f);
    }
    return hits;
}

}  // namespace

TEST(Denoise, CornellAt16sppBeatsRawAt64spp) {
    // The reference: orbitrace at 4096 spp, seed 1 (another sample pattern than the frames
    // measured), 64x64, tests/data/denoise/README.md says how it was made.
    const ExrImage ref_img = read_exr(source_path("tests/data/denoise/cornell_64_4096spp.exr"));
    ASSERT_EQ(ref_img.width, 64);
    std::vector<vec3> ref(64 * 64);
    const ExrLayer& main = ref_img.layers.at(0);
    for (size_t i = 0; i < ref.size(); ++i) ref[i] = vec3(main.pixels[i * 4], main.pixels[i * 4 + 1], main.pixels[i * 4 + 2]);

    RenderOutput low = render_cornell(16, true);
    const double raw16 = rel_mse(rgb(low), ref);
    denoise_render_output(low);
    const double denoised = rel_mse(rgb(low), ref);
    const double raw64 = rel_mse(rgb(render_cornell(64, false)), ref);
    RecordProperty("relmse_raw16", std::to_string(raw16));
    RecordProperty("relmse_denoised16", std::to_string(denoised));
    RecordProperty("relmse_raw64", std::to_string(raw64));
    std::printf("relMSE: raw 16 spp %.5f, denoised 16 spp %.5f, raw 64 spp %.5f\n", raw16, denoised, raw64);
    EXPECT_LT(denoised, raw64);
    // The noisy layer is the raw beauty, untouched.
    EXPECT_DOUBLE_EQ(rel_mse(low.noisy, ref), raw16);
}

TEST(Denoise, CombiningTheCandidatesBeatsChoosingOne) {
    // The Cornell box at 16 spp, three sample patterns, against the 4096-spp reference: per pixel
    // the convex combination of the candidate filters (DenoiseSettings::combine) has a lower
    // relMSE than the one candidate the cross-half error chooses, summed over the three frames.
    const ExrImage ref_img = read_exr(source_path("tests/data/denoise/cornell_64_4096spp.exr"));
    std::vector<vec3> ref(64 * 64);
    const ExrLayer& main = ref_img.layers.at(0);
    for (size_t i = 0; i < ref.size(); ++i) ref[i] = vec3(main.pixels[i * 4], main.pixels[i * 4 + 1], main.pixels[i * 4 + 2]);
    DenoiseSettings chosen;
    chosen.combine = false;
    double combined_sum = 0.0, chosen_sum = 0.0;
    for (const uint32_t seed : {0u, 7u, 11u}) {
        const RenderOutput frame = render_cornell(16, true, seed);
        RenderOutput a = frame, b = frame;
        denoise_render_output(a);
        denoise_render_output(b, chosen);
        const double ea = rel_mse(rgb(a), ref), eb = rel_mse(rgb(b), ref);
        std::printf("seed %u: relMSE combined %.6f, one candidate chosen %.6f\n", seed, ea, eb);
        combined_sum += ea;
        chosen_sum += eb;
    }
    EXPECT_LT(combined_sum, chosen_sum);
}

TEST(Denoise, KeepsDepthEdges) {
    // Left half a near wall (depth 1) lit at 1, right half a far wall (depth 3) lit at 0.1, same
    // albedo and normal: only position tells them apart. Heavy noise (+-60 %).
    const SyntheticFrame f([](int x, int) { return x < 24 ? 1.0f : 3.0f; }, [](int, int) { return 0.5f; },
                           [](int x, int) { return x < 24 ? 1.0f : 0.1f; }, 0.6f);
    const std::vector<vec3> out = denoise(f.input());
    // The columns either side of the edge keep their own side's value: a blur across would mix
    // them (the far column would read several times its value, the near one about half). Per
    // pixel within the residual noise; per column, averaged over 32 rows, within 10 % (the
    // residual noise is correlated along a column: measured 1-8 %).
    for (int x : {22, 23, 24, 25}) {
        double mean_ratio = 0.0;
        for (int y = 8; y < 40; ++y) {
            const size_t i = size_t(y) * 48 + x;
            EXPECT_NEAR(out[i].x / f.truth[i].x, 1.0, 0.35) << "pixel " << x << "," << y;
            mean_ratio += out[i].x / f.truth[i].x / 32.0;
        }
        EXPECT_NEAR(mean_ratio, 1.0, 0.1) << "column " << x;
    }
    EXPECT_LT(rel_mse(out, f.truth), 0.1 * rel_mse(f.noisy(), f.truth));
}

TEST(Denoise, KeepsNormalCreases) {
    // A crease: two walls at the same depth whose normals differ by 90 degrees, lit 1 and 0.2.
    SyntheticFrame f([](int, int) { return 1.0f; }, [](int, int) { return 0.5f; },
                     [](int x, int) { return x < 24 ? 1.0f : 0.2f; }, 0.6f);
    for (int y = 0; y < 48; ++y)
        for (int x = 24; x < 48; ++x) f.normal[size_t(y) * 48 + x] = vec3(1.0f, 0.0f, 0.0f);
    const std::vector<vec3> out = denoise(f.input());
    for (int y = 8; y < 40; ++y)
        for (int x : {23, 24}) {
            const size_t i = size_t(y) * 48 + x;
            EXPECT_NEAR(out[i].x / f.truth[i].x, 1.0, 0.15) << "pixel " << x << "," << y;
        }
}

TEST(Denoise, KeepsAlbedoTextureSharp) {
    // A 1-pixel checker of albedo 0.1 / 0.9 under smooth light with +-60 % noise: demodulated,
    // filtered and remodulated, every texel keeps its own brightness (a filter on the beauty
    // alone would wash the checker out to its mean).
    const SyntheticFrame f([](int, int) { return 1.0f; }, [](int x, int y) { return (x + y) % 2 ? 0.9f : 0.1f; },
                           [](int x, int) { return 0.5f + 0.01f * float(x); }, 0.6f);
    const std::vector<vec3> out = denoise(f.input());
    double worst = 0.0, dark = 0.0, bright = 0.0;
    for (size_t i = 0; i < out.size(); ++i) {
        const double ratio = double(out[i].x) / f.truth[i].x;
        worst = std::max(worst, std::abs(ratio - 1.0));
        (f.albedo[i].x < 0.5f ? dark : bright) += ratio / (0.5 * double(out.size()));
    }
    EXPECT_LT(worst, 0.35);
    // The texels keep their contrast on average (a wash-out would read dark ~5x too bright).
    EXPECT_NEAR(dark, 1.0, 0.03);
    EXPECT_NEAR(bright, 1.0, 0.03);
    EXPECT_LT(rel_mse(out, f.truth), 0.1 * rel_mse(f.noisy(), f.truth));
}

TEST(Denoise, PerPixelSelectionRejectsAFilterThatDoesNotFilter) {
    // Smooth light under +-60 % noise. Beside the default filter, a candidate whose spatial kernel
    // (0.3 px) gives every neighbour almost no weight leaves the noise: the cross-half selection
    // must find that out nearly everywhere (a random choice would leave half the pixels raw, about
    // 40 times the error of the filtered frame).
    const SyntheticFrame f([](int, int) { return 1.0f; }, [](int, int) { return 0.5f; },
                           [](int x, int y) { return 0.3f + 0.01f * float(x) + 0.005f * float(y); }, 0.6f);
    DenoiseSettings one, with_useless, useless_alone;
    one.k = {0.45f, 0.0f, 0.0f, 0.0f};
    with_useless.k = {0.45f, 0.45f, 0.0f, 0.0f};
    with_useless.spatial = {0.0f, 0.3f, 0.0f, 0.0f};
    useless_alone.k = {0.45f, 0.0f, 0.0f, 0.0f};
    useless_alone.spatial = {0.3f, 0.0f, 0.0f, 0.0f};
    const double good = rel_mse(denoise(f.input(), one), f.truth), both = rel_mse(denoise(f.input(), with_useless), f.truth),
                 bad = rel_mse(denoise(f.input(), useless_alone), f.truth);
    std::printf("relMSE: filtered %.6f, filtered or not per pixel %.6f, not filtered %.6f\n", good, both, bad);
    EXPECT_GT(bad, 20.0 * good);  // the useless candidate is useless
    EXPECT_LT(both, 1.2 * good);  // and the selection keeps it out
}

TEST(Denoise, PartlyCoveredEdgeAgainstASkyIsFilteredWithoutBias) {
    // A silhouette against a constant sky of 1: the left half is sky, the right a surface of albedo
    // 0.5 under light 1, and column 24 between them is partly covered, its coverage anywhere in
    // [0.1, 0.9] from row to row (a curved outline), its reflected half-buffers the coverage times
    // the surface's radiance with +-60 % noise, its emitted part the sky's share. Divided by its
    // coverage, its reflected light is the surface's: it is filtered with its covered neighbours,
    // and multiplied back, without bias. (Its patches hold sky on one side, so NL-means finds
    // its like mostly along the column: the error falls to about a fifth, not a tenth.)
    SyntheticFrame f([](int, int) { return 1.0f; }, [](int, int) { return 0.5f; }, [](int, int) { return 1.0f; }, 0.6f);
    std::vector<vec3> emitted(f.truth.size(), vec3(0.0f));
    for (int y = 0; y < f.h; ++y)
        for (int x = 0; x <= 24; ++x) {
            const size_t i = size_t(y) * f.w + x;
            const float c = x < 24 ? 0.0f : 0.1f + 0.8f * to_unit_float(hash_combine(99u, uint32_t(y)));
            f.coverage[i] = c;
            const vec3 surface = f.truth[i];
            for (auto& half : f.half) half[i] *= c;
            if (c == 0.0f) f.albedo[i] = f.normal[i] = f.position[i] = vec3(0.0f);
            emitted[i] = vec3(1.0f - c);
            f.truth[i] = c * surface + emitted[i];
        }
    DenoiseInput in = f.input();
    in.emitted = emitted;
    const std::vector<vec3> out = denoise(in);
    double raw_err = 0.0, err = 0.0, bias = 0.0;
    for (int y = 8; y < 40; ++y) {
        const size_t i = size_t(y) * f.w + 24;
        const double raw = 0.5 * double(f.half[0][i].x + f.half[1][i].x) + emitted[i].x;
        raw_err += (raw - f.truth[i].x) * (raw - f.truth[i].x);
        err += double(out[i].x - f.truth[i].x) * (out[i].x - f.truth[i].x);
        bias += double(out[i].x - f.truth[i].x) / 32.0;
        EXPECT_NEAR(out[i].x, f.truth[i].x, 0.1) << "row " << y;  // the raw error is up to 0.16
    }
    std::printf("partly covered column: squared error raw %.5f, denoised %.5f; mean error %.5f\n", raw_err, err, bias);
    EXPECT_LT(err, 0.3 * raw_err);  // measured 0.22 (0.37 with coverage_demodulate off)
    EXPECT_NEAR(bias, 0.0, 0.02);   // measured -0.009: about 1.5 standard errors of the mean
    // The sky stays exactly the sky.
    for (int y = 0; y < f.h; ++y) EXPECT_EQ(out[size_t(y) * f.w + 10], vec3(1.0f));
    // Coverages that jump from row to row (exact here) are no straight edge: where three rows
    // happen to line up, the edge fit (which needs the samples per pixel) takes them for a slanted
    // edge and moves them (measured: 25 of 48, by 0.08 rms, a 16-spp coverage's own noise);
    // elsewhere it leaves them. It must not go wild: the squared change is 0.07 of their spread.
    in.samples = 16.0f;
    const std::vector<float> fitted = refined_coverage(in);
    int changed = 0;
    double moved = 0.0, spread = 0.0;
    for (int y = 0; y < f.h; ++y) {
        const size_t i = size_t(y) * f.w + 24;
        changed += fitted[i] != f.coverage[i];
        moved += double(fitted[i] - f.coverage[i]) * (fitted[i] - f.coverage[i]);
        spread += double(f.coverage[i] - 0.5f) * (f.coverage[i] - 0.5f);
    }
    std::printf("partly covered column, samples 16: %d of %d coverages refitted, squared change %.4f (spread %.4f)\n", changed,
                f.h, moved, spread);
    EXPECT_LT(moved, 0.1 * spread);
}

TEST(Denoise, StraightOutlineAgainstASkyGetsItsCoverageFromTheEdgeFit) {
    // A straight edge at 25 degrees across a 48x48 frame, a surface (albedo 0.5 under light 1) on
    // one side and a constant sky of 1 on the other, each pixel's coverage counted from 16
    // stratified samples (4x4 strata, jittered, as the renderer's box filter takes them) and its
    // truth from 256x256 regular ones. The reflected light is exactly the counted coverage times
    // the surface's and the emitted the sky's share, so all the error is the coverage's: the
    // straight-edge fit over each 3x3 cuts it (measured: MSE 0.39 of the raw, mean error +0.003),
    // and the denoised pixels' squared error with it; with DenoiseInput::samples 0 it is off.
    constexpr int w = 48, h = 48, n = w * h;
    const float ca = std::cos(0.436f), sa = std::sin(0.436f), offset = 0.37f;  // covered: ca x + sa y > t
    const float t = ca * 24.0f + sa * 24.0f + offset;
    auto covered = [&](float x, float y) { return ca * x + sa * y > t; };
    std::vector<vec3> half(n), albedo(n, vec3(0.0f)), normal(n, vec3(0.0f)), position(n, vec3(0.0f)), emitted(n), truth(n);
    std::vector<float> coverage(n), true_coverage(n);
    const vec3 surface(0.25f), sky(1.0f);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            const int hits = stratified_hits(i, x, y, covered);
            int exact = 0;
            const float d = ca * (float(x) + 0.5f) + sa * (float(y) + 0.5f) - t;
            if (std::abs(d) < 1.0f)
                for (int sy = 0; sy < 256; ++sy)
                    for (int sx = 0; sx < 256; ++sx) exact += covered(float(x) + (float(sx) + 0.5f) / 256.0f, float(y) + (float(sy) + 0.5f) / 256.0f);
            else exact = d > 0.0f ? 65536 : 0;
            coverage[i] = float(hits) / 16.0f;
            true_coverage[i] = float(exact) / 65536.0f;
            if (hits > 0) {
                albedo[i] = vec3(0.5f);
                normal[i] = vec3(0.0f, 0.0f, 1.0f);
                position[i] = vec3(0.01f * float(x), -0.01f * float(y), -1.0f);
            }
            half[i] = coverage[i] * surface;
            emitted[i] = (1.0f - coverage[i]) * sky;
            truth[i] = true_coverage[i] * surface + (1.0f - true_coverage[i]) * sky;
        }
    DenoiseInput in = outline_frame(w, h, half, albedo, normal, position, coverage, emitted, 0.0f);
    EXPECT_EQ(refined_coverage(in), coverage);  // samples unknown: the coverage is taken as it is
    in.samples = 16.0f;
    const std::vector<float> fitted = refined_coverage(in);
    const std::vector<vec3> out = denoise(in);
    double raw_err = 0.0, fit_err = 0.0, bias = 0.0, raw_px = 0.0, den_px = 0.0;
    int count = 0;
    for (int y = 2; y < h - 2; ++y)
        for (int x = 2; x < w - 2; ++x) {
            const size_t i = size_t(y) * w + x;
            if (!(coverage[i] > 0.0f && coverage[i] < 1.0f)) continue;
            raw_err += double(coverage[i] - true_coverage[i]) * (coverage[i] - true_coverage[i]);
            fit_err += double(fitted[i] - true_coverage[i]) * (fitted[i] - true_coverage[i]);
            bias += double(fitted[i] - true_coverage[i]);
            const vec3 raw = half[i] + emitted[i];
            raw_px += double(raw.x - truth[i].x) * (raw.x - truth[i].x);
            den_px += double(out[i].x - truth[i].x) * (out[i].x - truth[i].x);
            ++count;
        }
    ASSERT_GT(count, 40);
    bias /= count;
    std::printf("straight outline, %d partly covered pixels: coverage MSE raw %.5f, fitted %.5f, mean error %+.4f; "
                "pixel squared error raw %.5f, denoised %.5f\n", count, raw_err / count, fit_err / count, bias, raw_px, den_px);
    EXPECT_LT(fit_err, 0.6 * raw_err);
    EXPECT_NEAR(bias, 0.0, 0.01);
    EXPECT_LT(den_px, 0.6 * raw_px);
    // The pixels beside the outline whose 16 samples all hit or all missed while the edge crosses
    // them (DenoiseSettings::coverage_whole): fitted too, the sky's light from the sky beside them,
    // the surface's from the surface beside them.
    DenoiseSettings no_whole;
    no_whole.coverage_whole = false;
    const std::vector<vec3> out_partial_only = denoise(in, no_whole);
    double whole_px = 0.0, whole_kept_px = 0.0;
    int whole_count = 0;
    for (int y = 2; y < h - 2; ++y)
        for (int x = 2; x < w - 2; ++x) {
            const size_t i = size_t(y) * w + x;
            if ((coverage[i] > 0.0f && coverage[i] < 1.0f) || !(true_coverage[i] > 0.0f && true_coverage[i] < 1.0f)) continue;
            whole_px += double(out[i].x - truth[i].x) * (out[i].x - truth[i].x);
            whole_kept_px += double(out_partial_only[i].x - truth[i].x) * (out_partial_only[i].x - truth[i].x);
            ++whole_count;
        }
    ASSERT_GE(whole_count, 5);
    std::printf("%d pixels the edge crosses, all their samples on one side: squared error %.5f, fitted %.5f\n", whole_count,
                whole_kept_px, whole_px);
    EXPECT_LT(whole_px, 0.6 * whole_kept_px);
    // Away from the outline the covered pixels and the sky are not touched: the sky stays exactly the sky.
    EXPECT_EQ(out[0], sky);
    EXPECT_EQ(fitted[size_t(h - 1) * w + (w - 1)], 1.0f);
    // A surface that emits: its emitted light is not the sky's share alone, so the outline keeps
    // its own coverage (the output rescales the emitted light as sky).
    std::vector<vec3> lamp(n);
    for (int i = 0; i < n; ++i) lamp[size_t(i)] = coverage[size_t(i)] * vec3(5.0f) + (1.0f - coverage[size_t(i)]) * sky;
    in.emitted = lamp;
    EXPECT_EQ(refined_coverage(in), coverage);
}

TEST(Denoise, AnEmittersOutlineInItsSurfaceGetsItsShareFromTheEdgeFit) {
    // A lamp of 10 set into a ceiling (coplanar, every pixel covered) behind a straight edge at 25
    // degrees; each pixel's emitted light is the lamp's times the share of 16 stratified samples
    // on it, its truth from 256x256 regular ones; the reflected light is the same everywhere.
    constexpr int w = 48, h = 48, n = w * h;
    const float ca = std::cos(0.436f), sa = std::sin(0.436f), t = ca * 24.0f + sa * 24.0f + 0.37f;
    auto on_lamp = [&](float x, float y) { return ca * x + sa * y > t; };
    const vec3 reflected(0.2f), lamp(10.0f);
    std::vector<vec3> half(n, reflected), albedo(n, vec3(0.5f)), normal(n, vec3(0.0f, 0.0f, 1.0f)), position(n), emitted(n), truth(n);
    std::vector<float> coverage(n, 1.0f), share(n), true_share(n);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            const int hits = stratified_hits(i, x, y, on_lamp);
            int exact = 0;
            for (int sy = 0; sy < 64; ++sy)
                for (int sx = 0; sx < 64; ++sx) exact += on_lamp(float(x) + (float(sx) + 0.5f) / 64.0f, float(y) + (float(sy) + 0.5f) / 64.0f);
            share[i] = float(hits) / 16.0f;
            true_share[i] = float(exact) / 4096.0f;
            position[i] = vec3(0.01f * float(x), -0.01f * float(y), -1.0f);
            emitted[i] = share[i] * lamp;
            truth[i] = reflected + true_share[i] * lamp;
        }
    DenoiseInput in = outline_frame(w, h, half, albedo, normal, position, coverage, emitted, 16.0f);
    DenoiseSettings off;
    off.emitter_edges = false;
    const std::vector<vec3> fitted = denoise(in), kept = denoise(in, off);
    double raw_px = 0.0, den_px = 0.0, kept_px = 0.0;
    int count = 0;
    for (int y = 2; y < h - 2; ++y)
        for (int x = 2; x < w - 2; ++x) {
            const size_t i = size_t(y) * w + x;
            if (!(share[i] > 0.0f && share[i] < 1.0f)) continue;
            const vec3 raw = half[i] + emitted[i];
            raw_px += double(raw.x - truth[i].x) * (raw.x - truth[i].x);
            den_px += double(fitted[i].x - truth[i].x) * (fitted[i].x - truth[i].x);
            kept_px += double(kept[i].x - truth[i].x) * (kept[i].x - truth[i].x);
            ++count;
        }
    ASSERT_GT(count, 40);
    std::printf("a lamp's outline, %d pixels: squared error raw %.4f, its share kept %.4f, fitted %.4f\n", count, raw_px, kept_px, den_px);
    EXPECT_LT(den_px, 0.6 * raw_px);  // 0.39 measured
    EXPECT_GT(kept_px, 0.9 * raw_px);  // without the fit the emission is the pixel's own
    // The pixels beside the outline that saw none of the lamp (a share below 1/16): fitted too
    // (DenoiseSettings::emitter_dark), they get the lamp's light times the fitted share.
    DenoiseSettings no_dark;
    no_dark.emitter_dark = false;
    const std::vector<vec3> without_dark = denoise(in, no_dark);
    double dark_px = 0.0, dark_kept_px = 0.0;
    int dark_count = 0;
    for (size_t i = 0; i < size_t(n); ++i) {
        if (share[i] > 0.0f || !(true_share[i] > 0.0f)) continue;
        dark_px += double(fitted[i].x - truth[i].x) * (fitted[i].x - truth[i].x);
        dark_kept_px += double(without_dark[i].x - truth[i].x) * (without_dark[i].x - truth[i].x);
        ++dark_count;
    }
    ASSERT_GE(dark_count, 5);
    std::printf("%d pixels beside it that saw none of it: squared error %.4f, fitted %.4f\n", dark_count, dark_kept_px, dark_px);
    EXPECT_LT(dark_px, 0.6 * dark_kept_px);
    // The lamp's inside and the ceiling away from it are untouched.
    EXPECT_NEAR(fitted[size_t(h - 1) * w + (w - 1)].x, (reflected + lamp).x, 1e-4f);
    EXPECT_NEAR(fitted[0].x, reflected.x, 1e-4f);
}

TEST(Denoise, AnEmittersCornersGetTheirShareFromACornerOfTheLinesBeside) {
    // A rectangular lamp of 10, turned by 12 degrees, set into a ceiling: along its sides the
    // straight-edge fit re-estimates each pixel's share on the lamp; at its four corners no one
    // edge fits, and the corner of two of the lines fitted beside them does.
    constexpr int w = 48, h = 48, n = w * h;
    const float ca = std::cos(0.21f), sa = std::sin(0.21f);
    const vec2 centre(24.3f, 23.8f), half_size(11.2f, 6.7f);
    auto on_lamp = [&](float x, float y) {
        const float u = ca * (x - centre.x) + sa * (y - centre.y), v = -sa * (x - centre.x) + ca * (y - centre.y);
        return std::abs(u) < half_size.x && std::abs(v) < half_size.y;
    };
    std::vector<vec2> corners;
    for (const float su : {-1.0f, 1.0f})
        for (const float sv : {-1.0f, 1.0f}) {
            const float u = su * half_size.x, v = sv * half_size.y;
            corners.push_back(centre + vec2(ca * u - sa * v, sa * u + ca * v));
        }
    const vec3 reflected(0.2f), lamp(10.0f);
    std::vector<vec3> half(n, reflected), albedo(n, vec3(0.5f)), normal(n, vec3(0.0f, 0.0f, 1.0f)), position(n), emitted(n), truth(n);
    std::vector<float> coverage(n, 1.0f), share(n);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            int exact = 0;
            for (int sy = 0; sy < 64; ++sy)
                for (int sx = 0; sx < 64; ++sx) exact += on_lamp(float(x) + (float(sx) + 0.5f) / 64.0f, float(y) + (float(sy) + 0.5f) / 64.0f);
            share[i] = float(stratified_hits(i, x, y, on_lamp)) / 16.0f;
            position[i] = vec3(0.01f * float(x), -0.01f * float(y), -1.0f);
            emitted[i] = share[i] * lamp;
            truth[i] = reflected + float(exact) / 4096.0f * lamp;
        }
    DenoiseInput in = outline_frame(w, h, half, albedo, normal, position, coverage, emitted, 16.0f);
    DenoiseSettings off;
    off.emitter_corners = false;
    const std::vector<vec3> fitted = denoise(in), kept = denoise(in, off);
    double raw_px = 0.0, den_px = 0.0, kept_px = 0.0;
    int count = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            bool near = false;  // within 1.5 px of a corner
            for (const vec2& c : corners) near = near || std::max(std::abs(float(x) + 0.5f - c.x), std::abs(float(y) + 0.5f - c.y)) < 1.5f;
            if (!near) continue;
            const vec3 raw = half[i] + emitted[i];
            raw_px += double(raw.x - truth[i].x) * (raw.x - truth[i].x);
            den_px += double(fitted[i].x - truth[i].x) * (fitted[i].x - truth[i].x);
            kept_px += double(kept[i].x - truth[i].x) * (kept[i].x - truth[i].x);
            ++count;
        }
    ASSERT_GE(count, 16);
    std::printf("a lamp's corners, %d pixels: squared error raw %.4f, edges only %.4f, with the corners %.4f\n", count, raw_px, kept_px, den_px);
    // 0.89 measured: 16 stratified samples already place a corner well; the Cornell box's lamp
    // gains more (its corner pixels' straight fits fail in a row; docs/denoising.md)
    EXPECT_LT(den_px, 0.95 * kept_px);
    // Away from the corners the two agree: only the pixels the straight edge left are refitted.
    for (size_t i = 0; i < size_t(n); ++i) {
        const int x = int(i % w), y = int(i / w);
        bool near = false;
        for (const vec2& c : corners) near = near || std::max(std::abs(float(x) + 0.5f - c.x), std::abs(float(y) + 0.5f - c.y)) < 3.0f;
        if (!near) { EXPECT_EQ(fitted[i].x, kept[i].x) << x << ", " << y; }
    }
}

TEST(Denoise, NormalMappedPlaneKeepsItsDetail) {
    // A flat plane whose shading normal a normal map tilts from pixel to pixel (by up to ~35
    // degrees, at random), lit by a directional light: the radiance detail is the normal's, not
    // the albedo's, so only the normal feature can keep it. Under +-30 % noise the denoised frame
    // must keep the detail (a filter blind to the normal would leave an error of the detail's
    // size, ~30 %: the mean) and beat the raw frame by far.
    SyntheticFrame f([](int, int) { return 1.0f; }, [](int, int) { return 0.5f; }, [](int, int) { return 1.0f; }, 0.3f);
    const vec3 light = glm::normalize(vec3(0.6f, 0.3f, 1.0f));
    for (int y = 0; y < f.h; ++y)
        for (int x = 0; x < f.w; ++x) {
            const size_t i = size_t(y) * f.w + x;
            const float tx = 1.4f * to_unit_float(hash_combine(5u, uint32_t(i))) - 0.7f;
            const float ty = 1.4f * to_unit_float(hash_combine(6u, uint32_t(i))) - 0.7f;
            f.normal[i] = glm::normalize(vec3(tx, ty, 1.0f));
            const float shade = std::max(0.0f, glm::dot(f.normal[i], light));
            for (int k = 0; k < 2; ++k) f.half[k][i] = f.half[k][i] * shade;  // the noise factor kept
            f.truth[i] *= shade;
        }
    const std::vector<vec3> out = denoise(f.input());
    const double raw = rel_mse(f.noisy(), f.truth), den = rel_mse(out, f.truth);
    double detail = 0.0, mean = 0.0;  // the detail: the truth's deviation from its mean
    for (const vec3& t : f.truth) mean += t.x / double(f.truth.size());
    for (const vec3& t : f.truth) detail += (t.x - mean) * (t.x - mean) / (t.x * t.x + 0.01) / double(f.truth.size());
    std::printf("normal-mapped plane: relMSE raw %.6f, denoised %.6f, of the detail itself %.6f\n", raw, den, detail);
    EXPECT_LT(den, 0.35 * raw);      // measured 0.25
    EXPECT_LT(den, 0.05 * detail);   // measured 0.027
}

TEST(Denoise, FallsBackToTheRawPixelWhereEveryFilterIsBiased) {
    // A 1-pixel checker of light 0.2 / 1 (not in the albedo: nothing explains it) under +-10 %
    // noise, and only filters made to blur (a bandwidth of 50 noise deviations and no geometry
    // gate: every neighbour weighs alike). Each would wash the checker out; the raw halves win the
    // per-pixel choice, so the frame keeps the checker and its noise, no more.
    const SyntheticFrame f([](int, int) { return 1.0f; }, [](int, int) { return 0.5f; },
                           [](int x, int y) { return (x + y) % 2 ? 1.0f : 0.2f; }, 0.1f);
    DenoiseSettings blur;
    blur.k = {50.0f, 0.0f, 0.0f, 0.0f};
    blur.gate = {0.0f, 0.0f, 0.0f, 0.0f};
    DenoiseSettings blur_only = blur;
    blur_only.raw_candidate = false;
    const double raw = rel_mse(f.noisy(), f.truth), with_raw = rel_mse(denoise(f.input(), blur), f.truth),
                 without = rel_mse(denoise(f.input(), blur_only), f.truth);
    std::printf("checker under a blurring filter: relMSE raw %.6f, blur or raw per pixel %.6f, blur %.6f\n", raw, with_raw,
                without);
    EXPECT_GT(without, 10.0 * raw);  // the filter alone is as bad as promised
    EXPECT_LT(with_raw, 1.05 * raw);
}

TEST(Denoise, PixelsStraddlingADepthEdgeAreMixedFromEachSidesFilteredLight) {
    // A near plane (depth 1, light 1) left of x = 24, a far one (depth 2, light 0.2) from x = 25 on;
    // column 24 straddles the depth edge, 60 % near and 40 % far (its truth the mix), its mean
    // position and normal a mix of both that no neighbour shares: the filter leaves it its noise.
    constexpr float kFar = 0.4f;
    SyntheticFrame f([](int x, int) { return x < 25 ? 1.0f : 2.0f; }, [](int, int) { return 0.5f; },
                     [](int x, int) { return x < 25 ? 1.0f : 0.2f; }, 0.6f);
    std::vector<float> split(f.truth.size(), 0.0f);
    std::vector<vec3> albedo[2], normal[2], position[2];
    for (int g = 0; g < 2; ++g) {
        albedo[g] = f.albedo;
        normal[g] = f.normal;
        position[g] = f.position;
    }
    for (int y = 0; y < f.h; ++y) {
        const size_t i = size_t(y) * f.w + 24;
        split[i] = kFar;
        position[1][i] = vec3(0.01f * 24 * 2.0f, -0.01f * y * 2.0f, -2.0f);  // the far part, on the far plane
        f.position[i] = (1.0f - kFar) * position[0][i] + kFar * position[1][i];
        f.normal[i] = glm::normalize(vec3(0.6f, 0.0f, 0.8f));  // a mix of hits at the edge's side faces
        f.truth[i] = vec3(0.5f * ((1.0f - kFar) * 1.0f + kFar * 0.2f));
        for (int k = 0; k < 2; ++k) f.half[k][i] = f.truth[i] * noise(uint32_t(i), 17u + uint32_t(k), 0.6f);
    }
    DenoiseInput in = f.input();
    DenoiseSettings off;
    off.split_radius = 0;
    const std::vector<vec3> before = denoise(in, off);
    in.split = split;
    for (int g = 0; g < 2; ++g) {
        in.split_albedo[g] = albedo[g];
        in.split_normal[g] = normal[g];
        in.split_position[g] = position[g];
    }
    const std::vector<vec3> after = denoise(in);
    double err_before = 0.0, err_after = 0.0, bias = 0.0;
    for (int y = 0; y < f.h; ++y) {
        const size_t i = size_t(y) * f.w + 24;
        err_before += double(glm::length2(before[i] - f.truth[i]));
        err_after += double(glm::length2(after[i] - f.truth[i]));
        bias += double(after[i].y - f.truth[i].y) / f.truth[i].y;
    }
    std::printf("straddling column: squared error %.5f before, %.5f with the split; mean relative error %+.4f\n", err_before,
                err_after, bias / f.h);
    EXPECT_LT(err_after, 0.4 * err_before);  // 0.27 measured: what is left is the neighbours' filtered noise
    EXPECT_LT(std::abs(bias / f.h), 0.02);
    // Everything else is as filtered without the split.
    for (size_t i = 0; i < after.size(); ++i)
        if (split[i] == 0.0f) {
            ASSERT_EQ(after[i], before[i]) << i;
        }
    // Where the parts meet (a crease: both parts' positions within a footprint) it is left alone.
    for (int y = 0; y < f.h; ++y) position[1][size_t(y) * f.w + 24] = position[0][size_t(y) * f.w + 24];
    EXPECT_EQ(denoise(in), before);
}

TEST(Denoise, PixelsOnACreaseTakeTheirPartsFromTheSplitPixelsAlongIt) {
    // Two surfaces meeting at column 24 (a crease: the parts' positions coincide), the left one
    // facing the camera with light 1, the right one turned 37 degrees with light 0.3; column 24 is
    // 70 % left, 30 % right, and the film measured each part's own light with noise of +-60 %.
    constexpr float kRight = 0.3f;
    const vec3 turned = glm::normalize(vec3(0.6f, 0.0f, 0.8f)), facing(0.0f, 0.0f, 1.0f);
    SyntheticFrame f([](int, int) { return 1.0f; }, [](int, int) { return 0.5f; },
                     [](int x, int) { return x < 25 ? 1.0f : 0.3f; }, 0.6f);
    std::vector<float> split(f.truth.size(), 0.0f);
    std::vector<vec3> albedo[2], normal[2], position[2], reflected[2];
    for (int g = 0; g < 2; ++g) {
        albedo[g] = f.albedo;
        position[g] = f.position;
        reflected[g] = f.noisy();
    }
    for (size_t i = 0; i < f.truth.size(); ++i)
        if (int(i % size_t(f.w)) > 24) f.normal[i] = turned;
    normal[0] = normal[1] = f.normal;
    for (int y = 0; y < f.h; ++y) {
        const size_t i = size_t(y) * f.w + 24;
        split[i] = kRight;
        normal[0][i] = facing;
        normal[1][i] = turned;
        f.normal[i] = glm::normalize((1.0f - kRight) * facing + kRight * turned);
        f.truth[i] = vec3(0.5f * ((1.0f - kRight) * 1.0f + kRight * 0.3f));
        reflected[0][i] = vec3(0.5f) * noise(uint32_t(i), 41u, 0.6f);
        reflected[1][i] = vec3(0.5f * 0.3f) * noise(uint32_t(i), 43u, 0.6f);
        for (int k = 0; k < 2; ++k) f.half[k][i] = f.truth[i] * noise(uint32_t(i), 17u + uint32_t(k), 0.6f);
    }
    DenoiseInput in = f.input();
    in.split = split;
    for (int g = 0; g < 2; ++g) {
        in.split_albedo[g] = albedo[g];
        in.split_normal[g] = normal[g];
        in.split_position[g] = position[g];
    }
    const std::vector<vec3> filtered = denoise(in);  // no part radiance: the crease is left as filtered
    DenoiseSettings off;
    off.split_radius = 0;
    EXPECT_EQ(filtered, denoise(in, off));
    for (int g = 0; g < 2; ++g) in.split_reflected[g] = reflected[g];
    DenoiseSettings all;
    all.crease_blend = 1.0f;
    const std::vector<vec3> crease = denoise(in, all), blended = denoise(in);
    double err_raw = 0.0, err_crease = 0.0, bias = 0.0;
    for (int y = 0; y < f.h; ++y) {
        const size_t i = size_t(y) * f.w + 24;
        const vec3 raw = (1.0f - kRight) * reflected[0][i] + kRight * reflected[1][i];
        err_raw += double(glm::length2(raw - f.truth[i]));
        err_crease += double(glm::length2(crease[i] - f.truth[i]));
        bias += double(crease[i].y - f.truth[i].y) / f.truth[i].y;
        // the default mixes the crease's estimate with the filtered value
        const vec3 mix = DenoiseSettings{}.crease_blend * crease[i] + (1.0f - DenoiseSettings{}.crease_blend) * filtered[i];
        EXPECT_NEAR(blended[i].y, mix.y, 1e-5f * mix.y);
    }
    std::printf("crease column: squared error of its own parts %.5f, of the parts along the crease %.5f; mean relative error %+.4f\n",
                err_raw, err_crease, bias / f.h);
    // 0.21 and +0.048 measured: about 10 rows' parts are averaged (a Gaussian of 3 px), and the rows'
    // estimates share most of their samples, so the column's mean error is their noise's mean.
    EXPECT_LT(err_crease, 0.3 * err_raw);
    EXPECT_LT(std::abs(bias / f.h), 0.08);
    for (size_t i = 0; i < crease.size(); ++i)
        if (split[i] == 0.0f) {
            ASSERT_EQ(crease[i], filtered[i]) << i;
        }

    // A firefly in one crease pixel's part (row 20's left part, 100 times its light): the parts are
    // raw, and without DenoiseSettings::crease_cap it reached every crease pixel within reach.
    reflected[0][size_t(20) * f.w + 24] *= 100.0f;  // in.split_reflected[0] sees it
    DenoiseSettings uncapped = all;
    uncapped.crease_cap = 0.0f;
    const std::vector<vec3> capped_fly = denoise(in, all), uncapped_fly = denoise(in, uncapped);
    double worst_capped = 0.0, worst_uncapped = 0.0;
    for (int y = 0; y < f.h; ++y) {
        if (y == 20) continue;
        const size_t i = size_t(y) * f.w + 24;
        worst_capped = std::max(worst_capped, double(std::abs(capped_fly[i].y - crease[i].y) / crease[i].y));
        worst_uncapped = std::max(worst_uncapped, double(std::abs(uncapped_fly[i].y - crease[i].y) / crease[i].y));
    }
    std::printf("a firefly on the crease: its neighbours along it change by at most %.3f (%.3f without the cap)\n", worst_capped,
                worst_uncapped);
    EXPECT_LT(worst_capped, 0.5);
    EXPECT_GT(worst_uncapped, 2.0 * worst_capped);  // the cap is what holds it
}

// The Cornell box frame as the denoiser reads it.
DenoiseInput cornell_input(const RenderOutput& frame, const std::vector<float>& coverage) {
    DenoiseInput in;
    in.width = frame.width;
    in.height = frame.height;
    in.half[0] = frame.half[0];
    in.half[1] = frame.half[1];
    in.albedo = frame.albedo;
    in.normal = frame.normal;
    in.position = frame.position;
    in.coverage = coverage;
    in.emitted = frame.emitted;
    return in;
}

TEST(Denoise, BitIdenticalForAnyThreadCount) {
    const RenderOutput frame = render_cornell(4, true);
    std::vector<float> coverage(frame.rgba.size());
    for (size_t i = 0; i < coverage.size(); ++i) coverage[i] = frame.rgba[i].a;
    DenoiseInput in = cornell_input(frame, coverage);
    in.samples = 4.0f;  // the outline's coverage re-estimate is on, and has pixels to refit
    const std::vector<float> fitted = refined_coverage(in);
    EXPECT_NE(fitted, coverage);
    // The surface split too (the boxes' outlines against the walls are depth edges it changes).
    in.split = frame.split;
    for (int g = 0; g < 2; ++g) {
        in.split_albedo[g] = frame.split_albedo[size_t(g)];
        in.split_normal[g] = frame.split_normal[size_t(g)];
        in.split_position[g] = frame.split_position[size_t(g)];
        in.split_reflected[g] = frame.split_reflected[size_t(g)];
    }
    {
        DenoiseSettings no_split;
        no_split.split_radius = 0;
        no_split.threads = 1;
        DenoiseSettings one_thread;
        one_thread.threads = 1;
        EXPECT_NE(denoise(in, no_split), denoise(in, one_thread));
    }
    // The defaults, and four candidate filters (bandwidths, feature gates, a spatial kernel) chosen
    // per pixel by SURE.
    DenoiseSettings four;
    four.k = {0.45f, 0.8f, 0.45f, 0.3f};
    four.gate = {1.0f, 1.0f, 0.2f, 1.0f};
    four.spatial = {0.0f, 0.0f, 0.0f, 3.0f};
    four.sure = true;
    for (DenoiseSettings st : {DenoiseSettings{}, four}) {
        st.threads = 1;
        const std::vector<vec3> one = denoise(in, st);
        for (int threads : {2, 3, 0}) {
            st.threads = threads;
            const std::vector<vec3> other = denoise(in, st);
            EXPECT_EQ(std::memcmp(one.data(), other.data(), one.size() * sizeof(vec3)), 0) << threads << " threads";
            EXPECT_EQ(refined_coverage(in, st), fitted) << threads << " threads";
        }
    }
}

namespace {


}  // namespace

// The filter's systems (candidate x half) are the lanes of one vector in denoise_tile: four copies
// of one candidate give its frame (the per-pixel choice and the combination keep the first of
// equals), so no lane's sums, weights or solve depend on another's, and every lane computes what
// the first does.
TEST(Denoise, FourCopiesOfOneCandidateGiveThatCandidatesFrame) {
    const RenderOutput frame = render_cornell(4, true);
    std::vector<float> coverage(frame.rgba.size());
    for (size_t i = 0; i < coverage.size(); ++i) coverage[i] = frame.rgba[i].a;
    const DenoiseInput in = cornell_input(frame, coverage);
    for (const float gate : {1.0f, 0.1f}) {
        DenoiseSettings one;
        one.k = {0.45f, 0.0f, 0.0f, 0.0f};
        one.gate = {gate, 1.0f, 1.0f, 1.0f};
        one.spatial = {4.0f, 0.0f, 0.0f, 0.0f};
        DenoiseSettings four = one;
        four.k = {0.45f, 0.45f, 0.45f, 0.45f};
        four.gate = {gate, gate, gate, gate};
        four.spatial = {4.0f, 4.0f, 4.0f, 4.0f};
        const std::vector<vec3> a = denoise(in, one), b = denoise(in, four);
        EXPECT_EQ(a, b) << "gate " << gate;  // == on floats: the combination may turn a -0 into +0
        EXPECT_NE(a, rgb(frame));  // it filtered
    }
}

// A value that is not finite (a NaN in a half-buffer, an infinite normal, a position of 1e30)
// takes the one-system-at-a-time path of the sums (a zero weight times it is not zero): the frame
// stays the same for any thread count, and pixels beyond the filter's reach are the clean frame's
// (the same bits as before the systems became lanes: checked by hand against that build).
TEST(Denoise, NonFiniteInputsAreReplacedAndChangeOnlyTheirNeighbourhood) {
    const RenderOutput frame = render_cornell(4, true);
    std::vector<float> coverage(frame.rgba.size());
    for (size_t i = 0; i < coverage.size(); ++i) coverage[i] = frame.rgba[i].a;
    std::vector<vec3> half0 = frame.half[0], albedo = frame.albedo, normal = frame.normal, position = frame.position;
    const int w = frame.width;
    // Bad values at three pixels (30, 30), (31, 33), (34, 31): what a corrupted file could hold.
    half0[size_t(30) * w + 30].g = std::numeric_limits<float>::quiet_NaN();
    albedo[size_t(33) * w + 31].r = -std::numeric_limits<float>::infinity();
    normal[size_t(33) * w + 31].x = std::numeric_limits<float>::infinity();
    position[size_t(31) * w + 34].z = std::numeric_limits<float>::quiet_NaN();
    DenoiseInput in = cornell_input(frame, coverage);
    DenoiseSettings st;
    st.threads = 1;
    const std::vector<vec3> clean = denoise(in, st);
    coverage[size_t(31) * w + 34] = std::numeric_limits<float>::quiet_NaN();  // in.coverage views it
    in.half[0] = half0;
    in.albedo = albedo;
    in.normal = normal;
    in.position = position;
    const std::vector<vec3> one = denoise(in, st);
    st.threads = 3;
    const std::vector<vec3> three = denoise(in, st);
    EXPECT_EQ(std::memcmp(one.data(), three.data(), one.size() * sizeof(vec3)), 0);
    int changed = 0, far_changed = 0, nonfinite = 0;
    double worst_beside = 0.0;
    for (int y = 0; y < frame.height; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            nonfinite += !(std::isfinite(one[i].x) && std::isfinite(one[i].y) && std::isfinite(one[i].z));
            const bool same = one[i] == clean[i];
            changed += !same;
            // A pixel's value reaches the fits of its window (8 px), the second pass's (8), the
            // choice's and the combination's boxes (6 + 6): 28 px from the pixels changed.
            const int d = std::max(std::max(std::abs(x - 32), std::abs(y - 31)) - 3, 0);
            if (d > 28) far_changed += !same;
            // Beside them, what the neighbours give (unmixed, a NaN here made NaNs and a changed tile).
            if (d > 2) worst_beside = std::max(worst_beside, double(max_component(glm::abs(one[i] - clean[i])) / (max_component(clean[i]) + 0.05f)));
        }
    EXPECT_EQ(nonfinite, 0);
    EXPECT_GT(changed, 0);
    EXPECT_EQ(far_changed, 0);
    EXPECT_LT(worst_beside, 0.05);
}

TEST(Denoise, RefusesBuffersOfTheWrongSize) {
    const SyntheticFrame f([](int, int) { return 1.0f; }, [](int, int) { return 0.5f; }, [](int, int) { return 1.0f; }, 0.1f);
    DenoiseInput in = f.input();
    DenoiseSettings negative_gate;
    negative_gate.gate[2] = -1.0f;  // would weigh an unlike neighbour more than a like one
    EXPECT_THROW(denoise(in, negative_gate), std::invalid_argument);
    in.albedo = in.albedo.subspan(1);
    EXPECT_THROW(denoise(in), std::invalid_argument);
    RenderOutput plain = render_cornell(1, false);
    EXPECT_THROW(denoise_render_output(plain), std::invalid_argument);
}

TEST(HalfBuffers, ChangeNoPixelAndSplitTheSamples) {
    const RenderOutput plain = render_cornell(8, false);
    RenderOutput halves = render_cornell(8, true);
    ASSERT_EQ(plain.rgba.size(), halves.rgba.size());
    EXPECT_EQ(std::memcmp(plain.rgba.data(), halves.rgba.data(), plain.rgba.size() * sizeof(vec4)), 0);
    // No sample dropped: the two halves (4 samples each) and the emission average to the beauty,
    // and the halves differ.
    double differ = 0.0;
    for (size_t i = 0; i < plain.rgba.size(); ++i) {
        const vec3 mean = 0.5f * (halves.half[0][i] + halves.half[1][i]) + halves.emitted[i];
        EXPECT_NEAR(mean.x, plain.rgba[i].x, 1e-4f * (1.0f + plain.rgba[i].x));
        differ += std::abs(halves.half[0][i].y - halves.half[1][i].y);
    }
    EXPECT_GT(differ, 0.0);
}

TEST(HalfBuffers, SplitAPixelStraddlingTwoSurfacesIntoItsParts) {
    const RenderOutput frame = render_cornell(16, true);
    int split = 0;
    for (size_t i = 0; i < frame.rgba.size(); ++i) {
        const float f = frame.split[i];
        ASSERT_GE(f, 0.0f);
        ASSERT_LT(f, 1.0f);  // the first hit is always on the first surface
        if (f == 0.0f) {
            if (frame.rgba[i].a > 0.0f) {
                ASSERT_EQ(frame.split_albedo[0][i], frame.albedo[i]) << i;
            }
            continue;
        }
        ++split;
        // The parts add up to the pixel's means, and they are two surfaces: normals apart, or
        // one part off the other's plane.
        const vec3 mix = (1.0f - f) * frame.split_albedo[0][i] + f * frame.split_albedo[1][i];
        EXPECT_NEAR(mix.x, frame.albedo[i].x, 1e-4f) << i;
        const vec3 p = (1.0f - f) * frame.split_position[0][i] + f * frame.split_position[1][i];
        EXPECT_NEAR(glm::length(p - frame.position[i]), 0.0f, 1e-4f) << i;
        if (frame.rgba[i].a >= 1.0f) {  // every sample hit: the parts' light is the halves' mean
            const vec3 light = (1.0f - f) * frame.split_reflected[0][i] + f * frame.split_reflected[1][i];
            const vec3 halves = 0.5f * (frame.half[0][i] + frame.half[1][i]);
            EXPECT_NEAR(light.y, halves.y, 1e-4f * (1.0f + halves.y)) << i;
        }
        const bool apart = glm::dot(frame.split_normal[0][i], frame.split_normal[1][i]) < 0.9f ||
                           std::abs(glm::dot(frame.split_position[1][i] - frame.split_position[0][i], frame.split_normal[0][i])) > 1e-3f;
        EXPECT_TRUE(apart) << i;
    }
    // The boxes' and walls' edges, a few per cent of the pixels; not the walls' insides.
    EXPECT_GT(split, 64);
    EXPECT_LT(split, 64 * 64 / 5);
}

TEST(SeedMode, FixedGivesEveryFrameTheSamePattern) {
    const Scene scene = load_quiet(source_path("scenes/cornell_box.gltf"));
    const Environment env = Environment::constant(vec3(0.0f));
    const Renderer renderer(scene, env);
    FrameCamera cam = scene_camera(scene, 24, 24);
    RenderSettings s = settings(24, 24, 4);
    auto frame = [&](double f) {
        cam.frame = f;
        return renderer.render(cam, s).rgba;
    };
    const auto per_frame_0 = frame(0), per_frame_5 = frame(5);
    EXPECT_NE(std::memcmp(per_frame_0.data(), per_frame_5.data(), per_frame_0.size() * sizeof(vec4)), 0);
    s.fixed_seed = true;
    const auto fixed_0 = frame(0), fixed_5 = frame(5);
    EXPECT_EQ(std::memcmp(fixed_0.data(), fixed_5.data(), fixed_0.size() * sizeof(vec4)), 0);
    // Frame 0 is the same in both modes: fixed is "every frame is frame 0's pattern".
    EXPECT_EQ(std::memcmp(fixed_0.data(), per_frame_0.data(), fixed_0.size() * sizeof(vec4)), 0);
}

TEST(DenoiseCommandLine, RenderDenoiseKeepsTheRawBeautyAndAddsNoAovs) {
    const auto dir = fresh_dir("denoise_cli");
    const std::string scene = quoted(source_path("scenes/cornell_box.gltf"));
    const auto r = run_orbitrace("render " + scene + " --width 32 --height 32 --spp 4 --denoise --float --quiet --out " +
                                 quoted((dir / "d.exr").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const ExrImage img = read_exr(dir / "d.exr");
    const ExrLayer* noisy = img.find_layer("noisy");
    ASSERT_NE(noisy, nullptr);
    EXPECT_EQ(img.find_layer("albedo"), nullptr);  // made internally, not written
    EXPECT_EQ(img.find_layer("half0"), nullptr);
    // The noisy layer is exactly the render without --denoise.
    const auto plain = run_orbitrace("render " + scene + " --width 32 --height 32 --spp 4 --float --quiet --out " +
                                     quoted((dir / "p.exr").string()));
    ASSERT_EQ(plain.exit_code, 0) << plain.err;
    const ExrImage raw = read_exr(dir / "p.exr");
    double changed = 0.0;
    for (size_t i = 0; i < 32 * 32; ++i)
        for (int c = 0; c < 3; ++c) {
            EXPECT_EQ(noisy->pixels[i * 3 + size_t(c)], raw.layers[0].pixels[i * 4 + size_t(c)]);
            changed += std::abs(img.layers[0].pixels[i * 4 + size_t(c)] - raw.layers[0].pixels[i * 4 + size_t(c)]);
        }
    EXPECT_GT(changed, 0.0);

    // The second pass over frames rendered with the halves gives the same frame.
    const auto seq = run_orbitrace("render " + scene + " --width 32 --height 32 --spp 4 --float --quiet "
                                   "--aov albedo,normal,position,halves --out " + quoted((dir / "in_####.exr").string()));
    ASSERT_EQ(seq.exit_code, 0) << seq.err;
    const auto den = run_orbitrace("denoise " + quoted((dir / "in_####.exr").string()) + " --float -q --out " +
                                   quoted((dir / "den_####.exr").string()));
    ASSERT_EQ(den.exit_code, 0) << den.err;
    const ExrImage second = read_exr(dir / "den_0000.exr");
    for (size_t i = 0; i < 32 * 32 * 4; ++i) ASSERT_NEAR(second.layers[0].pixels[i], img.layers[0].pixels[i], 1e-5f) << i;
    // Nothing is overwritten by accident, and a frame without the halves is refused by name.
    const auto again = run_orbitrace("denoise " + quoted((dir / "in_####.exr").string()) + " --out " + quoted((dir / "den_####.exr").string()));
    EXPECT_EQ(again.exit_code, 2);
    EXPECT_NE(again.err.find("frame already exists"), std::string::npos) << again.err;
    const auto without = run_orbitrace("denoise " + quoted((dir / "p.exr").string()) + " --out " + quoted((dir / "x.exr").string()));
    EXPECT_EQ(without.exit_code, 2);
    EXPECT_NE(without.err.find("p.exr: no albedo layer of 3 channels; expected a frame rendered with --aov albedo,normal,position,halves"),
              std::string::npos) << without.err;
}

TEST(DenoiseCommandLine, SeedModeIsValidated) {
    const auto r = run_orbitrace("render " + quoted(source_path("scenes/cornell_box.gltf")) + " --seed-mode animated --out x.exr");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("--seed-mode: unknown mode; expected per-frame or fixed, found 'animated'"), std::string::npos) << r.err;
}

TEST(DenoiseCommandLine, TemporalStopsAStaticHoldFlickeringAndRejectsDisocclusions) {
    const auto dir = fresh_dir("denoise_temporal");
    {  // a still camera: the Cornell box's own
        std::ofstream path(dir / "hold.json");
        path << R"({ "frames": 5, "fps": 24, "camera": { "position": [0.278, 0.273, -0.8], "orientation_xyzw": [0, 1, 0, 0], "yfov_deg": 39.3 } })";
    }
    const std::string in = quoted((dir / "in_####.exr").string());
    const auto r = run_orbitrace("render " + quoted(source_path("scenes/cornell_box.gltf")) + " --path " + quoted((dir / "hold.json").string()) +
                                 " --width 32 --height 32 --spp 4 --float --quiet --aov albedo,normal,position,halves --out " + in);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const char* t : {"0", "2"}) {
        const auto d = run_orbitrace("denoise " + in + " -q --float --temporal " + t + " --out " + quoted((dir / ("t" + std::string(t) + "_####.exr")).string()));
        ASSERT_EQ(d.exit_code, 0) << d.err;
    }
    // Frame-to-frame change of the beauty (frames 2 and 3): the noise is keyed on the frame.
    auto change = [&](const std::string& prefix) {
        const ExrImage a = read_exr(dir / (prefix + "_0002.exr")), b = read_exr(dir / (prefix + "_0003.exr"));
        double s = 0.0;
        for (size_t i = 0; i < 32 * 32; ++i)
            for (int c = 0; c < 3; ++c) s += std::abs(a.layers[0].pixels[i * 4 + size_t(c)] - b.layers[0].pixels[i * 4 + size_t(c)]);
        return s;
    };
    const double raw = change("in"), spatial = change("t0"), temporal = change("t2");
    std::printf("frame-to-frame change: raw %.3f, denoised %.3f, denoised --temporal 2 %.3f\n", raw, spatial, temporal);
    EXPECT_LT(temporal, 0.5 * spatial);

    // A neighbour that saw other points (its positions moved by 1 m: everything disoccluded)
    // changes nothing.
    const ExrImage frame = read_exr(dir / "in_0002.exr");
    ExrImage other = read_exr(dir / "in_0003.exr");
    for (ExrLayer& l : other.layers)
        if (l.name == "position")
            for (float& v : l.pixels) v += 1.0f;
    const ExrImage alone = denoise_frame_exr(frame, "in_0002.exr"), with = denoise_frame_exr(frame, "in_0002.exr", {}, {&other});
    EXPECT_EQ(alone.layers[0].pixels, with.layers[0].pixels);
}

TEST(DenoiseCommandLine, TemporalKeepsOutLightThatMovedWithTheCamera) {
    // A neighbour that saw the same points but, in a 10 x 10 block, three times the light (a
    // highlight that moved there): its guide disagrees with the frame's, so the block keeps the
    // frame's own light. Without the guide the block came out about twice as bright.
    const auto dir = fresh_dir("denoise_temporal_moved");
    {
        std::ofstream path(dir / "hold.json");
        path << R"({ "frames": 2, "fps": 24, "camera": { "position": [0.278, 0.273, -0.8], "orientation_xyzw": [0, 1, 0, 0], "yfov_deg": 39.3 } })";
    }
    const auto r = run_orbitrace("render " + quoted(source_path("scenes/cornell_box.gltf")) + " --path " + quoted((dir / "hold.json").string()) +
                                 " --width 32 --height 32 --spp 8 --float --quiet --aov albedo,normal,position,halves --out " +
                                 quoted((dir / "in_####.exr").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const ExrImage frame = read_exr(dir / "in_0000.exr");
    ExrImage other = read_exr(dir / "in_0001.exr");
    auto in_block = [](size_t i) { return i % 32 >= 11 && i % 32 < 21 && i / 32 >= 11 && i / 32 < 21; };
    for (ExrLayer& l : other.layers)
        if (l.name == "half0" || l.name == "half1" || l.name == "noisy" || l.name.empty())
            for (size_t k = 0; k < l.pixels.size(); ++k)
                if (in_block(k / l.channels.size()) && !(l.name.empty() && k % 4 == 3)) l.pixels[k] *= 3.0f;
    const ExrImage alone = denoise_frame_exr(frame, "in_0000.exr"), with = denoise_frame_exr(frame, "in_0000.exr", {}, {&other});
    double a = 0.0, b = 0.0;
    int outside = 0, outside_changed = 0;
    for (size_t i = 0; i < 32 * 32; ++i) {
        const size_t x = i % 32, y = i / 32;
        if (x < 9 || x >= 23 || y < 9 || y >= 23) {  // away from the block the neighbour is averaged in
            ++outside;
            outside_changed += alone.layers[0].pixels[i * 4] != with.layers[0].pixels[i * 4];
        }
        if (x < 13 || x >= 19 || y < 13 || y >= 19) continue;  // the block's inside
        for (int c = 0; c < 3; ++c) {
            a += alone.layers[0].pixels[i * 4 + size_t(c)];
            b += with.layers[0].pixels[i * 4 + size_t(c)];
        }
    }
    std::printf("the block's light: alone %.3f, with the brighter neighbour %.3f; %d of %d pixels outside it changed\n", a, b,
                outside_changed, outside);
    EXPECT_NEAR(b / a, 1.0, 0.1);
    EXPECT_GT(outside_changed, outside * 3 / 4);

    // A neighbour's non-finite values (a corrupted file) are not averaged in: every output finite.
    ExrImage broken = read_exr(dir / "in_0001.exr");
    for (ExrLayer& l : broken.layers) {
        if (l.name == "half0") l.pixels[(5 * 32 + 5) * 3 + 1] = std::numeric_limits<float>::quiet_NaN();
        if (l.name == "half1") l.pixels[(6 * 32 + 7) * 3] = std::numeric_limits<float>::infinity();
        if (l.name == "position") l.pixels[(20 * 32 + 20) * 3 + 2] = std::numeric_limits<float>::quiet_NaN();
        if (l.name == "normal") l.pixels[(25 * 32 + 9) * 3] = std::numeric_limits<float>::quiet_NaN();
    }
    const ExrImage robust = denoise_frame_exr(frame, "in_0000.exr", {}, {&broken});
    for (float v : robust.layers[0].pixels) ASSERT_TRUE(std::isfinite(v));
}

TEST(DenoiseCommandLine, TemporalDoesNotSmearAnOrbit) {
    // Five frames of a turntable (3 degrees a frame) of the metal spheres, whose reflections move
    // with the camera: frame 2 denoised with its neighbours (--temporal 2) must be no worse than
    // denoised alone, against a 512-spp render. Before the guide and the bilinear read it was 2.2x
    // worse than alone, and worse than not denoising at all.
    const auto dir = fresh_dir("denoise_temporal_orbit");
    const std::string model = quoted(source_path("tests/data/models/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf"));
    const std::string common = " --orbit y --width 96 --height 72 --env studio --quiet ";
    const auto r = run_orbitrace("render " + model + common + "--frames 0-4 --spp 16 --float --aov albedo,normal,position,halves --out " +
                                 quoted((dir / "in_####.exr").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto ref = run_orbitrace("render " + model + common + "--frames 2 --spp 512 --seed 5 --out " + quoted((dir / "ref_####.exr").string()));
    ASSERT_EQ(ref.exit_code, 0) << ref.err;
    for (const char* t : {"0", "2"}) {
        const auto d = run_orbitrace("denoise " + quoted((dir / "in_####.exr").string()) + " --frames 2 -q --float --temporal " + t + " --out " +
                                     quoted((dir / ("t" + std::string(t) + "_####.exr")).string()));
        ASSERT_EQ(d.exit_code, 0) << d.err;
    }
    auto beauty = [&](const std::string& file) {
        const ExrImage img = read_exr(dir / file);
        std::vector<vec3> v(size_t(img.width) * size_t(img.height));
        for (size_t i = 0; i < v.size(); ++i) v[i] = vec3(img.layers[0].pixels[i * 4], img.layers[0].pixels[i * 4 + 1], img.layers[0].pixels[i * 4 + 2]);
        return v;
    };
    const std::vector<vec3> reference = beauty("ref_0002.exr");
    const double raw = rel_mse(beauty("in_0002.exr"), reference), spatial = rel_mse(beauty("t0_0002.exr"), reference),
                 temporal = rel_mse(beauty("t2_0002.exr"), reference);
    std::printf("orbit frame 2, relMSE: raw %.6f, denoised %.6f, denoised --temporal 2 %.6f\n", raw, spatial, temporal);
    EXPECT_LT(spatial, raw);
    EXPECT_LT(temporal, spatial);
}

}  // namespace orbitrace::test
