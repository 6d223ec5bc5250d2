#include "denoise/denoise.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace orbitrace {

namespace {

// Regression features, centred on the pixel being estimated: 1 (the estimate itself), the
// neighbour's position relative to it (in units of the window's world size, so a plane's shading
// gradient is one coefficient), its normal's difference and its coverage's. Albedo is not among
// them: the radiance is divided by it before filtering.
constexpr int kFeatures = 8;
constexpr int kPairs = kFeatures * (kFeatures + 1) / 2;
constexpr int kTile = 32;
constexpr int kMaxCandidates = 4;  // DenoiseSettings::k
using V4 = float __attribute__((vector_size(16)));  // four floats, one SSE / NEON register

// The demodulation divisor: albedo plus a small floor, so black surfaces do not divide by zero
// (remodulating multiplies by the same number, so the floor changes nothing where nothing is
// filtered). The sky (no hit) is not demodulated.
constexpr float kAlbedoFloor = 0.01f;

struct Buffers {
    int w = 0, h = 0;
    std::vector<vec3> u[2];        // demodulated half-buffers
    std::vector<vec3> divisor;     // albedo + floor (1 for the sky)
    std::vector<float> variance;   // of one half-buffer's demodulated value, channel mean, smoothed
    std::vector<float> footprint;  // world distance between neighbouring pixels on the surface
    std::vector<uint8_t> hit;
    std::vector<vec3> position, normal, albedo;  // the features, prefiltered
    std::vector<float> coverage;
    size_t at(int x, int y) const { return size_t(y) * w + x; }
};

float mean3(const vec3& v) { return (v.x + v.y + v.z) * (1.0f / 3.0f); }

// Solves (A + ridge) x = b for a symmetric positive definite A in packed upper-triangle form,
// by Cholesky; false when it is not positive definite. inverse00 gets ((A + ridge)^-1)_00 =
// |L^-1 e0|^2: the intercept's sensitivity to a unit-weight sample at the pixel (SURE's divergence).
using Coefficients = std::array<vec3, kFeatures>;  // per colour channel, one per feature

bool solve_normal_equations(const std::array<double, kPairs>& packed, const std::array<dvec3, kFeatures>& b,
                            double ridge, Coefficients& coef, double& inverse00) {
    double a[kFeatures][kFeatures];
    for (int i = 0, k = 0; i < kFeatures; ++i)
        for (int j = i; j < kFeatures; ++j, ++k) a[i][j] = a[j][i] = packed[size_t(k)];
    for (int i = 1; i < kFeatures; ++i) a[i][i] += ridge;  // not on the intercept: no bias towards 0
    double l[kFeatures][kFeatures] = {};
    for (int j = 0; j < kFeatures; ++j) {
        double d = a[j][j];
        for (int k = 0; k < j; ++k) d -= l[j][k] * l[j][k];
        if (!(d > 1e-300)) return false;
        l[j][j] = std::sqrt(d);
        for (int i = j + 1; i < kFeatures; ++i) {
            double s = a[i][j];
            for (int k = 0; k < j; ++k) s -= l[i][k] * l[j][k];
            l[i][j] = s / l[j][j];
        }
    }
    dvec3 y[kFeatures];
    for (int i = 0; i < kFeatures; ++i) {
        dvec3 s = b[size_t(i)];
        for (int k = 0; k < i; ++k) s -= l[i][k] * y[k];
        y[i] = s / l[i][i];
    }
    dvec3 x[kFeatures];
    for (int i = kFeatures - 1; i >= 0; --i) {
        dvec3 s = y[i];
        for (int k = i + 1; k < kFeatures; ++k) s -= l[k][i] * x[k];
        x[i] = s / l[i][i];
    }
    for (int i = 0; i < kFeatures; ++i) coef[size_t(i)] = vec3(x[i]);
    double z[kFeatures];
    inverse00 = 0.0;
    for (int i = 0; i < kFeatures; ++i) {
        double s = i == 0 ? 1.0 : 0.0;
        for (int k = 0; k < i; ++k) s -= l[i][k] * z[k];
        z[i] = s / l[i][i];
        inverse00 += z[i] * z[i];
    }
    return true;
}

Buffers prepare(const DenoiseInput& in, const DenoiseSettings& st) {
    Buffers b;
    b.w = in.width;
    b.h = in.height;
    const size_t n = size_t(b.w) * b.h;
    for (auto& u : b.u) u.resize(n);
    b.divisor.resize(n);
    b.variance.resize(n);
    b.footprint.resize(n);
    b.hit.resize(n);
    std::vector<float> raw_variance(n);
    for (size_t i = 0; i < n; ++i) {
        b.hit[i] = in.coverage[i] > 0.0f;
        // A partly covered pixel's reflected radiance is its coverage times the mean over its hits:
        // divided by the coverage too, it is the surface's, comparable with its covered neighbours'
        // (and filtered with them); multiplied back, the sky's share stays the pixel's own.
        const float cover = st.coverage_demodulate && b.hit[i] ? in.coverage[i] : 1.0f;
        b.divisor[i] = b.hit[i] ? (in.albedo[i] + vec3(kAlbedoFloor)) * cover : vec3(1.0f);
        for (int h = 0; h < 2; ++h) b.u[h][i] = in.half[h][i] / b.divisor[i];
        const vec3 d = b.u[0][i] - b.u[1][i];
        raw_variance[i] = 0.5f * mean3(d * d);  // E[(a - b)^2] = 2 var(half)
    }
    // One pixel's (a - b)^2 is a chi-square of one degree of freedom per channel: smoothed over
    // 5x5 pixels (Rousselle 2012 smooths the sample variance the same way), of the same kind (sky,
    // partly covered, covered): a barely covered pixel's demodulated variance is many times its
    // covered neighbours', and would make them look noisier than they are.
    constexpr int r = 2;
    auto kind = [&](size_t i) { return !st.coverage_demodulate ? 0 : in.coverage[i] <= 0.0f ? 0 : in.coverage[i] < 1.0f ? 1 : 2; };
    for (int y = 0; y < b.h; ++y)
        for (int x = 0; x < b.w; ++x) {
            float s = 0.0f;
            int count = 0;
            const int own = kind(b.at(x, y));
            for (int dy = -r; dy <= r; ++dy)
                for (int dx = -r; dx <= r; ++dx) {
                    const int qx = x + dx, qy = y + dy;
                    if (qx < 0 || qy < 0 || qx >= b.w || qy >= b.h || kind(b.at(qx, qy)) != own) continue;
                    s += raw_variance[b.at(qx, qy)];
                    ++count;
                }
            b.variance[b.at(x, y)] = s / float(count);
        }
    // The features, prefiltered: at an edge each sample sees one surface or the other, so a
    // pixel's mean position, normal and coverage carry the noise of the mix (NFOR prefilters its
    // features for the same reason). A box over the (2r+1)^2 neighbours of the same hit state.
    b.position.resize(n);
    b.normal.resize(n);
    b.albedo.resize(n);
    b.coverage.resize(n);
    const int fr = std::max(0, st.feature_radius);
    for (int y = 0; y < b.h; ++y)
        for (int x = 0; x < b.w; ++x) {
            const size_t i = b.at(x, y);
            vec3 sp(0.0f), sn(0.0f), sa(0.0f);
            float sc = 0.0f;
            int count = 0;
            for (int dy = -fr; dy <= fr; ++dy)
                for (int dx = -fr; dx <= fr; ++dx) {
                    const int qx = x + dx, qy = y + dy;
                    if (qx < 0 || qy < 0 || qx >= b.w || qy >= b.h) continue;
                    const size_t j = b.at(qx, qy);
                    if (b.hit[j] != b.hit[i]) continue;
                    sp += in.position[j];
                    sn += in.normal[j];
                    sa += in.albedo[j];
                    sc += in.coverage[j];
                    ++count;
                }
            b.position[i] = sp / float(count);
            b.normal[i] = glm::length2(sn) > 0.0f ? glm::normalize(sn) : vec3(0.0f);
            b.albedo[i] = sa / float(count);
            b.coverage[i] = sc / float(count);
        }
    // A pixel's world footprint: the nearest of its four neighbours on a surface (the one across an
    // edge is farther). Scales positions so that the regression and the plane test are per pixel.
    for (int y = 0; y < b.h; ++y)
        for (int x = 0; x < b.w; ++x) {
            const size_t i = b.at(x, y);
            float best = std::numeric_limits<float>::infinity();
            if (b.hit[i]) {
                const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
                for (int k = 0; k < 4; ++k) {
                    if (nx[k] < 0 || ny[k] < 0 || nx[k] >= b.w || ny[k] >= b.h) continue;
                    const size_t j = b.at(nx[k], ny[k]);
                    if (b.hit[j]) best = std::min(best, glm::length(b.position[j] - b.position[i]));
                }
            }
            const float floor = 1e-6f * (1.0f + glm::length(b.position[i]));
            b.footprint[i] = std::isfinite(best) ? std::max(best, floor) : floor;
        }
    return b;
}

// exp(x) for x <= 0, to about 2e-6 relative: 2^(x log2 e), the exponent built from the nearest
// integer and the remaining fraction (within +-1/2) by its Taylor series to degree 6. Branch-free
// and the same bits on every thread; the weights need no more, and std::exp took a large share of
// the time. Below -87 it is 0-ish (2^-125.5).
inline float exp_neg(float x) {
    const float t = std::max(x, -87.0f) * 1.44269504f;  // log2(e)
    const float fi = std::floor(t + 0.5f);
    const float f = (t - fi) * 0.693147181f;  // e^f = 2^(t - fi), |f| <= ln(2) / 2
    float p = 1.0f / 720.0f;
    p = p * f + 1.0f / 120.0f;
    p = p * f + 1.0f / 24.0f;
    p = p * f + 1.0f / 6.0f;
    p = p * f + 0.5f;
    p = p * f + 1.0f;
    p = p * f + 1.0f;
    const int32_t bits = (int32_t(fi) + 127) << 23;
    float scale;
    std::memcpy(&scale, &bits, sizeof scale);
    return p * scale;
}

// One tile of pixels: for every offset in the window, the NL-means distances of both half-buffers'
// patches (once, for every bandwidth: a bandwidth k only divides the distance by k^2), and with
// them the weights of every candidate bandwidth and half (the weights of one half filter the
// other: cross filtering keeps the weights independent of the noise they average), times the
// feature weights, computed once. The first pass (predict = false) solves each pixel's weighted
// least squares into coef; the second (NFOR's collaborative reconstruction) averages, for each
// pixel, what the regressions of every window it lies in predict for it, with the same weights:
// each pixel is estimated by up to (2r+1)^2 fits instead of one. coef and out are indexed
// [candidate * 2 + half].
void denoise_tile(const Buffers& b, const DenoiseSettings& st, int candidates, int x0, int y0, int x1, int y1,
                  bool predict, std::vector<Coefficients>* coef, std::vector<float>* divergence, std::vector<vec3>* out) {
    const int tw = x1 - x0, th = y1 - y0;
    const int R = st.window_radius, P = st.patch_radius;
    const int ew = tw + 2 * P, eh = th + 2 * P;  // the tile grown by the patch radius
    const int systems = 2 * candidates;
    // float sums: at most (2R+1)^2 terms of features within [-2, 2], far from float's limits; the
    // solve is in double. The full 8x8 (not the upper triangle), as rows of two 4-float vectors
    // (GCC / Clang vector extensions: the compiler did not vectorise the scalar loops).
    struct Fit {
        V4 xtx[kFeatures][2];  // row i: sum of w f_i f_0..3, w f_i f_4..7
        V4 xty[3][2];          // per channel: sum of w c f_0..3, w c f_4..7
        float weight;
    };
    struct Prediction {
        float sum[3];
        float weight;
    };
    std::vector<Fit> fits;
    std::vector<Prediction> preds;
    if (predict) preds.assign(size_t(tw) * th * systems, Prediction{});
    else fits.assign(size_t(tw) * th * systems, Fit{});
    std::vector<float> term(size_t(ew) * eh), rows(size_t(tw) * eh), dist[2];
    for (auto& d : dist) d.resize(size_t(tw) * th);
    auto clamp_x = [&](int x) { return std::clamp(x, 0, b.w - 1); };
    auto clamp_y = [&](int y) { return std::clamp(y, 0, b.h - 1); };
    float inv_k2[kMaxCandidates];
    float gate[kMaxCandidates], min_gate = 1.0f;
    for (int c = 0; c < candidates; ++c) {
        inv_k2[c] = 1.0f / (st.k[size_t(c)] * st.k[size_t(c)]);
        gate[c] = st.gate[size_t(c)];
        min_gate = std::min(min_gate, gate[c]);
    }
    const float patch_area = float((2 * P + 1) * (2 * P + 1));
    const float cov_scale = st.coverage_sigma > 0.0f ? 1.0f / (2.0f * st.coverage_sigma * st.coverage_sigma) : 0.0f;
    const float ln_min_weight = -9.2103404f;  // ln(1e-4): lighter neighbours are skipped

    for (int dy = -R; dy <= R; ++dy)
        for (int dx = -R; dx <= R; ++dx) {
            float spatial_log_w[kMaxCandidates];  // a candidate's spatial kernel, if it has one
            for (int c = 0; c < candidates; ++c) {
                const float sigma = st.spatial[size_t(c)];
                spatial_log_w[c] = sigma > 0.0f ? -float(dx * dx + dy * dy) / (2.0f * sigma * sigma) : 0.0f;
            }
            // Patch distances (in units of k = 1), one half-buffer at a time.
            for (int h = 0; h < 2; ++h) {
                const std::vector<vec3>& u = b.u[h];
                for (int ey = 0; ey < eh; ++ey) {
                    const int py = clamp_y(y0 + ey - P), qy = clamp_y(y0 + ey - P + dy);
                    for (int ex = 0; ex < ew; ++ex) {
                        const size_t p = b.at(clamp_x(x0 + ex - P), py);
                        const size_t q = b.at(clamp_x(x0 + ex - P + dx), qy);
                        const float vp = b.variance[p], vq = b.variance[q];
                        const vec3 d = u[p] - u[q];
                        const float num = mean3(d * d) - st.alpha * (vp + std::min(vp, vq));
                        // Clamped: the running box sums below subtract, and inf - inf would be NaN.
                        term[size_t(ey) * ew + ex] = std::min(num / (1e-10f + (vp + vq)), 1e6f);
                    }
                }
                for (int ey = 0; ey < eh; ++ey) {  // box filter: rows, then columns
                    float s = 0.0f;
                    for (int ex = 0; ex < 2 * P + 1; ++ex) s += term[size_t(ey) * ew + ex];
                    for (int tx = 0; tx < tw; ++tx) {
                        rows[size_t(ey) * tw + tx] = s;
                        if (tx + 1 < tw) s += term[size_t(ey) * ew + tx + 2 * P + 1] - term[size_t(ey) * ew + tx];
                    }
                }
                for (int tx = 0; tx < tw; ++tx) {
                    float s = 0.0f;
                    for (int ey = 0; ey < 2 * P + 1; ++ey) s += rows[size_t(ey) * tw + tx];
                    for (int ty = 0; ty < th; ++ty) {
                        dist[h][size_t(ty) * tw + tx] = std::max(0.0f, s / patch_area);
                        if (ty + 1 < th) s += rows[size_t(ty + 2 * P + 1) * tw + tx] - rows[size_t(ty) * tw + tx];
                    }
                }
            }
            // Feature weights and the regression sums.
            for (int ty = 0; ty < th; ++ty) {
                const int y = y0 + ty, qy = y + dy;
                if (qy < 0 || qy >= b.h) continue;
                for (int tx = 0; tx < tw; ++tx) {
                    const int x = x0 + tx, qx = x + dx;
                    if (qx < 0 || qx >= b.w) continue;
                    const size_t p = b.at(x, y), q = b.at(qx, qy);
                    if (b.hit[p] != b.hit[q]) continue;  // never mix the sky and a surface
                    // ln of the feature weight: of the geometry (depth, normal), scaled by each
                    // candidate's gate, and of the material (albedo, coverage)
                    float geometry_log_w = 0.0f, material_log_w = 0.0f;
                    float f[kFeatures] = {1.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
                    if (b.hit[p]) {
                        const vec3 dp = b.position[q] - b.position[p];
                        const vec3 np = b.normal[p], nq = b.normal[q];
                        const float fp = b.footprint[p];
                        // Distance from either pixel's tangent plane: an edge in depth, or a crease.
                        const float plane = std::max(std::abs(glm::dot(dp, np)), std::abs(glm::dot(dp, nq))) / (fp * st.plane_sigma);
                        const float bend = std::max(0.0f, 1.0f - glm::dot(np, nq)) / st.normal_sigma;
                        const vec3 da = b.albedo[q] - b.albedo[p];
                        const float albedo = glm::dot(da, da) / (2.0f * st.albedo_sigma * st.albedo_sigma);
                        const float dc = b.coverage[q] - b.coverage[p];
                        geometry_log_w = -(0.5f * plane * plane + bend);
                        // With the coverage demodulated, a less covered pixel learns from a more
                        // covered neighbour freely, not the other way round (its value is noisier
                        // and its features a mix).
                        const float gated_dc = st.coverage_demodulate && st.coverage_one_way ? std::min(dc, 0.0f) : dc;
                        material_log_w = -(albedo + gated_dc * gated_dc * cov_scale);
                        if (geometry_log_w * min_gate + material_log_w < ln_min_weight) continue;
                        const float scale = 1.0f / (fp * float(R + 1));
                        f[1] = dp.x * scale;
                        f[2] = dp.y * scale;
                        f[3] = dp.z * scale;
                        f[4] = nq.x - np.x;
                        f[5] = nq.y - np.y;
                        f[6] = nq.z - np.z;
                        f[7] = dc;
                    }
                    const size_t t = size_t(ty) * tw + tx;
                    const V4 f_lo = {f[0], f[1], f[2], f[3]}, f_hi = {f[4], f[5], f[6], f[7]};
                    // In the second pass, p's features relative to q, in q's window units: the
                    // input of q's regression that predicts p.
                    float g[kFeatures] = {1.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
                    if (predict && b.hit[p]) {
                        for (int i = 1; i < kFeatures; ++i) g[i] = -f[i];
                        const float rescale = b.footprint[p] / b.footprint[q];  // f is in p's window units
                        for (int i = 1; i <= 3; ++i) g[i] *= rescale;
                    }
                    for (int c = 0; c < candidates; ++c)
                        for (int h = 0; h < 2; ++h) {
                            const float log_w = geometry_log_w * gate[c] + material_log_w + spatial_log_w[c] - dist[1 - h][t] * inv_k2[c];
                            if (log_w < ln_min_weight) continue;
                            const float w = exp_neg(log_w);
                            const int sys = c * 2 + h;
                            if (predict) {
                                Prediction& a = preds[t * size_t(systems) + size_t(sys)];
                                const Coefficients& k = coef[sys][q];
                                vec3 v(0.0f);
                                for (int i = 0; i < kFeatures; ++i) v += k[size_t(i)] * g[i];
                                a.weight += w;
                                for (int ch = 0; ch < 3; ++ch) a.sum[ch] += w * v[ch];
                                continue;
                            }
                            Fit& a = fits[t * size_t(systems) + size_t(sys)];
                            a.weight += w;
                            for (int i = 0; i < kFeatures; ++i) {
                                const float wi = w * f[i];
                                a.xtx[i][0] += wi * f_lo;
                                a.xtx[i][1] += wi * f_hi;
                            }
                            const vec3 col = b.u[h][q];
                            for (int ch = 0; ch < 3; ++ch) {
                                const float wc = w * col[ch];
                                a.xty[ch][0] += wc * f_lo;
                                a.xty[ch][1] += wc * f_hi;
                            }
                        }
                }
            }
        }

    for (int ty = 0; ty < th; ++ty)
        for (int tx = 0; tx < tw; ++tx) {
            const size_t t = size_t(ty) * tw + tx, p = b.at(x0 + tx, y0 + ty);
            for (int sys = 0; sys < systems; ++sys) {
                const int h = sys & 1;
                if (predict) {
                    const Prediction& a = preds[t * size_t(systems) + size_t(sys)];
                    const vec3 est = a.weight > 0.0f ? vec3(a.sum[0], a.sum[1], a.sum[2]) / a.weight : coef[sys][p][0];
                    out[sys][p] = glm::max(est, vec3(0.0f));  // demodulated
                    continue;
                }
                const Fit& a = fits[t * size_t(systems) + size_t(sys)];
                Coefficients& c = coef[sys][p];
                c.fill(vec3(0.0f));
                c[0] = b.u[h][p];
                divergence[sys][p] = 1.0f;
                if (!(a.weight > 0.0f)) continue;
                std::array<double, kPairs> packed;
                std::array<dvec3, kFeatures> rhs;
                for (int i = 0, k = 0; i < kFeatures; ++i) {
                    rhs[size_t(i)] = dvec3(a.xty[0][i / 4][i % 4], a.xty[1][i / 4][i % 4], a.xty[2][i / 4][i % 4]);
                    for (int j = i; j < kFeatures; ++j, ++k) packed[size_t(k)] = a.xtx[i][j / 4][j % 4];
                }
                // The ridge keeps features that do not vary in the window (a flat wall's normal)
                // from making the system singular; relative to the weight, so it is scale-free.
                // The pixel's own weight is 1 (no feature difference, a patch distance <= 0).
                double inverse00 = 0.0;
                if (solve_normal_equations(packed, rhs, 1e-3 * double(a.weight), c, inverse00)) {
                    divergence[sys][p] = float(std::min(1.0, inverse00));
                } else {
                    c.fill(vec3(0.0f));
                    c[0] = vec3(rhs[0] / double(a.weight));  // the weighted mean
                    divergence[sys][p] = 1.0f / a.weight;
                }
            }
        }
}

}  // namespace

std::vector<vec3> denoise(const DenoiseInput& in, const DenoiseSettings& st) {
    const size_t n = size_t(std::max(0, in.width)) * size_t(std::max(0, in.height));
    auto check = [&](size_t size, const char* what) {
        if (size != n) throw std::invalid_argument(std::string("denoise: ") + what + " has the wrong pixel count");
    };
    check(in.half[0].size(), "half[0]");
    check(in.half[1].size(), "half[1]");
    check(in.albedo.size(), "albedo");
    check(in.normal.size(), "normal");
    check(in.position.size(), "position");
    check(in.coverage.size(), "coverage");
    if (!in.emitted.empty()) check(in.emitted.size(), "emitted");
    if (st.window_radius < 0 || st.patch_radius < 0 || !(st.k[0] > 0.0f))
        throw std::invalid_argument("denoise: window and patch radii must be >= 0 and k > 0");
    for (size_t c = 0; c < st.k.size(); ++c)
        if (!(st.k[c] >= 0.0f) || !(st.gate[c] >= 0.0f) || !(st.spatial[c] >= 0.0f))
            throw std::invalid_argument("denoise: every k, gate and spatial must be >= 0");
    std::vector<vec3> out(n);
    if (n == 0) return out;
    const Buffers b = prepare(in, st);
    const int tiles_x = (in.width + kTile - 1) / kTile, tiles_y = (in.height + kTile - 1) / kTile;
    tbb::task_arena arena(st.threads > 0 ? st.threads : tbb::task_arena::automatic);
    // Several candidate filters (bandwidths, feature gates, spatial kernels: DenoiseSettings), and
    // per pixel the one whose filtered halves agree best with the *other* half's raw values
    // (E[(F_a - u_b)^2] = MSE(F_a) + var(u_b) where the two are independent, and var(u_b) is the
    // same for every candidate; F_a's weights come from half b, so they are not quite), the
    // comparison summed over (2 selection_radius + 1)^2 pixels: NFOR's per-pixel selection, with
    // the cross-half error standing in for SURE (or SURE, DenoiseSettings::sure).
    int candidates = 0;
    while (candidates < kMaxCandidates && st.k[size_t(candidates)] > 0.0f) ++candidates;
    const int systems = 2 * candidates;
    std::vector<vec3> filtered[2 * kMaxCandidates];
    std::vector<Coefficients> coef[2 * kMaxCandidates];
    std::vector<float> divergence[2 * kMaxCandidates];
    for (int s = 0; s < systems; ++s) {
        coef[s].resize(n);
        divergence[s].resize(n);
        filtered[s].resize(n);
    }
    for (const bool predict : {false, true})  // every fit is made before any is used
        arena.execute([&] {
            tbb::parallel_for(tbb::blocked_range<int>(0, tiles_x * tiles_y, 1), [&](const tbb::blocked_range<int>& r) {
                for (int t = r.begin(); t != r.end(); ++t) {
                    const int x0 = (t % tiles_x) * kTile, y0 = (t / tiles_x) * kTile;
                    denoise_tile(b, st, candidates, x0, y0, std::min(x0 + kTile, in.width), std::min(y0 + kTile, in.height),
                                 predict, coef, divergence, filtered);
                }
            });
        });
    // Each candidate's cross-half squared error, box-summed over (2 selection_radius + 1)^2 pixels
    // (clamped at the borders), the smallest chosen.
    const int sr = std::max(0, st.selection_radius);
    std::vector<float> error(n), rows(n), best(n, std::numeric_limits<float>::infinity());
    std::vector<uint8_t> choice(n, 0);
    // The raw halves are a candidate too (the last, `no_filter`): where every filter's bias exceeds
    // the noise it removes, the pixel keeps its own value. Its error is the same formula with the
    // halves themselves as the filtered values: 2 (u0 - u1)^2, whose expectation 4 var(u) is what
    // the filters' comes to without bias and without filtering.
    const int no_filter = st.raw_candidate ? candidates : -1;
    const int choices = candidates + (st.raw_candidate ? 1 : 0);
    for (int c = 0; choices > 1 && c < choices; ++c) {
        for (size_t i = 0; i < n; ++i) {
            if (c == no_filter) {
                const vec3 d = b.u[0][i] - b.u[1][i];
                error[i] = st.raw_factor * mean3(d * d);
            } else if (st.sure) {
                // SURE: half h's filter is linear in half h (its weights come from the other), so
                // E[(F - u)^2] = MSE(F) + var(u) - 2 var(u) dF/du, dF/du its own fit's (the
                // collaborative pass averages fits of about the same sensitivity).
                const vec3 d0 = filtered[2 * c][i] - b.u[0][i], d1 = filtered[2 * c + 1][i] - b.u[1][i];
                error[i] = mean3(d0 * d0 + d1 * d1) + 2.0f * b.variance[i] * (divergence[2 * c][i] + divergence[2 * c + 1][i]);
            } else {
                const vec3 d0 = filtered[2 * c][i] - b.u[1][i], d1 = filtered[2 * c + 1][i] - b.u[0][i];
                error[i] = mean3(d0 * d0 + d1 * d1);
            }
        }
        for (int y = 0; y < in.height; ++y)
            for (int x = 0; x < in.width; ++x) {
                float s = 0.0f;
                for (int dx = -sr; dx <= sr; ++dx) s += error[b.at(std::clamp(x + dx, 0, in.width - 1), y)];
                rows[b.at(x, y)] = s;
            }
        for (int y = 0; y < in.height; ++y)
            for (int x = 0; x < in.width; ++x) {
                float s = 0.0f;
                for (int dy = -sr; dy <= sr; ++dy) s += rows[b.at(x, std::clamp(y + dy, 0, in.height - 1))];
                const size_t i = b.at(x, y);
                if (s < best[i]) {
                    best[i] = s;
                    choice[i] = uint8_t(c);
                }
            }
    }
    for (size_t i = 0; i < n; ++i) {
        const int c = choice[i];
        out[i] = c == no_filter ? 0.5f * (in.half[0][i] + in.half[1][i])  // exactly the raw value
                                : 0.5f * (filtered[2 * c][i] + filtered[2 * c + 1][i]) * b.divisor[i];
    }
    if (!in.emitted.empty())
        for (size_t i = 0; i < n; ++i) out[i] += in.emitted[i];
    return out;
}

void denoise_render_output(RenderOutput& out, const DenoiseSettings& settings) {
    const size_t n = out.rgba.size();
    if (out.albedo.size() != n || out.half[0].size() != n)
        throw std::invalid_argument("denoise_render_output: the frame was rendered without AOVs or half-buffers");
    std::vector<float> coverage(n);
    out.noisy.resize(n);
    for (size_t i = 0; i < n; ++i) {
        coverage[i] = out.rgba[i].a;
        out.noisy[i] = vec3(out.rgba[i]);
    }
    DenoiseInput in;
    in.width = out.width;
    in.height = out.height;
    in.half[0] = out.half[0];
    in.half[1] = out.half[1];
    in.albedo = out.albedo;
    in.normal = out.normal;
    in.position = out.position;
    in.coverage = coverage;
    in.emitted = out.emitted;
    const std::vector<vec3> clean = denoise(in, settings);
    for (size_t i = 0; i < n; ++i) out.rgba[i] = vec4(clean[i], out.rgba[i].a);
}

}  // namespace orbitrace
