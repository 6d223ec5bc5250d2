// The light tree (integrator/light_tree.h) and LightSampler's LightSelection::tree: the tree's
// probabilities sum to one over the emitters for any point, sampling follows them (chi-square),
// the probability evaluated for an emitter a BSDF ray hits is the one sampling chose it with, no
// emitter that can light a point is ever left out, and images rendered with the tree agree in the
// mean with the power sampler's.
#include "chi2.h"
#include "integrator/light_tree.h"
#include "integrator/lights.h"
#include "render_util.h"

#include <random>

namespace orbitrace::test {
namespace {

// A deterministic cloud of n emitters: small one- or two-sided triangles with random normals and
// powers spread over 10 m, point and spot lights among them.
std::vector<LightBounds> random_emitters(int n, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<LightBounds> out;
    for (int i = 0; i < n; ++i) {
        LightBounds b;
        const vec3 c(10.0f * u(rng) - 5.0f, 3.0f * u(rng), 10.0f * u(rng) - 5.0f);
        const float kind = u(rng);
        if (kind < 0.8f) {
            const vec3 h(0.1f * u(rng), 0.1f * u(rng), 0.1f * u(rng));
            b.lo = c - h;
            b.hi = c + h;
            b.axis = sample_uniform_sphere(vec2(u(rng), u(rng)));
            b.two_sided = u(rng) < 0.3f;
        } else {
            b.lo = b.hi = c;
            if (kind < 0.9f) {
                b.cos_o = -1.0f;  // point
            } else {  // spot
                b.axis = sample_uniform_sphere(vec2(u(rng), u(rng)));
                b.cos_o = 0.9f;
                b.cos_e = 0.95f;
            }
        }
        b.phi = 0.01f + 10.0f * u(rng) * u(rng);
        out.push_back(b);
    }
    return out;
}

struct Receiver {
    vec3 p, n;
};

std::vector<Receiver> receivers() {
    return {{vec3(0.0f, 0.0f, 0.0f), vec3(0.0f, 1.0f, 0.0f)},
            {vec3(4.0f, 1.0f, -3.0f), glm::normalize(vec3(-1.0f, 0.2f, 0.5f))},
            {vec3(-6.0f, 5.0f, 6.0f), vec3(0.0f)},  // no receiver normal (a transmitting surface)
            {vec3(0.3f, 1.5f, 0.2f), vec3(0.0f, -1.0f, 0.0f)}};  // inside the cloud
}

// Where a node's bound admits light but both its children's tighter bounds do not, the walk
// ends without an emitter (as pbrt-v4's does): those emitters cannot light the point, and the
// probabilities sum to the fraction of walks that reach one. Where every emitter can light the
// point (the quads overhead, LightSamplerTree below), they sum to one.
TEST(LightTree, ProbabilitiesSumToTheWalksThatReachAnEmitterAndSamplingReturnsThem) {
    const std::vector<LightBounds> emitters = random_emitters(300, 3);
    LightTree tree;
    tree.build(emitters);
    ASSERT_FALSE(tree.empty());
    EXPECT_EQ(tree.node_count(), 2 * emitters.size() - 1);
    EXPECT_LT(tree.depth(), 64);
    for (const Receiver& r : receivers()) {
        double sum = 0.0;
        for (uint32_t i = 0; i < emitters.size(); ++i) sum += tree.probability(r.p, r.n, i);
        EXPECT_LE(sum, 1.0 + 1e-5);
        // Sampling reports exactly (bit for bit) the probability probability() gives.
        std::mt19937 rng(5);
        std::uniform_real_distribution<float> u(0.0f, 1.0f);
        const int n = 20000;
        int reached = 0;
        for (int k = 0; k < n; ++k) {
            uint32_t e = 0;
            float pmf = 0.0f;
            if (!tree.sample(r.p, r.n, u(rng), e, pmf)) continue;
            ++reached;
            ASSERT_LT(e, emitters.size());
            ASSERT_EQ(pmf, tree.probability(r.p, r.n, e));
            ASSERT_GT(pmf, 0.0f);
        }
        EXPECT_NEAR(double(reached) / n, sum, 4.0 * std::sqrt(sum * (1.0 - sum) / n) + 1e-6)
            << "at " << r.p.x << "," << r.p.y << "," << r.p.z;
        EXPECT_GT(sum, 0.5);
    }
}

TEST(LightTree, SampledFrequenciesFollowTheProbabilities) {
    const std::vector<LightBounds> emitters = random_emitters(200, 8);
    LightTree tree;
    tree.build(emitters);
    const int n = 400000;
    for (const Receiver& r : receivers()) {
        std::vector<double> observed(emitters.size(), 0.0), expected(emitters.size(), 0.0);
        for (uint32_t i = 0; i < emitters.size(); ++i) expected[i] = double(tree.probability(r.p, r.n, i)) * n;
        std::mt19937 rng(17);
        std::uniform_real_distribution<float> u(0.0f, 1.0f);
        for (int k = 0; k < n; ++k) {
            uint32_t e = 0;
            float pmf = 0.0f;
            if (tree.sample(r.p, r.n, u(rng), e, pmf)) observed[e] += 1.0;
        }
        const ChiSquare chi = chi_square(observed, expected);
        EXPECT_EQ(chi.impossible_bin, -1);
        EXPECT_GT(chi.p, 1e-4) << "chi2 " << chi.chi2 << " dof " << chi.dof;
    }
}

// The test can fail: a sampler that ignores the tree (uniform choice) is rejected by it.
TEST(LightTree, TheFrequencyTestRejectsAWrongSampler) {
    const std::vector<LightBounds> emitters = random_emitters(200, 8);
    LightTree tree;
    tree.build(emitters);
    const int n = 400000;
    const Receiver r = receivers()[0];
    std::vector<double> observed(emitters.size(), 0.0), expected(emitters.size(), 0.0);
    for (uint32_t i = 0; i < emitters.size(); ++i) expected[i] = double(tree.probability(r.p, r.n, i)) * n;
    std::mt19937 rng(17);
    std::uniform_int_distribution<uint32_t> pick(0, uint32_t(emitters.size() - 1));
    for (int k = 0; k < n; ++k) observed[pick(rng)] += 1.0;
    EXPECT_LT(chi_square(observed, expected).p, 1e-6);
}

// Zero importance only where no emitting point can reach the receiver: a one-sided emitter
// facing away, or wholly below the receiver's horizon. Checked against the exact answer for
// small triangles' corners over many random placements (a zero probability for a light that
// can light the point would bias the image).
TEST(LightTree, ImportanceIsZeroOnlyWhereNoLightCanArrive) {
    std::mt19937 rng(23);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    int zero = 0, positive = 0;
    for (int k = 0; k < 20000; ++k) {
        const vec3 a(u(rng), u(rng), u(rng)), e1 = 0.3f * vec3(u(rng), u(rng), u(rng)), e2 = 0.3f * vec3(u(rng), u(rng), u(rng));
        const vec3 c = glm::cross(e1, e2);
        if (!(glm::length(c) > 1e-4f)) continue;
        LightBounds b;
        b.lo = glm::min(a, glm::min(a + e1, a + e2));
        b.hi = glm::max(a, glm::max(a + e1, a + e2));
        b.axis = glm::normalize(c);
        b.phi = 1.0f;
        const vec3 p = 3.0f * vec3(u(rng), u(rng), u(rng));
        const vec3 n = glm::normalize(vec3(u(rng), u(rng), u(rng)));
        // Can some point of the triangle (sampled densely) light p: in front of it and above p's horizon?
        bool can = false;
        for (int i = 0; i <= 16 && !can; ++i)
            for (int j = 0; i + j <= 16 && !can; ++j) {
                const vec3 q = a + (float(i) / 16.0f) * e1 + (float(j) / 16.0f) * e2;
                can = glm::dot(b.axis, p - q) > 0.0f && glm::dot(n, q - p) > 0.0f;
            }
        const float imp = light_importance(b, p, n);
        if (can) {
            EXPECT_GT(imp, 0.0f) << k;
        }
        (imp > 0.0f ? positive : zero) += 1;
    }
    EXPECT_GT(zero, 1000);  // the bound does prune
    EXPECT_GT(positive, 1000);
}

// A scene of many small emissive quads over a floor (bench/make_many_lights.py in miniature):
// LightSampler in tree mode.
Scene many_quads(int n_side) {
    Scene scene;
    Mesh mesh;
    auto quad = [&](vec3 o, vec3 du, vec3 dv, uint32_t material) {
        const uint32_t b = uint32_t(mesh.positions.size());
        for (const vec3& p : {o, o + du, o + du + dv, o + dv}) {
            mesh.positions.push_back(p);
            mesh.normals.push_back(glm::normalize(glm::cross(du, dv)));
        }
        for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) mesh.indices.push_back(b + i);
        mesh.triangle_material.insert(mesh.triangle_material.end(), 2, material);
        mesh.triangle_primitive.insert(mesh.triangle_primitive.end(), 2, 0u);
    };
    quad(vec3(-5.0f, 0.0f, 5.0f), vec3(10.0f, 0.0f, 0.0f), vec3(0.0f, 0.0f, -10.0f), 0);  // floor facing +Y
    for (int i = 0; i < n_side; ++i)
        for (int j = 0; j < n_side; ++j) {
            const float x = -4.5f + 9.0f * float(i) / float(n_side - 1), z = -4.5f + 9.0f * float(j) / float(n_side - 1);
            // Facing down, 0.5 m over the floor, 10 cm wide.
            quad(vec3(x, 0.5f, z), vec3(0.1f, 0.0f, 0.0f), vec3(0.0f, 0.0f, 0.1f), 1 + uint32_t((i + j) % 3));
        }
    scene.meshes.push_back(mesh);
    scene.instances.push_back(Instance{});
    Material floor;
    floor.base_color = vec4(0.5f, 0.5f, 0.5f, 1.0f);
    scene.materials.push_back(floor);
    for (int k = 0; k < 3; ++k) {
        Material m;
        m.emissive = vec3(k == 0 ? 40.0f : 4.0f, k == 1 ? 20.0f : 2.0f, k == 2 ? 10.0f : 1.0f);
        m.base_color = vec4(0.0f, 0.0f, 0.0f, 1.0f);
        scene.materials.push_back(m);
    }
    for (const vec3& p : mesh.positions) scene.bounds.extend(p);
    return scene;
}

TEST(LightSamplerTree, ProbabilitiesSumToOneWhereEveryEmitterCanLight) {
    const Scene scene = many_quads(8);
    const LightSampler lights(scene, nullptr);
    const LightTree& tree = lights.tree();
    for (const vec3 p : {vec3(0.0f), vec3(3.3f, 0.0f, -2.1f), vec3(-4.9f, 0.0f, 4.9f)}) {
        double sum = 0.0;
        for (uint32_t i = 0; i < lights.emissive_triangle_count(); ++i) {
            const float pi = tree.probability(p, vec3(0.0f, 1.0f, 0.0f), i);
            EXPECT_GT(pi, 0.0f);
            sum += pi;
        }
        EXPECT_NEAR(sum, 1.0, 1e-5);
    }
}

// Seen from far, a node of emitters facing one way is not walked further: its emitters are
// chosen by power (LightTree::far_flat). Near and far, probabilities still sum to one and
// sampling reports them exactly; from 80 m every quad's probability is its power share.
TEST(LightSamplerTree, FarFlatClustersChooseByPowerAndStayConsistent) {
    const Scene scene = many_quads(8);
    const LightSampler lights(scene, nullptr);
    const LightTree& tree = lights.tree();
    const vec3 n(0.0f, 1.0f, 0.0f);
    for (const float depth : {0.2f, 3.0f, 20.0f, 80.0f}) {
        const vec3 p(0.69f, 0.5f - depth, -0.6f);  // under the quad at x 0.64-0.74, z -0.64 to -0.54
        double sum = 0.0;
        std::vector<float> prob(lights.emissive_triangle_count());
        for (uint32_t i = 0; i < prob.size(); ++i) sum += prob[i] = tree.probability(p, n, i);
        EXPECT_NEAR(sum, 1.0, 1e-5) << depth;
        std::mt19937 rng(9);
        std::uniform_real_distribution<float> u(0.0f, 1.0f);
        for (int k = 0; k < 2000; ++k) {
            uint32_t e = 0;
            float pmf = 0.0f;
            ASSERT_TRUE(tree.sample(p, n, u(rng), e, pmf));
            ASSERT_EQ(pmf, prob[e]) << depth;
        }
        if (depth == 80.0f) {
            // Materials 1..3 emit (40, 4, 4), (4, 20, 2), (4, 2, 10) on equal areas.
            double phi_sum = 0.0;
            std::vector<double> phi(prob.size());
            const Mesh& m = scene.meshes[0];
            for (uint32_t i = 0; i < prob.size(); ++i) {
                const Material& mat = scene.materials[m.triangle_material[2 + i]];
                phi_sum += phi[i] = luminance(mat.emissive);
            }
            for (uint32_t i = 0; i < prob.size(); ++i) EXPECT_NEAR(prob[i], phi[i] / phi_sum, 1e-6) << i;
        } else if (depth == 0.2f) {
            // Close under one quad: each of its triangles is far likelier than its power share
            // (at most 3 / 128).
            EXPECT_GT(*std::max_element(prob.begin(), prob.end()), 0.1f);
        }
    }
}

TEST(LightSamplerTree, TheHitEmittersPdfIsTheOneSamplingChoseItWith) {
    const Scene scene = many_quads(8);
    const LightSampler lights(scene, nullptr);
    ASSERT_EQ(lights.emissive_triangle_count(), 128u);
    std::mt19937 rng(2);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    int checked = 0;
    for (int k = 0; k < 4000; ++k) {
        const vec3 p(8.0f * u(rng) - 4.0f, 0.0f, 8.0f * u(rng) - 4.0f);
        const vec3 n(0.0f, 1.0f, 0.0f);
        LightSample ls;
        if (!lights.sample(LightSelection::tree, p, n, u(rng), vec2(u(rng), u(rng)), ls)) continue;
        // Find the emitter the sample lies on, as a BSDF ray would: intersect the plane y = 0.5.
        const float t = (0.5f - p.y) / ls.wi.y;
        ASSERT_GT(t, 0.0f);
        const vec3 q = p + t * ls.wi;
        EXPECT_NEAR(t, ls.distance, 1e-3f * ls.distance);
        uint32_t prim = UINT32_MAX;
        for (uint32_t tri = 2; tri < scene.meshes[0].triangle_count(); ++tri) {
            const Mesh& m = scene.meshes[0];
            const vec3 a = m.positions[m.indices[3 * tri]], b = m.positions[m.indices[3 * tri + 1]], c = m.positions[m.indices[3 * tri + 2]];
            const vec3 nn = glm::cross(b - a, c - a);
            const float w0 = glm::dot(glm::cross(b - a, q - a), nn), w1 = glm::dot(glm::cross(c - b, q - b), nn),
                        w2 = glm::dot(glm::cross(a - c, q - c), nn);
            if (w0 >= -1e-9f && w1 >= -1e-9f && w2 >= -1e-9f) { prim = tri; break; }
        }
        if (prim == UINT32_MAX) continue;  // on an edge, by round-off
        Hit hit;
        hit.instance = 0;
        hit.prim = prim;
        SurfaceHit s;
        s.p = q;
        const float pdf = lights.pdf_emissive(LightSelection::tree, hit, p, n, s);
        EXPECT_NEAR(pdf, ls.pdf, 2e-3f * ls.pdf) << "sample " << k;
        ++checked;
    }
    EXPECT_GT(checked, 3000);
}

// The next-event estimate of the irradiance at floor points: the tree's and the power sampler's
// agree in the mean (both unbiased), and the tree's variance is lower (it prefers the quads
// overhead).
TEST(LightSamplerTree, IrradianceEstimateAgreesWithThePowerSamplerAndHasLessVariance) {
    const Scene scene = many_quads(8);
    const LightSampler lights(scene, nullptr);
    const int n = 1 << 17;
    for (const vec3 p : {vec3(0.0f), vec3(3.3f, 0.0f, -2.1f)}) {
        double mean[2], var[2];
        for (int mode = 0; mode < 2; ++mode) {
            std::mt19937 rng(31);
            std::uniform_real_distribution<float> u(0.0f, 1.0f);
            double sum = 0.0, sum2 = 0.0;
            for (int k = 0; k < n; ++k) {
                LightSample ls;
                double x = 0.0;
                const LightSelection sel = mode == 0 ? LightSelection::tree : LightSelection::power;
                if (lights.sample(sel, p, vec3(0.0f, 1.0f, 0.0f), u(rng), vec2(u(rng), u(rng)), ls))
                    x = double(luminance(ls.radiance)) * std::max(0.0f, ls.wi.y) / double(ls.pdf);
                sum += x;
                sum2 += x * x;
            }
            mean[mode] = sum / n;
            var[mode] = sum2 / n - mean[mode] * mean[mode];
        }
        EXPECT_NEAR(mean[0], mean[1], 4.0 * std::sqrt((var[0] + var[1]) / n));
        EXPECT_LT(var[0], 0.5 * var[1]) << "tree " << var[0] << ", power " << var[1];
    }
}

// A w x h camera looking down across the many-quads floor.
FrameCamera floor_camera(int w, int h) {
    FrameCamera cam;
    cam.pose.position = dvec3(0.0, 3.0, 7.0);
    cam.pose.orientation = glm::angleAxis(-0.45, dvec3(1.0, 0.0, 0.0));
    cam.projection.width = w;
    cam.projection.height = h;
    cam.projection.yfov_rad = 0.9;
    return cam;
}

// Images: the tree and the power sampler agree within noise (both are unbiased): the two renders
// of `scene` under `env` compared block by block against the noise each render measures in its
// own half-buffers; the tree's variance must be below max_variance_ratio x the power sampler's.
void expect_images_agree(const Scene& scene, const Environment& env, int spp, double max_variance_ratio) {
    const Renderer r(scene, env);
    const FrameCamera cam = floor_camera(32, 24);
    RenderSettings st = settings(32, 24, spp, 2);
    st.half_buffers = true;
    st.light_selection = LightSelection::tree;
    const RenderOutput tree = r.render(cam, st);
    st.light_selection = LightSelection::power;
    const RenderOutput power = r.render(cam, st);
    // Sums over 4 x 4 blocks, and their variances from the halves: ((h0 - h1) / 2)^2 per pixel.
    double worst_sigmas = 0.0, var_tree = 0.0, var_power = 0.0, sum_tree = 0.0, sum_power = 0.0;
    for (int by = 0; by < 6; ++by)
        for (int bx = 0; bx < 8; ++bx) {
            double a = 0.0, b = 0.0, va = 0.0, vb = 0.0;
            for (int y = 0; y < 4; ++y)
                for (int x = 0; x < 4; ++x) {
                    const size_t i = size_t(by * 4 + y) * 32 + size_t(bx * 4 + x);
                    a += luminance(vec3(tree.rgba[i]));
                    b += luminance(vec3(power.rgba[i]));
                    va += std::pow(0.5 * luminance(tree.half[0][i] - tree.half[1][i]), 2.0);
                    vb += std::pow(0.5 * luminance(power.half[0][i] - power.half[1][i]), 2.0);
                }
            if (va + vb > 0.0) worst_sigmas = std::max(worst_sigmas, std::abs(a - b) / std::sqrt(va + vb));
            var_tree += va;
            var_power += vb;
            sum_tree += a;
            sum_power += b;
        }
    EXPECT_GT(sum_power, 0.002 * double(tree.rgba.size()));  // lit
    EXPECT_LT(worst_sigmas, 5.0);
    EXPECT_NEAR(sum_tree / sum_power, 1.0, 4.0 * std::sqrt(var_tree + var_power) / sum_power);
    EXPECT_LT(var_tree, max_variance_ratio * var_power) << "tree " << var_tree << ", power " << var_power;
}

TEST(LightSamplerTree, ImagesAgreeInTheMeanWithThePowerSampler) {
    expect_images_agree(many_quads(6), Environment::constant(vec3(0.0f)), 128, 0.5);
}

// With a sky map and a sun as well: the tree's branch and the infinite lights' (which keep
// their power shares) together, point and spot lights in the tree. The sky and the sun carry
// much of the noise here, which the tree does not change: its variance is only below the other's.
TEST(LightSamplerTree, ImagesAgreeWithAnEnvironmentMapAndPunctualLights) {
    Scene scene = many_quads(6);
    PunctualLight sun;
    sun.type = PunctualLight::Type::directional;
    sun.direction = glm::normalize(vec3(0.3f, -1.0f, -0.2f));
    sun.intensity = vec3(0.3f);
    PunctualLight point;
    point.position = vec3(2.0f, 0.3f, 1.0f);
    point.intensity = vec3(2.0f, 1.0f, 0.5f);
    PunctualLight spot;
    spot.type = PunctualLight::Type::spot;
    spot.position = vec3(-2.0f, 2.0f, 0.0f);
    spot.direction = vec3(0.0f, -1.0f, 0.0f);
    spot.intensity = vec3(5.0f);
    spot.cos_inner = 0.95f;
    spot.cos_outer = 0.85f;
    scene.lights = {sun, point, spot};
    const Environment env = Environment::studio(64, 32).scaled(0.05f);
    expect_images_agree(scene, env, 128, 1.0);
}

TEST(LightSamplerTree, DeterministicAndBatchedEqualsOnePath) {
    const Scene scene = many_quads(5);
    const Environment env = Environment::constant(vec3(0.0f));
    const Renderer r(scene, env);
    const FrameCamera cam = floor_camera(16, 12);
    RenderSettings st = settings(16, 12, 4, 3);
    st.threads = 1;
    const RenderOutput one = r.render(cam, st);
    st.threads = 2;
    const RenderOutput two = r.render(cam, st);
    ASSERT_EQ(one.rgba.size(), two.rgba.size());
    for (size_t i = 0; i < one.rgba.size(); ++i) ASSERT_EQ(one.rgba[i], two.rgba[i]) << i;
    // The batched tracer (render) against one path at a time (trace_sample), sample by sample.
    st.spp = 1;
    const RenderOutput batched = r.render(cam, st);
    for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 16; ++x) {
            const vec3 single = r.trace_sample(cam, st, x, y, 0);
            const vec4 got = batched.rgba[size_t(y) * 16 + size_t(x)];
            for (int k = 0; k < 3; ++k) ASSERT_NEAR(got[k], single[k], 1e-6f * std::max(1.0f, single[k])) << x << "," << y;
        }
}

}  // namespace
}  // namespace orbitrace::test
