#include "denoise/denoise.h"

#include "core/math.h"
#include "core/simd.h"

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
    std::vector<float> position_c[3], normal_c[3], albedo_c[3];  // the same, one plane per component
    std::vector<float> u_c[2][3];  // u, one plane per channel
    std::vector<int32_t> hit_c;  // hit, as wide as a float (for the loops the compiler vectorises)
    std::vector<float> coverage;
    // The regression's features and values are finite at this pixel and its neighbours' (every
    // position, normal, coverage and half-buffer value finite, positions within 1e15): a weight of
    // 0 times any of them is 0 (denoise_tile's sums of every system at once rely on it).
    std::vector<uint8_t> bounded;
    size_t at(int x, int y) const { return size_t(y) * w + x; }
};

float mean3(const vec3& v) { return (v.x + v.y + v.z) * (1.0f / 3.0f); }

using Coefficients = std::array<vec3, kFeatures>;  // per colour channel, one per feature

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
    for (int c = 0; c < 3; ++c) {
        b.position_c[c].resize(n);
        b.normal_c[c].resize(n);
        b.albedo_c[c].resize(n);
        for (size_t i = 0; i < n; ++i) {
            b.position_c[c][i] = b.position[i][c];
            b.normal_c[c][i] = b.normal[i][c];
            b.albedo_c[c][i] = b.albedo[i][c];
        }
    }
    for (int h = 0; h < 2; ++h)
        for (int c = 0; c < 3; ++c) {
            b.u_c[h][c].resize(n);
            for (size_t i = 0; i < n; ++i) b.u_c[h][c][i] = b.u[h][i][c];
        }
    b.hit_c.assign(b.hit.begin(), b.hit.end());
    b.bounded.resize(n);
    for (size_t i = 0; i < n; ++i) {
        bool ok = std::isfinite(b.coverage[i]);
        for (int c = 0; c < 3; ++c)
            ok = ok && std::abs(b.position[i][c]) < 1e15f && std::isfinite(b.normal[i][c]) && std::isfinite(b.u[0][i][c]) &&
                 std::isfinite(b.u[1][i][c]);
        b.bounded[i] = ok;
    }
    return b;
}

// e^f for |f| <= ln(2) / 2 by its Taylor series to degree 6 (Horner): exp_neg's fraction, one
// body for the scalar and the lane-wise exp_neg, so that both give the same bits. By reference:
// an 8-lane vector returned by value has another ABI with AVX than without (-Wpsabi).
template <class T>
inline void exp_taylor6(const T& f, T& p) {
    p = T{} + 1.0f / 720.0f;
    p = p * f + 1.0f / 120.0f;
    p = p * f + 1.0f / 24.0f;
    p = p * f + 1.0f / 6.0f;
    p = p * f + 0.5f;
    p = p * f + 1.0f;
    p = p * f + 1.0f;
}

// exp(x) for x <= 0, to about 2e-6 relative: 2^(x log2 e), the exponent built from the nearest
// integer and the remaining fraction (within +-1/2) by its Taylor series to degree 6. Branch-free
// and the same bits on every thread; the weights need no more, and std::exp took a large share of
// the time. Below -87 it is 0-ish (2^-125.5).
inline float exp_neg(float x) {
    const float t = std::max(x, -87.0f) * 1.44269504f;  // log2(e)
    const float fi = std::floor(t + 0.5f);
    const float f = (t - fi) * 0.693147181f;  // e^f = 2^(t - fi), |f| <= ln(2) / 2
    float p;
    exp_taylor6(f, p);
    const int32_t bits = (int32_t(fi) + 127) << 23;
    float scale;
    std::memcpy(&scale, &bits, sizeof scale);
    return p * scale;
}

// Eight floats, one lane per system (candidate * 2 + half): the weights and regression sums of every
// candidate and half for one neighbour at once, in the same operations, so the same bits, as one
// system at a time. GCC / Clang vector extensions; denoise_tile is compiled for AVX-512, AVX2 and
// baseline x86-64 (ORBITRACE_SIMD_CLONES), where a V8 is two SSE registers. Passed by reference
// only: a 32-byte vector passed by value has another ABI with AVX than without (-Wpsabi). Aligned
// to 32 explicitly: without AVX GCC gives the type 16, so its vectors would be allocated at 16 and
// the AVX clones' aligned loads would fault.
constexpr int kLanes = 2 * kMaxCandidates;
using V8 = float __attribute__((vector_size(4 * kLanes), aligned(4 * kLanes)));
using V8i = int32_t __attribute__((vector_size(4 * kLanes), aligned(4 * kLanes)));

// One pixel's regression coefficients for every system: k[feature][channel], lane = system.
struct LaneCoefficients {
    V8 k[kFeatures][3];
};

// Solves (A + ridge) x = b for a symmetric positive definite A (xtx: the upper triangle, row by
// row), by Cholesky in double, for every lane's system at once: each lane's operations are one
// scalar solve's in its order (so its bits). ok (all bits set) where A + ridge was positive
// definite; a lane that was not goes on with NaNs, which nothing reads. inverse00 gets
// ((A + ridge)^-1)_00 = |L^-1 e0|^2: the intercept's sensitivity to a unit-weight sample at the
// pixel (SURE's divergence).
using V8d = double __attribute__((vector_size(8 * kLanes), aligned(8 * kLanes)));
using V8l = int64_t __attribute__((vector_size(8 * kLanes), aligned(8 * kLanes)));

inline void solve_normal_equations(const V8 (&xtx)[kPairs], const V8 (&xty)[3][kFeatures], const V8d& ridge,
                                   V8d (&x)[kFeatures][3], V8d& inverse00, V8l& ok) {
    V8d a[kFeatures][kFeatures];
    for (int i = 0, k = 0; i < kFeatures; ++i)
        for (int j = i; j < kFeatures; ++j, ++k) a[i][j] = a[j][i] = __builtin_convertvector(xtx[k], V8d);
    for (int i = 1; i < kFeatures; ++i) a[i][i] += ridge;  // not on the intercept: no bias towards 0
    V8d l[kFeatures][kFeatures] = {};
    ok = V8d{} == V8d{};
    for (int j = 0; j < kFeatures; ++j) {
        V8d d = a[j][j];
        for (int k = 0; k < j; ++k) d -= l[j][k] * l[j][k];
        ok &= d > 1e-300;
        for (int lane = 0; lane < kLanes; ++lane) l[j][j][lane] = std::sqrt(d[lane]);
        for (int i = j + 1; i < kFeatures; ++i) {
            V8d s = a[i][j];
            for (int k = 0; k < j; ++k) s -= l[i][k] * l[j][k];
            l[i][j] = s / l[j][j];
        }
    }
    V8d y[kFeatures][3];
    for (int ch = 0; ch < 3; ++ch) {
        for (int i = 0; i < kFeatures; ++i) {
            V8d s = __builtin_convertvector(xty[ch][i], V8d);
            for (int k = 0; k < i; ++k) s -= l[i][k] * y[k][ch];
            y[i][ch] = s / l[i][i];
        }
        for (int i = kFeatures - 1; i >= 0; --i) {
            V8d s = y[i][ch];
            for (int k = i + 1; k < kFeatures; ++k) s -= l[k][i] * x[k][ch];
            x[i][ch] = s / l[i][i];
        }
    }
    V8d z[kFeatures];
    inverse00 = V8d{};
    for (int i = 0; i < kFeatures; ++i) {
        V8d s = V8d{} + (i == 0 ? 1.0 : 0.0);
        for (int k = 0; k < i; ++k) s -= l[i][k] * z[k];
        z[i] = s / l[i][i];
        inverse00 += z[i] * z[i];
    }
}

// exp_neg of every lane, by the scalar one's operations in its order (the same bits): its floor is
// the truncation, less one where that is above (exact within the clamped range).
inline void exp_neg(const V8& x, V8& out) {
    const V8 lo = V8{} - 87.0f;
    const V8 t = (x < lo ? lo : x) * 1.44269504f;  // std::max(x, -87)
    const V8 y = t + 0.5f;
    V8i i = __builtin_convertvector(y, V8i);
    V8 fi = __builtin_convertvector(i, V8);
    const V8i above = fi > y;
    fi = above ? fi - 1.0f : fi;
    i += above;  // -1 where above
    const V8 f = (t - fi) * 0.693147181f;
    V8 p;
    exp_taylor6(f, p);
    const V8i bits = (i + 127) << 23;
    V8 scale;
    std::memcpy(&scale, &bits, sizeof scale);
    out = p * scale;
}

// One tile of pixels: for every offset in the window, the NL-means distances of both half-buffers'
// patches (once, for every bandwidth: a bandwidth k only divides the distance by k^2), and with
// them the weights of every candidate bandwidth and half (the weights of one half filter the
// other: cross filtering keeps the weights independent of the noise they average), times the
// feature weights, computed once. The first pass (predict = false) solves each pixel's weighted
// least squares into coef; the second (NFOR's collaborative reconstruction) averages, for each
// pixel, what the regressions of every window it lies in predict for it, with the same weights:
// each pixel is estimated by up to (2r+1)^2 fits instead of one. coef's lanes and out are indexed
// [candidate * 2 + half]. Every system's weight and sums for a neighbour are one V8 (a lane each).
ORBITRACE_SIMD_CLONES void denoise_tile(const Buffers& b, const DenoiseSettings& st, int candidates, int x0, int y0, int x1,
                                        int y1, bool predict, std::vector<LaneCoefficients>& coef,
                                        std::vector<float>* divergence, std::vector<vec3>* out) {
    const int tw = x1 - x0, th = y1 - y0;
    const int R = st.window_radius, P = st.patch_radius;
    const int ew = tw + 2 * P, eh = th + 2 * P;  // the tile grown by the patch radius
    const int systems = 2 * candidates;
    // float sums: at most (2R+1)^2 terms of features within [-2, 2], far from float's limits; the
    // solve is in double. The upper triangle of X^T W X, row by row as solve_normal_equations packs
    // it (its first element, the sum of w f_0 f_0 = w, is the weight sum), and X^T W y per channel.
    struct Fit {
        V8 xtx[kPairs];
        V8 xty[3][kFeatures];
    };
    struct Prediction {
        V8 sum[3];
        V8 weight;
    };
    std::vector<Fit> fits;
    std::vector<Prediction> preds;
    if (predict) preds.assign(size_t(tw) * th, Prediction{});
    else fits.assign(size_t(tw) * th, Fit{});
    std::vector<float> term(size_t(ew) * eh), rows(size_t(tw) * eh), dist[2][2];  // [offset of the pair][half]
    for (auto& o : dist)
        for (auto& d : o) d.resize(size_t(tw) * th);
    auto clamp_x = [&](int x) { return std::clamp(x, 0, b.w - 1); };
    auto clamp_y = [&](int y) { return std::clamp(y, 0, b.h - 1); };
    const float ln_min_weight = -9.2103404f;  // ln(1e-4): lighter neighbours are skipped
    // Per lane: the candidate's 1 / k^2 and gate, and the least log weight it takes (above every
    // weight in a lane without a system, so its weight is 0).
    V8 inv_k2{}, gate{}, least = V8{} + std::numeric_limits<float>::infinity();
    float min_gate = 1.0f;
    for (int c = 0; c < candidates; ++c) {
        const float ik = 1.0f / (st.k[size_t(c)] * st.k[size_t(c)]);
        for (int h = 0; h < 2; ++h) {
            inv_k2[2 * c + h] = ik;
            gate[2 * c + h] = st.gate[size_t(c)];
            least[2 * c + h] = ln_min_weight;
        }
        min_gate = std::min(min_gate, st.gate[size_t(c)]);
    }
    const float patch_area = float((2 * P + 1) * (2 * P + 1));
    const float cov_scale = st.coverage_sigma > 0.0f ? 1.0f / (2.0f * st.coverage_sigma * st.coverage_sigma) : 0.0f;
    const float albedo_den = 2.0f * st.albedo_sigma * st.albedo_sigma;
    const bool one_way = st.coverage_demodulate && st.coverage_one_way;
    const float* pos[3] = {b.position_c[0].data(), b.position_c[1].data(), b.position_c[2].data()};
    const float* nrm[3] = {b.normal_c[0].data(), b.normal_c[1].data(), b.normal_c[2].data()};
    const float* alb[3] = {b.albedo_c[0].data(), b.albedo_c[1].data(), b.albedo_c[2].data()};
    const int32_t* hit = b.hit_c.data();
    // One row of the tile against one offset: per column, the feature weights' logs, the features
    // (feature[0], 1, is not stored), whether the neighbour enters, and its systems' weights.
    // [0] and [1]: the pair of offsets below.
    float geometry_log_w[2][kTile], material_log_w[2][kTile], feature[2][kFeatures][kTile], rescale[2][kTile];
    int32_t keep[2][kTile];  // not bool: the compiler does not vectorise a loop that stores bools
    V8i light[2][kTile];
    V8 weight[2][kTile];

    // The offsets two at a time (dx and dx + 1): a pixel's sums take both neighbours' terms in one
    // visit, the first's added before the second's, as one offset at a time would.
    for (int dy = -R; dy <= R; ++dy)
        for (int dx0 = -R; dx0 <= R; dx0 += 2) {
            const int pair = dx0 < R ? 2 : 1;
            V8 spatial_log_w[2] = {};  // a candidate's spatial kernel, if it has one
            for (int o = 0; o < pair; ++o) {
                const int dx = dx0 + o;
                for (int c = 0; c < candidates; ++c) {
                    const float sigma = st.spatial[size_t(c)];
                    const float s = sigma > 0.0f ? -float(dx * dx + dy * dy) / (2.0f * sigma * sigma) : 0.0f;
                    spatial_log_w[o][2 * c] = spatial_log_w[o][2 * c + 1] = s;
                }
                // Patch distances (in units of k = 1), one half-buffer at a time.
                for (int h = 0; h < 2; ++h) {
                    const float* u[3] = {b.u_c[h][0].data(), b.u_c[h][1].data(), b.u_c[h][2].data()};
                    const float* variance = b.variance.data();
                    auto term_of = [&](size_t p, size_t q) {
                        const float vp = variance[p], vq = variance[q];
                        const float dr = u[0][p] - u[0][q], dg = u[1][p] - u[1][q], db = u[2][p] - u[2][q];
                        const float num = ((dr * dr + dg * dg) + db * db) * (1.0f / 3.0f) - st.alpha * (vp + std::min(vp, vq));
                        // Clamped: the running box sums below subtract, and inf - inf would be NaN.
                        return std::min(num / (1e-10f + (vp + vq)), 1e6f);
                    };
                    // the columns whose pixel and neighbour need no clamping (a loop the compiler vectorises)
                    const int inner_lo = std::max({0, P - x0, P - x0 - dx}), inner_hi = std::min({ew, b.w - x0 + P, b.w - x0 + P - dx});
                    for (int ey = 0; ey < eh; ++ey) {
                        const int py = clamp_y(y0 + ey - P), qy = clamp_y(y0 + ey - P + dy);
                        float* row = &term[size_t(ey) * ew];
                        for (int ex = 0; ex < ew; ++ex) {
                            if (ex == inner_lo && inner_lo < inner_hi) {
                                const size_t p0 = b.at(x0 + ex - P, py), q0 = b.at(x0 + ex - P + dx, qy);
                                for (int k = 0; k < inner_hi - inner_lo; ++k) row[inner_lo + k] = term_of(p0 + size_t(k), q0 + size_t(k));
                                ex = inner_hi - 1;
                                continue;
                            }
                            row[ex] = term_of(b.at(clamp_x(x0 + ex - P), py), b.at(clamp_x(x0 + ex - P + dx), qy));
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
                    // the columns' running sums side by side (each the same sums in the same order)
                    float column[kTile];
                    for (int tx = 0; tx < tw; ++tx) column[tx] = 0.0f;
                    for (int ey = 0; ey < 2 * P + 1; ++ey)
                        for (int tx = 0; tx < tw; ++tx) column[tx] += rows[size_t(ey) * tw + tx];
                    for (int ty = 0; ty < th; ++ty) {
                        for (int tx = 0; tx < tw; ++tx) dist[o][h][size_t(ty) * tw + tx] = std::max(0.0f, column[tx] / patch_area);
                        if (ty + 1 < th)
                            for (int tx = 0; tx < tw; ++tx) column[tx] += rows[size_t(ty + 2 * P + 1) * tw + tx] - rows[size_t(ty) * tw + tx];
                    }
                }
            }
            // Feature weights and the regression sums, a row of the tile at a time: first every
            // column's features and feature weights (a loop over planes of floats, which the
            // compiler vectorises), then their systems' weights (independent exps, pipelined),
            // then the sums.
            for (int ty = 0; ty < th; ++ty) {
                const int y = y0 + ty, qy = y + dy;
                if (qy < 0 || qy >= b.h) continue;
                const size_t p0 = b.at(x0, y);
                ptrdiff_t to_q[2] = {};
                for (int o = 0; o < 2; ++o)
                    for (int tx = 0; tx < tw; ++tx) keep[o][tx] = 0;
                for (int o = 0; o < pair; ++o) {
                    const int dx = dx0 + o;
                    const int lo = std::max(0, -dx - x0), hi = std::min(tw, b.w - dx - x0);  // neighbours in the image
                    to_q[o] = ptrdiff_t(dy) * b.w + dx;
                    for (int tx = lo; tx < hi; ++tx) {
                        const size_t p = p0 + size_t(tx), q = size_t(ptrdiff_t(p) + to_q[o]);
                        // ln of the feature weight: of the geometry (depth, normal), scaled by each
                        // candidate's gate, and of the material (albedo, coverage); the sky's are 0
                        const float dpx = pos[0][q] - pos[0][p], dpy = pos[1][q] - pos[1][p], dpz = pos[2][q] - pos[2][p];
                        const float npx = nrm[0][p], npy = nrm[1][p], npz = nrm[2][p];
                        const float nqx = nrm[0][q], nqy = nrm[1][q], nqz = nrm[2][q];
                        const float fp = b.footprint[p];
                        // Distance from either pixel's tangent plane: an edge in depth, or a crease.
                        const float along_p = (dpx * npx + dpy * npy) + dpz * npz, along_q = (dpx * nqx + dpy * nqy) + dpz * nqz;
                        const float plane = std::max(std::abs(along_p), std::abs(along_q)) / (fp * st.plane_sigma);
                        const float bend = std::max(0.0f, 1.0f - ((npx * nqx + npy * nqy) + npz * nqz)) / st.normal_sigma;
                        const float dax = alb[0][q] - alb[0][p], day = alb[1][q] - alb[1][p], daz = alb[2][q] - alb[2][p];
                        const float albedo = ((dax * dax + day * day) + daz * daz) / albedo_den;
                        const float dc = b.coverage[q] - b.coverage[p];
                        const float geometry = -(0.5f * plane * plane + bend);
                        // With the coverage demodulated, a less covered pixel learns from a more
                        // covered neighbour freely, not the other way round (its value is noisier
                        // and its features a mix).
                        const float gated_dc = one_way ? std::min(dc, 0.0f) : dc;
                        const float material = -(albedo + gated_dc * gated_dc * cov_scale);
                        const float scale = 1.0f / (fp * float(R + 1));
                        const bool surface = hit[p] != 0;
                        geometry_log_w[o][tx] = surface ? geometry : 0.0f;
                        material_log_w[o][tx] = surface ? material : 0.0f;
                        // never mix the sky and a surface
                        keep[o][tx] = (hit[p] == hit[q]) & !(surface & (geometry * min_gate + material < ln_min_weight));
                        feature[o][1][tx] = surface ? dpx * scale : 0.0f;
                        feature[o][2][tx] = surface ? dpy * scale : 0.0f;
                        feature[o][3][tx] = surface ? dpz * scale : 0.0f;
                        feature[o][4][tx] = surface ? nqx - npx : 0.0f;
                        feature[o][5][tx] = surface ? nqy - npy : 0.0f;
                        feature[o][6][tx] = surface ? nqz - npz : 0.0f;
                        feature[o][7][tx] = surface ? dc : 0.0f;
                        rescale[o][tx] = fp / b.footprint[q];  // the prediction's: f is in p's window units
                    }
                    for (int tx = lo; tx < hi; ++tx) {
                        if (!keep[o][tx]) continue;
                        // Every system's weight: half h's from the other half's patch distance.
                        const size_t t = size_t(ty) * tw + tx;
                        const float d1 = dist[o][1][t], d0 = dist[o][0][t];
                        const V8 other_dist = {d1, d0, d1, d0, d1, d0, d1, d0};
                        const V8 log_w = geometry_log_w[o][tx] * gate + material_log_w[o][tx] + spatial_log_w[o] - other_dist * inv_k2;
                        light[o][tx] = log_w < least;  // skipped: weight 0
                        exp_neg(log_w, weight[o][tx]);
                        weight[o][tx] = light[o][tx] ? V8{} : weight[o][tx];
                        // a neighbour every system skips adds nothing
                        int32_t every = -1;
                        for (int lane = 0; lane < kLanes; ++lane) every &= light[o][tx][lane];
                        if (every) keep[o][tx] = 0;
                    }
                }
                // One offset's terms, for the pair's offsets but one kept (or a value not finite).
                auto add_one = [&](int o, int tx) __attribute__((always_inline)) {
                    const size_t t = size_t(ty) * tw + tx, p = p0 + size_t(tx), q = size_t(ptrdiff_t(p) + to_q[o]);
                    const V8& w = weight[o][tx];
                    float f[kFeatures];
                    f[0] = 1.0f;
                    for (int i = 1; i < kFeatures; ++i) f[i] = feature[o][i][tx];
                    if (predict) {
                        // p's features relative to q, in q's window units: the input of q's
                        // regression that predicts p.
                        float g[kFeatures] = {1.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
                        if (b.hit[p]) {
                            for (int i = 1; i < kFeatures; ++i) g[i] = -f[i];
                            for (int i = 1; i <= 3; ++i) g[i] *= rescale[o][tx];
                        }
                        const LaneCoefficients& k = coef[q];
                        Prediction& a = preds[t];
                        for (int ch = 0; ch < 3; ++ch) {
                            V8 v{};
                            for (int i = 0; i < kFeatures; ++i) v += k.k[i][ch] * g[i];
                            const V8 wv = w * v;
                            a.sum[ch] += light[o][tx] ? V8{} : wv;  // a skipped lane's v may be anything
                        }
                        a.weight += w;
                        return;
                    }
                    Fit& a = fits[t];
                    if (!(b.bounded[p] && b.bounded[q])) {
                        // A feature or value that is not finite (or near float's limit): a skipped
                        // system's zero weight times it would not be zero. One system at a time,
                        // the skipped ones left out.
                        for (int s = 0; s < systems; ++s) {
                            if (light[o][tx][s]) continue;
                            const vec3 col = b.u[s & 1][q];
                            for (int i = 0, k = 0; i < kFeatures; ++i) {
                                const float wi = w[s] * f[i];
                                for (int j = i; j < kFeatures; ++j, ++k) a.xtx[k][s] += wi * f[j];
                            }
                            for (int ch = 0; ch < 3; ++ch) {
                                const float wc = w[s] * col[ch];
                                for (int j = 0; j < kFeatures; ++j) a.xty[ch][j][s] += wc * f[j];
                            }
                        }
                        return;
                    }
                    // With f_0 = 1, w f_0 f_j is w f_j; and for the sky every other feature is 0
                    // (a term of +-0 changes no sum). A skipped system adds 0 (its weight's).
                    const vec3 c0 = b.u[0][q], c1 = b.u[1][q];
                    V8 wc[3];  // w times the value, each lane its half's
                    for (int ch = 0; ch < 3; ++ch) {
                        const V8 col = {c0[ch], c1[ch], c0[ch], c1[ch], c0[ch], c1[ch], c0[ch], c1[ch]};
                        wc[ch] = w * col;
                        a.xty[ch][0] += wc[ch];
                    }
                    a.xtx[0] += w;
                    if (!b.hit[p]) return;
                    V8 wf[kFeatures];
                    wf[0] = w;
                    for (int i = 1; i < kFeatures; ++i) wf[i] = w * f[i];
                    for (int j = 1; j < kFeatures; ++j) a.xtx[j] += wf[j];
                    for (int i = 1, k = kFeatures; i < kFeatures; ++i)
                        for (int j = i; j < kFeatures; ++j, ++k) a.xtx[k] += wf[i] * f[j];
                    for (int ch = 0; ch < 3; ++ch)
                        for (int j = 1; j < kFeatures; ++j) a.xty[ch][j] += wc[ch] * f[j];
                };
                for (int tx = 0; tx < tw; ++tx) {
                    const size_t p = p0 + size_t(tx);
                    const bool both = keep[0][tx] && keep[1][tx] && !predict && b.bounded[p] &&
                                      b.bounded[size_t(ptrdiff_t(p) + to_q[0])] && b.bounded[size_t(ptrdiff_t(p) + to_q[1])];
                    if (!both) {
                        for (int o = 0; o < pair; ++o)
                            if (keep[o][tx]) add_one(o, tx);
                        continue;
                    }
                    // Both: each sum is loaded and stored once for the two terms (the first added first).
                    Fit& a = fits[size_t(ty) * tw + tx];
                    const V8& w0 = weight[0][tx];
                    const V8& w1 = weight[1][tx];
                    const size_t q0 = size_t(ptrdiff_t(p) + to_q[0]), q1 = size_t(ptrdiff_t(p) + to_q[1]);
                    V8 wc0[3], wc1[3];
                    for (int ch = 0; ch < 3; ++ch) {
                        const float a0 = b.u[0][q0][ch], a1 = b.u[1][q0][ch], b0 = b.u[0][q1][ch], b1 = b.u[1][q1][ch];
                        const V8 col0 = {a0, a1, a0, a1, a0, a1, a0, a1}, col1 = {b0, b1, b0, b1, b0, b1, b0, b1};
                        wc0[ch] = w0 * col0;
                        wc1[ch] = w1 * col1;
                        a.xty[ch][0] = (a.xty[ch][0] + wc0[ch]) + wc1[ch];
                    }
                    a.xtx[0] = (a.xtx[0] + w0) + w1;
                    if (!b.hit[p]) continue;
                    float f0[kFeatures], f1[kFeatures];
                    f0[0] = f1[0] = 1.0f;
                    for (int i = 1; i < kFeatures; ++i) {
                        f0[i] = feature[0][i][tx];
                        f1[i] = feature[1][i][tx];
                    }
                    V8 wf0[kFeatures], wf1[kFeatures];
                    wf0[0] = w0;
                    wf1[0] = w1;
                    for (int i = 1; i < kFeatures; ++i) {
                        wf0[i] = w0 * f0[i];
                        wf1[i] = w1 * f1[i];
                    }
                    for (int j = 1; j < kFeatures; ++j) a.xtx[j] = (a.xtx[j] + wf0[j]) + wf1[j];
                    for (int i = 1, k = kFeatures; i < kFeatures; ++i)
                        for (int j = i; j < kFeatures; ++j, ++k) a.xtx[k] = (a.xtx[k] + wf0[i] * f0[j]) + wf1[i] * f1[j];
                    for (int ch = 0; ch < 3; ++ch)
                        for (int j = 1; j < kFeatures; ++j) a.xty[ch][j] = (a.xty[ch][j] + wc0[ch] * f0[j]) + wc1[ch] * f1[j];
                }
            }
        }

    for (int ty = 0; ty < th; ++ty)
        for (int tx = 0; tx < tw; ++tx) {
            const size_t t = size_t(ty) * tw + tx, p = b.at(x0 + tx, y0 + ty);
            LaneCoefficients& lanes = coef[p];
            // Every system's solve at once (the lanes without a weight are not read).
            // The ridge keeps features that do not vary in the window (a flat wall's normal)
            // from making the system singular; relative to the weight, so it is scale-free.
            // The pixel's own weight is 1 (no feature difference, a patch distance <= 0).
            V8d x[kFeatures][3], inverse00;
            V8l solved;
            if (!predict) {
                const V8d ridge = 1e-3 * __builtin_convertvector(fits[t].xtx[0], V8d);
                solve_normal_equations(fits[t].xtx, fits[t].xty, ridge, x, inverse00, solved);
            }
            for (int sys = 0; sys < systems; ++sys) {
                const int h = sys & 1;
                if (predict) {
                    const Prediction& a = preds[t];
                    const vec3 est = a.weight[sys] > 0.0f ? vec3(a.sum[0][sys], a.sum[1][sys], a.sum[2][sys]) / a.weight[sys]
                                                          : vec3(lanes.k[0][0][sys], lanes.k[0][1][sys], lanes.k[0][2][sys]);
                    out[sys][p] = glm::max(est, vec3(0.0f));  // demodulated
                    continue;
                }
                const Fit& a = fits[t];
                const float wsum = a.xtx[0][sys];
                Coefficients c;
                c.fill(vec3(0.0f));
                c[0] = b.u[h][p];
                divergence[sys][p] = 1.0f;
                if (wsum > 0.0f) {
                    if (solved[sys]) {
                        for (int i = 0; i < kFeatures; ++i) c[size_t(i)] = vec3(dvec3(x[i][0][sys], x[i][1][sys], x[i][2][sys]));
                        divergence[sys][p] = float(std::min(1.0, inverse00[sys]));
                    } else {
                        const dvec3 mean(a.xty[0][0][sys], a.xty[1][0][sys], a.xty[2][0][sys]);
                        c[0] = vec3(mean / double(wsum));  // the weighted mean
                        divergence[sys][p] = 1.0f / wsum;
                    }
                }
                for (int i = 0; i < kFeatures; ++i)
                    for (int ch = 0; ch < 3; ++ch) lanes.k[i][ch][sys] = c[size_t(i)][ch];
            }
        }
}

// The fraction of a unit pixel (a box filter: the camera samples are uniform over it) on the side
// n.p <= t of a straight edge, p relative to the pixel's centre, n = (ca, sa) a unit vector: the
// distribution of n.p over the square is the convolution of two uniforms of widths |ca| and |sa|,
// flat in the middle, linear at the ends. BoxProfile holds what depends on the direction alone
// (fit_edge tries 25 offsets and nine neighbours per direction).
struct BoxProfile {
    double a, b, lo, hi;
    BoxProfile(double ca, double sa)
        : a(std::max(std::abs(ca), std::abs(sa))), b(std::min(std::abs(ca), std::abs(sa))), lo(0.5 * (a - b)), hi(0.5 * (a + b)) {}
    double at(double t) const {
        const double s = std::abs(t);
        double half;  // the area between 0 and s
        if (s >= hi) half = 0.5;
        else if (s <= lo) half = s / a;
        else {
            const double u = hi - s;  // the tail beyond s is a triangle of area u^2 / (2ab)
            half = 0.5 - (b > 1e-9 ? u * u / (2.0 * a * b) : 0.0);
        }
        return t >= 0.0 ? 0.5 + half : 0.5 - half;
    }
};

double box_coverage(double ca, double sa, double t) { return BoxProfile(ca, sa).at(t); }

// The coverage of pixel (x, y) by the straight edge that best fits its (2r+1)^2 neighbours'
// coverages, each predicted as box_coverage of the edge at the neighbour's offset (every
// neighbour counts, weights wt: the covered and the sky ones say where the edge is not). The fit
// is a search over the edge's direction (48 steps) and offset from the centre (25 steps over
// +-1 px), then 6 rounds of halving coordinate steps. False where the window does not look like
// one edge: the weighted residual per degree of freedom above coverage_residual times one pixel's
// binomial variance.
struct Edge {
    double angle = 0.0, offset = 0.0;  // covered side: cos(angle) px + sin(angle) py <= offset, p from the pixel's centre
};

// The lines fitted (state 1) at pixels within `cr` of (x, y), each moved to this pixel's centre
// (a line n.p' <= d about its own centre is n.p <= d + n.o about this one), into `near`.
void nearby_lines(const std::vector<uint8_t>& state, const std::vector<Edge>& lines, int w, int h, int x, int y, int cr,
                  std::vector<Edge>& near) {
    near.clear();
    for (int dy = -cr; dy <= cr; ++dy)
        for (int dx = -cr; dx <= cr; ++dx) {
            const int qx = x + dx, qy = y + dy;
            if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
            const size_t j = size_t(qy) * size_t(w) + size_t(qx);
            if (state[j] != 1) continue;
            const Edge e = lines[j];
            near.push_back({e.angle, e.offset + std::cos(e.angle) * dx + std::sin(e.angle) * dy});
        }
}

// Whether a fit of `parameters` unknowns whose least weighted squared residual over the window
// (weights `wt`) is `best` explains the window within `limit` times the binomial noise of one
// pixel's coverage c from `samples` samples, at least that of one sample's flip (a pixel near 0
// is not exact): the residual per degree of freedom against that variance.
bool fit_within_noise(const std::vector<double>& wt, double best, int parameters, double c, float samples, float limit) {
    double wsum = 0.0, count = 0.0;
    for (const double q : wt) {
        wsum += q;
        count += q > 0.0 ? 1.0 : 0.0;
    }
    const double residual = best / wsum * count / std::max(1.0, count - double(parameters));
    const double one = 1.0 / double(samples);
    const double noise = std::max(c * (1.0 - c), one * (1.0 - one)) * one;
    return residual <= double(limit) * noise;
}

// What the edge and corner fits explain at pixel (x, y), clamped to the image: the field over
// `divisor`, at most 1 (a coverage, or an emission over the window's brightest).
double field_share(std::span<const float> field, int w, int h, int x, int y, float divisor) {
    return std::min(1.0, double(field[size_t(std::clamp(y, 0, h - 1)) * size_t(w) + size_t(std::clamp(x, 0, w - 1))]) / double(divisor));
}

bool fit_edge(const DenoiseInput& in, const DenoiseSettings& st, int x, int y, const std::vector<double>& wt, float& result,
              std::span<const float> field, float divisor = 1.0f, Edge* line = nullptr) {
    const int r = st.coverage_radius, w = in.width, h = in.height, side = 2 * r + 1;
    // the window's shares, read once for the 1200-odd edges tried
    std::vector<double> target(size_t(side) * size_t(side));
    for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) target[size_t(dy + r) * size_t(side) + size_t(dx + r)] = field_share(field, w, h, x + dx, y + dy, divisor);
    auto cost_at = [&](double ca, double sa, double d) {  // the edge's normal (cos, sin) and offset
        double e = 0.0;
        for (int dy = -r; dy <= r; ++dy)
            for (int dx = -r; dx <= r; ++dx) {
                const size_t k = size_t(dy + r) * size_t(side) + size_t(dx + r);
                const double q = wt[k];
                if (q <= 0.0) continue;
                const double f = box_coverage(ca, sa, d - (ca * dx + sa * dy)) - target[k];
                e += q * f * f;
            }
        return e;
    };
    auto cost = [&](double th, double d) { return cost_at(std::cos(th), std::sin(th), d); };
    constexpr int kAngles = 48, kOffsets = 25;
    const double pi = 3.14159265358979323846;
    double best = std::numeric_limits<double>::infinity(), bt = 0.0, bd = 0.0;
    std::vector<double> along(target.size());  // each neighbour's offset along the edge's normal
    for (int k = 0; k < kAngles; ++k) {
        // cost_at's arithmetic, with what depends on the direction alone taken once per direction
        const double th = 2.0 * pi * k / kAngles, ca = std::cos(th), sa = std::sin(th);
        const BoxProfile box(ca, sa);
        for (int dy = -r; dy <= r; ++dy)
            for (int dx = -r; dx <= r; ++dx) along[size_t(dy + r) * size_t(side) + size_t(dx + r)] = ca * dx + sa * dy;
        for (int j = 0; j < kOffsets; ++j) {
            const double d = -1.0 + 2.0 * j / (kOffsets - 1);
            double e = 0.0;
            for (size_t m = 0; m < target.size(); ++m) {
                if (wt[m] <= 0.0) continue;
                const double f = box.at(d - along[m]) - target[m];
                e += wt[m] * f * f;
            }
            if (e < best) {
                best = e;
                bt = th;
                bd = d;
            }
        }
    }
    double sth = pi / kAngles, sd = 1.0 / (kOffsets - 1);
    for (int it = 0; it < 6; ++it, sth *= 0.5, sd *= 0.5)
        for (const auto& [a, b] : {std::pair{sth, 0.0}, std::pair{-sth, 0.0}, std::pair{0.0, sd}, std::pair{0.0, -sd}}) {
            const double e = cost(bt + a, bd + b);
            if (e < best) {
                best = e;
                bt += a;
                bd += b;
            }
        }
    const double c = box_coverage(std::cos(bt), std::sin(bt), bd);
    if (!fit_within_noise(wt, best, 2, c, in.samples, st.coverage_residual)) return false;
    result = float(c);
    if (line) *line = {bt, bd};
    return true;
}

// The area of the unit pixel centred at o on the side n_k.p <= t_k of both lines k (a convex
// corner): the square clipped by each half-plane in turn (Sutherland-Hodgman), then its area.
double corner_area(const double n[2][2], const double t[2], double ox, double oy) {
    double px[8] = {ox - 0.5, ox + 0.5, ox + 0.5, ox - 0.5}, py[8] = {oy - 0.5, oy - 0.5, oy + 0.5, oy + 0.5};
    int m = 4;
    for (int k = 0; k < 2 && m > 0; ++k) {
        double qx[8], qy[8];
        int mq = 0;
        for (int a = 0; a < m; ++a) {
            const int b = (a + 1) % m;
            const double sa = n[k][0] * px[a] + n[k][1] * py[a] - t[k], sb = n[k][0] * px[b] + n[k][1] * py[b] - t[k];
            if (sa <= 0.0) {
                qx[mq] = px[a];
                qy[mq++] = py[a];
            }
            if ((sa < 0.0) != (sb < 0.0) && sa != sb) {
                const double u = sa / (sa - sb);
                qx[mq] = px[a] + u * (px[b] - px[a]);
                qy[mq++] = py[a] + u * (py[b] - py[a]);
            }
        }
        m = mq;
        for (int a = 0; a < m; ++a) {
            px[a] = qx[a];
            py[a] = qy[a];
        }
    }
    double area = 0.0;
    for (int a = 0; a < m; ++a) {
        const int b = (a + 1) % m;
        area += px[a] * py[b] - px[b] * py[a];
    }
    return std::clamp(0.5 * std::abs(area), 0.0, 1.0);
}

// Where fit_edge finds no one straight edge (a corner of the outline), the corner of two lines
// that best explains the (2r+1)^2 window: the region inside both (convex) or inside either
// (concave: one minus the convex corner of the two outer sides). The search starts from every
// pair of the lines fitted at the neighbours (lines, in this pixel's coordinates, at least 20
// degrees apart), refined by halving coordinate steps on the four parameters; the same residual
// test as fit_edge's, with four parameters instead of two.
bool fit_corner(const DenoiseInput& in, const DenoiseSettings& st, int x, int y, const std::vector<double>& wt, float& result,
                std::span<const float> field, float divisor, const std::vector<Edge>& lines) {
    const int r = st.coverage_radius, w = in.width, h = in.height;
    const int side = 2 * r + 1;
    if (lines.size() < 2) return false;
    std::vector<double> target(size_t(side) * size_t(side));
    for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx)
            target[size_t((dy + r) * side + dx + r)] = field_share(field, w, h, x + dx, y + dy, divisor);
    auto coverage = [&](const double p[4], bool concave, double ox, double oy) {
        const double sign = concave ? -1.0 : 1.0;
        const double n[2][2] = {{sign * std::cos(p[0]), sign * std::sin(p[0])}, {sign * std::cos(p[2]), sign * std::sin(p[2])}};
        const double t[2] = {sign * p[1], sign * p[3]};
        const double a = corner_area(n, t, ox, oy);
        return concave ? 1.0 - a : a;
    };
    auto cost = [&](const double p[4], bool concave) {
        double e = 0.0;
        for (int dy = -r; dy <= r; ++dy)
            for (int dx = -r; dx <= r; ++dx) {
                const int k = (dy + r) * side + dx + r;
                if (wt[size_t(k)] <= 0.0) continue;
                const double f = coverage(p, concave, dx, dy) - target[size_t(k)];
                e += wt[size_t(k)] * f * f;
            }
        return e;
    };
    double best = std::numeric_limits<double>::infinity(), bp[4] = {}, bc = 0.0;
    for (size_t a = 0; a < lines.size(); ++a)
        for (size_t b = a + 1; b < lines.size(); ++b) {
            const double turn = std::abs(std::remainder(lines[a].angle - lines[b].angle, 2.0 * 3.14159265358979323846));
            if (turn < 0.35 || turn > 3.14159265358979323846 - 0.35) continue;
            for (const bool concave : {false, true}) {
                double p[4] = {lines[a].angle, lines[a].offset, lines[b].angle, lines[b].offset};
                double e = cost(p, concave);
                double step[4] = {0.05, 0.1, 0.05, 0.1};
                for (int it = 0; it < 6; ++it) {
                    for (int k = 0; k < 4; ++k)
                        for (const double sgn : {1.0, -1.0}) {
                            double q[4] = {p[0], p[1], p[2], p[3]};
                            q[k] += sgn * step[k];
                            const double eq = cost(q, concave);
                            if (eq < e) {
                                e = eq;
                                std::copy(q, q + 4, p);
                            }
                        }
                    for (double& v : step) v *= 0.5;
                }
                if (e < best) {
                    best = e;
                    std::copy(p, p + 4, bp);
                    bc = concave ? 1.0 : 0.0;
                }
            }
        }
    if (!std::isfinite(best)) return false;
    const double c = coverage(bp, bc > 0.0, 0.0, 0.0);
    if (!fit_within_noise(wt, best, 4, c, in.samples, st.corner_residual)) return false;
    result = float(c);
    return true;
}

// The coverage each partly covered pixel's output uses. A pixel's coverage is the fraction of its
// samples that hit: 16 samples place an outline within the pixel only so well, and no filter of
// the radiance improves that (the pixel's share of sky is its own). But an outline is locally
// straight, and its neighbours' coverages say where it runs: each partly covered pixel on an
// outline against the sky (one with a sky pixel in its window) gets the coverage of the one
// straight edge that best explains its window's coverages (fit_edge; coverage_order 0, the
// default), or the intercept of a weighted least-squares plane / quadric through its partly
// covered neighbours' coverages on their screen offsets (orders 1, 2: biased where the edge is
// diagonal, whose coverage is quadratic near 0 and 1), weighted by the normal's similarity (and
// the direction to the covered side) so that two outlines do not mix; kept only where the fit
// explains the neighbours (its residual per degree of freedom within coverage_residual times one
// pixel's binomial variance). A corner or two outlines in one window keep the pixel's own.
std::vector<float> refine_coverage(const DenoiseInput& in, const DenoiseSettings& st) {
    std::vector<float> out(in.coverage.begin(), in.coverage.end());
    const int r = st.coverage_radius, w = in.width, h = in.height;
    if (r <= 0 || !(in.samples > 0.0f) || in.emitted.empty()) return out;
    const int m = st.coverage_order >= 2 ? 6 : 3;
    auto partial = [](float c) { return c > 0.0f && c < 1.0f; };
    // Each pixel's direction towards its covered side: the coverage's Sobel gradient, unit. The two
    // sides of a thin gap (tiles a pixel apart, coplanar: their normals alike) face each other.
    std::vector<vec2> towards(out.size(), vec2(0.0f));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (!partial(in.coverage[size_t(y) * w + x])) continue;
            auto c = [&](int dx, int dy) {
                return in.coverage[size_t(std::clamp(y + dy, 0, h - 1)) * w + size_t(std::clamp(x + dx, 0, w - 1))];
            };
            const vec2 g(c(1, -1) + 2.0f * c(1, 0) + c(1, 1) - c(-1, -1) - 2.0f * c(-1, 0) - c(-1, 1),
                         c(-1, 1) + 2.0f * c(0, 1) + c(1, 1) - c(-1, -1) - 2.0f * c(0, -1) - c(1, -1));
            if (glm::dot(g, g) > 0.0f) towards[size_t(y) * w + x] = glm::normalize(g);
        }
    // Order 0: 1 where the straight edge was fitted (lines), 2 where it was tried and failed.
    std::vector<uint8_t> state(out.size(), 0);
    std::vector<Edge> lines(out.size());
    auto edge_weights = [&](int x, int y) {
        const size_t i = size_t(y) * w + x;
        std::vector<double> wts(size_t(2 * r + 1) * size_t(2 * r + 1), 0.0);
        for (int dy = -r; dy <= r; ++dy)
            for (int dx = -r; dx <= r; ++dx) {
                const int qx = x + dx, qy = y + dy;
                if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
                const size_t j = size_t(qy) * w + qx;
                // a covered neighbour of another surface (another outline) is not this edge's
                const double q = (in.coverage[j] > 0.0f ? double(exp_neg(-(1.0f - glm::dot(in.normal[i], in.normal[j])) / st.coverage_normal_sigma)) : 1.0) *
                                 (st.coverage_spatial > 0.0f ? std::exp(-double(dx * dx + dy * dy) / (2.0 * st.coverage_spatial * st.coverage_spatial)) : 1.0);
                wts[size_t(dy + r) * size_t(2 * r + 1) + size_t(dx + r)] = q;
            }
        return wts;
    };
    // Rows in parallel: each pixel's fit reads only the input's coverages and writes only its own
    // (bit-identical for any thread count).
    tbb::task_arena arena(st.threads > 0 ? st.threads : tbb::task_arena::automatic);
    arena.execute([&] { tbb::parallel_for(0, h, [&](int y) {
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            if (!partial(in.coverage[i])) continue;
            double a[6][6] = {}, b[6] = {}, wsum = 0.0, noise = 0.0;
            bool sky = false;
            float sky_max = 0.0f;
            int count = 0;
            auto features = [&](int dx, int dy, double f[6]) {
                const double u = double(dx) / r, v = double(dy) / r;
                f[0] = 1.0; f[1] = u; f[2] = v; f[3] = u * u; f[4] = u * v; f[5] = v * v;
            };
            auto weight = [&](size_t j) {
                return double(exp_neg(-(1.0f - glm::dot(in.normal[i], in.normal[j])) / st.coverage_normal_sigma -
                                      (1.0f - glm::dot(towards[i], towards[j])) / st.coverage_gradient_sigma));
            };
            for (int dy = -r; dy <= r; ++dy)
                for (int dx = -r; dx <= r; ++dx) {
                    const int qx = x + dx, qy = y + dy;
                    if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
                    const size_t j = size_t(qy) * w + qx;
                    const float c = in.coverage[j];
                    if (c <= 0.0f) {
                        sky = true;
                        sky_max = std::max(sky_max, mean3(in.emitted[j]));
                    }
                    if (!partial(c)) continue;
                    const double wt = weight(j);
                    double f[6];
                    features(dx, dy, f);
                    for (int p = 0; p < m; ++p) {
                        for (int q = 0; q < m; ++q) a[p][q] += wt * f[p] * f[q];
                        b[p] += wt * f[p] * c;
                    }
                    wsum += wt;
                    noise += wt * double(c) * (1.0 - c);
                    ++count;
                }
            if (!sky) continue;
            // The output rescales the emitted light as the sky's share: a surface that emits (a
            // lamp's outline) would be rescaled the wrong way, so where the pixel's emitted light
            // per sky sample is well above its sky neighbours', it keeps its own coverage.
            if (mean3(in.emitted[i]) / (1.0f - in.coverage[i]) > 1.25f * sky_max + 1e-3f) continue;
            if (st.coverage_order == 0) {  // a straight edge through the window, all its pixels
                const std::vector<double> wts = edge_weights(x, y);
                float c = 0.0f;
                state[i] = 2;
                if (fit_edge(in, st, x, y, wts, c, in.coverage, 1.0f, &lines[i])) {
                    out[i] = c;
                    state[i] = 1;
                }
                continue;
            }
            if (count < m + 2) continue;
            // Cholesky of (A + ridge) in place; the ridge, relative to the weight, not on the intercept.
            for (int p = 1; p < m; ++p) a[p][p] += 1e-3 * wsum;
            bool ok = true;
            for (int j = 0; j < m && ok; ++j) {
                double d = a[j][j];
                for (int k = 0; k < j; ++k) d -= a[j][k] * a[j][k];
                if (!(d > 1e-12 * wsum)) ok = false;
                else {
                    a[j][j] = std::sqrt(d);
                    for (int p = j + 1; p < m; ++p) {
                        double s = a[p][j];
                        for (int k = 0; k < j; ++k) s -= a[p][k] * a[j][k];
                        a[p][j] = s / a[j][j];
                    }
                }
            }
            if (!ok) continue;
            double z[6], coef[6];
            for (int p = 0; p < m; ++p) {
                double s = b[p];
                for (int k = 0; k < p; ++k) s -= a[p][k] * z[k];
                z[p] = s / a[p][p];
            }
            for (int p = m - 1; p >= 0; --p) {
                double s = z[p];
                for (int k = p + 1; k < m; ++k) s -= a[k][p] * coef[k];
                coef[p] = s / a[p][p];
            }
            double residual = 0.0;
            for (int dy = -r; dy <= r; ++dy)
                for (int dx = -r; dx <= r; ++dx) {
                    const int qx = x + dx, qy = y + dy;
                    if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
                    const size_t j = size_t(qy) * w + qx;
                    if (!partial(in.coverage[j])) continue;
                    double f[6], fit = 0.0;
                    features(dx, dy, f);
                    for (int p = 0; p < m; ++p) fit += coef[p] * f[p];
                    residual += weight(j) * (in.coverage[j] - fit) * (in.coverage[j] - fit);
                }
            residual *= double(count) / double(count - m) / wsum;
            if (residual <= double(st.coverage_residual) * noise / wsum / double(in.samples))
                out[i] = float(std::clamp(coef[0], 0.0, 1.0));
        }
    }); });
    // With coverage_whole, the pixels beside an outline whose samples all hit or all missed (a
    // sliver of sky or surface below 1/16 of the pixel) are fitted too: a covered pixel with a
    // sky pixel in its window (weighted as above; not an emitting surface), a sky pixel with a
    // surface in its window (every neighbour alike: it has no normal; no emitting surface there).
    if (st.coverage_whole && st.coverage_order == 0)
        arena.execute([&] { tbb::parallel_for(0, h, [&](int y) {
            for (int x = 0; x < w; ++x) {
                const size_t i = size_t(y) * w + x;
                const float own = in.coverage[i];
                if (partial(own)) continue;
                bool other = false, emits = own >= 1.0f && mean3(in.emitted[i]) > 0.0f;
                for (int dy = -r; dy <= r; ++dy)
                    for (int dx = -r; dx <= r; ++dx) {
                        const int qx = x + dx, qy = y + dy;
                        if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
                        const size_t j = size_t(qy) * w + qx;
                        other = other || (own >= 1.0f ? in.coverage[j] <= 0.0f : in.coverage[j] > 0.0f);
                        emits = emits || (own <= 0.0f && in.coverage[j] >= 1.0f && mean3(in.emitted[j]) > 0.0f);
                    }
                if (!other || emits) continue;
                const std::vector<double> wts = own >= 1.0f ? edge_weights(x, y) : std::vector<double>(size_t(2 * r + 1) * size_t(2 * r + 1), 1.0);
                float c = 0.0f;
                if (fit_edge(in, st, x, y, wts, c, in.coverage) && c != own) out[i] = c;
            }
        }); });
    if (!st.coverage_corners || st.coverage_order != 0) return out;
    // Where no straight edge fits (a corner of the outline), a corner of two of the lines fitted
    // within 2 px (fit_corner); from the first pass's results alone, deterministic.
    const int cr = 2;
    arena.execute([&] { tbb::parallel_for(0, h, [&](int y) {
        std::vector<Edge> near;
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            if (state[i] != 2) continue;
            nearby_lines(state, lines, w, h, x, y, cr, near);
            float c = 0.0f;
            if (fit_corner(in, st, x, y, edge_weights(x, y), c, in.coverage, 1.0f, near)) out[i] = c;
        }
    }); });
    return out;
}

// The outline of an emitter set into a surface (the Cornell box's lamp in its ceiling): coplanar,
// the film's split does not see it, and the pixel's emitted light is the lamp's radiance times the
// share of its samples that saw the lamp, 16 samples' estimate, as a silhouette's coverage is. Where
// a fully covered pixel's emission is between 0 and the brightest in its 3x3 window (which holds a
// pixel that emits nothing), that share is re-estimated by the same straight-edge fit as the
// coverage's (fit_edge, on each neighbour's emission over the window's brightest, all weighted
// alike), and the pixel's emitted light is scaled to it; where none fits (a corner), a corner of
// two of the lines fitted beside it (fit_corner). With emitter_dark the pixels of the window that
// saw none of the emitter (their share below 1 / 16) are fitted too, and get the share times their
// brightest neighbour's emitted light. Returns each pixel's emitted light.
std::vector<vec3> emitter_edge_light(const DenoiseInput& in, const DenoiseSettings& st) {
    const int w = in.width, h = in.height, r = st.coverage_radius;
    std::vector<vec3> light(in.emitted.begin(), in.emitted.end());
    std::vector<float> share(size_t(w) * size_t(h), -1.0f);  // the fitted share on the emitter; < 0: none
    if (!st.emitter_edges || r <= 0 || !(in.samples > 0.0f) || in.emitted.empty()) return light;
    std::vector<float> emission(share.size()), top(share.size(), 0.0f);
    std::vector<size_t> top_at(share.size(), 0);  // where the window's brightest is
    for (size_t i = 0; i < share.size(); ++i) emission[i] = mean3(in.emitted[i]);
    // 0: not an outline pixel, 1: its straight edge fitted (lines[i]), 2: not fitted
    std::vector<uint8_t> state(share.size(), 0);
    std::vector<Edge> lines(share.size());
    tbb::task_arena arena(st.threads > 0 ? st.threads : tbb::task_arena::automatic);
    arena.execute([&] { tbb::parallel_for(0, h, [&](int y) {
        std::vector<double> wts(size_t(2 * r + 1) * size_t(2 * r + 1), 1.0);
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            if (!(emission[i] > 0.0f || st.emitter_dark) || in.coverage[i] < 1.0f) continue;
            float brightest = 0.0f;
            size_t at = i;
            bool dark = false, covered = true;
            for (int dy = -r; dy <= r; ++dy)
                for (int dx = -r; dx <= r; ++dx) {
                    const size_t j = size_t(std::clamp(y + dy, 0, h - 1)) * w + size_t(std::clamp(x + dx, 0, w - 1));
                    if (emission[j] > brightest) {
                        brightest = emission[j];
                        at = j;
                    }
                    dark = dark || emission[j] <= 0.0f;
                    covered = covered && in.coverage[j] >= 1.0f;
                }
            if (!(brightest > 0.0f)) continue;
            const float own = emission[i] / brightest;
            if (!dark || !covered || !(own < 0.999f)) continue;
            top[i] = brightest;
            top_at[i] = at;
            float c = 0.0f;
            state[i] = 2;
            if (fit_edge(in, st, x, y, wts, c, emission, brightest, &lines[i]) && c > 0.0f) {
                share[i] = c;
                state[i] = 1;
            }
        }
    }); });
    // The fitted share c of a pixel's samples on the emitter: its emitted light scaled to it, or
    // for a pixel that saw none of it, c times its brightest neighbour's.
    auto finish = [&] {
        for (size_t i = 0; i < light.size(); ++i) {
            if (share[i] < 0.0f) continue;
            light[i] = emission[i] > 0.0f ? in.emitted[i] * (share[i] * top[i] / emission[i])
                                            : in.emitted[top_at[i]] * (share[i] * top[i] / emission[top_at[i]]);
        }
        return light;
    };
    if (!st.emitter_corners) return finish();
    // The pixels with no straight edge (the lamp's corners): a corner of two of the lines fitted
    // within 2 px (fit_corner). Reads only the first pass's results: deterministic.
    const int cr = 2;
    arena.execute([&] { tbb::parallel_for(0, h, [&](int y) {
        std::vector<double> wts(size_t(2 * r + 1) * size_t(2 * r + 1), 1.0);
        std::vector<Edge> near;
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            if (state[i] != 2) continue;
            nearby_lines(state, lines, w, h, x, y, cr, near);
            float c = 0.0f;
            if (fit_corner(in, st, x, y, wts, c, emission, top[i], near) && c > 0.0f) share[i] = c;
        }
    }); });
    return finish();
}

// Pixels straddling a crease or a depth edge: the film says which share f of a pixel's hits was on
// a second surface, and each part's mean albedo, normal and position (DenoiseInput::split). Its
// filtered value treats the pixel as one surface of mixed features: at a crease the strict
// candidates leave it nearly alone, the tolerant ones mix it with its neighbours along the edge,
// and either keeps an error of the order of the two surfaces' difference. Here each part's
// reflected radiance comes from the filtered pixels wholly on its own surface nearby (fully
// covered, no split, not emitting; within split_radius, weighted by a Gaussian on the distance,
// by the normal's agreement and by the part's distance from their tangent plane, the same gates
// as the filter's), demodulated by their albedo and remodulated by the part's, and the pixel
// becomes (1 - f) part0 + f part1. A part without such neighbours (a corner of three surfaces,
// a thin sliver) leaves the pixel as filtered. Rows in parallel, each pixel written from the
// filtered frame alone: bit-identical for any thread count.
void split_pixels(const DenoiseInput& in, const DenoiseSettings& st, const Buffers& b, std::vector<vec3>& out) {
    const int r = st.split_radius, w = in.width, h = in.height;
    if (r <= 0 || in.split.empty()) return;
    const std::vector<vec3> filtered = out;
    const float spatial = st.split_spatial > 0.0f ? 1.0f / (2.0f * st.split_spatial * st.split_spatial) : 0.0f;
    auto pure = [&](size_t j) {
        return in.coverage[j] >= 1.0f && in.split[j] <= 0.0f && (in.emitted.empty() || mean3(in.emitted[j]) <= 0.0f);
    };
    // A crease: each part's light from the split pixels' own parts along the crease (unbiased at
    // the meeting line, where the neighbours wholly on one surface are not).
    const bool crease = st.crease_radius > 0 && !in.split_reflected[0].empty();
    const float crease_scale = st.crease_spatial > 0.0f ? 1.0f / (2.0f * st.crease_spatial * st.crease_spatial) : 0.0f;
    auto crease_pixel = [&](int x, int y, size_t i, float f) {
        const int cr = st.crease_radius;
        const vec3 cap = st.crease_cap > 0.0f ? st.crease_cap * filtered[i] / b.divisor[i] + vec3(0.01f)
                                              : vec3(std::numeric_limits<float>::infinity());
        vec3 part[2];
        for (int g = 0; g < 2; ++g) {
            const vec3 ng = in.split_normal[g][i], pg = in.split_position[g][i];
            dvec3 sum(0.0);
            double wsum = 0.0;
            for (int dy = -cr; dy <= cr; ++dy)
                for (int dx = -cr; dx <= cr; ++dx) {
                    const int qx = x + dx, qy = y + dy;
                    if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
                    const size_t j = size_t(qy) * w + qx;
                    const float fj = in.split[j];
                    if (!(fj > 0.0f && fj < 1.0f) || in.coverage[j] < 1.0f) continue;
                    for (int k = 0; k < 2; ++k) {
                        const vec3 nk = in.split_normal[k][j];
                        if (glm::dot(ng, nk) < 0.9f) continue;  // another surface, as the film tells them apart
                        const float bend = std::max(0.0f, 1.0f - glm::dot(ng, nk)) / st.normal_sigma;
                        const float plane = std::abs(glm::dot(in.split_position[k][j] - pg, ng)) / (b.footprint[i] * st.plane_sigma);
                        const float log_w = -float(dx * dx + dy * dy) * crease_scale - bend - 0.5f * plane * plane;
                        if (log_w < -9.2103404f) continue;
                        const double wt = double(exp_neg(log_w)) * double(k == 0 ? 1.0f - fj : fj);  // its share of the hits
                        sum += wt * dvec3(glm::min(in.split_reflected[k][j] / (in.split_albedo[k][j] + vec3(kAlbedoFloor)), cap));
                        wsum += wt;
                    }
                }
            if (!(wsum > 0.0)) return;
            part[g] = vec3(sum / wsum) * (in.split_albedo[g][i] + vec3(kAlbedoFloor));
        }
        out[i] = st.crease_blend * ((1.0f - f) * part[0] + f * part[1]) + (1.0f - st.crease_blend) * filtered[i];
    };
    tbb::task_arena arena(st.threads > 0 ? st.threads : tbb::task_arena::automatic);
    arena.execute([&] { tbb::parallel_for(0, h, [&](int y) {
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            const float f = in.split[i];
            if (!(f > 0.0f && f < 1.0f) || in.coverage[i] < 1.0f) continue;
            // Only where the two parts lie apart (a depth edge: an object in front of another); at a
            // crease, where they meet, the light changes fastest right at the meeting line, and the
            // neighbours' radiance is a biased estimate of either part's (measured worse).
            if (glm::length(in.split_position[1][i] - in.split_position[0][i]) < st.split_gap * b.footprint[i]) {
                if (crease) crease_pixel(x, y, i, f);
                continue;
            }
            vec3 part[2];
            bool found = true;
            for (int g = 0; g < 2 && found; ++g) {
                const vec3 ng = in.split_normal[g][i], pg = in.split_position[g][i];
                // weighted sums of 1, dx, dy (order 1: a plane in x, y) against the demodulated value
                double a[3][3] = {}, rhs[3][3] = {}, wsum = 0.0;
                for (int dy = -r; dy <= r; ++dy)
                    for (int dx = -r; dx <= r; ++dx) {
                        const int qx = x + dx, qy = y + dy;
                        if ((dx == 0 && dy == 0) || qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
                        const size_t j = size_t(qy) * w + qx;
                        if (!pure(j)) continue;
                        const vec3 nj = in.normal[j];
                        const float bend = std::max(0.0f, 1.0f - glm::dot(ng, nj)) / st.normal_sigma;
                        const float plane = std::abs(glm::dot(pg - in.position[j], nj)) / (b.footprint[j] * st.plane_sigma);
                        const float log_w = -float(dx * dx + dy * dy) * spatial - bend - 0.5f * plane * plane;
                        if (log_w < -9.2103404f) continue;  // ln(1e-4)
                        const double wt = double(exp_neg(log_w));
                        const vec3 v = filtered[j] / b.divisor[j];
                        const double fx[3] = {1.0, double(dx), double(dy)};
                        for (int p = 0; p < 3; ++p) {
                            for (int q = 0; q < 3; ++q) a[p][q] += wt * fx[p] * fx[q];
                            for (int c = 0; c < 3; ++c) rhs[c][p] += wt * fx[p] * v[c];
                        }
                        wsum += wt;
                    }
                if (!(wsum >= 0.1)) {
                    found = false;
                    break;
                }
                dvec3 value(rhs[0][0] / wsum, rhs[1][0] / wsum, rhs[2][0] / wsum);
                if (st.split_order >= 1) {  // the plane's value at the pixel, where it is well posed
                    for (int p = 1; p < 3; ++p) a[p][p] += 1e-3 * wsum;
                    const double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
                                       a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                                       a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
                    if (det > 1e-9 * wsum * wsum * wsum)
                        for (int c = 0; c < 3; ++c) {  // Cramer's rule for the intercept
                            const double* y3 = rhs[c];
                            const double d0 = y3[0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
                                              a[0][1] * (y3[1] * a[2][2] - a[1][2] * y3[2]) +
                                              a[0][2] * (y3[1] * a[2][1] - a[1][1] * y3[2]);
                            value[c] = std::max(0.0, d0 / det);
                        }
                }
                part[g] = vec3(value) * (in.split_albedo[g][i] + vec3(kAlbedoFloor));
            }
            if (found) out[i] = (1.0f - f) * part[0] + f * part[1];
        }
    }); });
}

// Instead of one candidate per pixel, the convex combination of the candidates whose filtered
// halves agree best with the other half's raw values over the selection window: with r_c the
// residuals F_c,h - u_(1-h), the box-summed Gram matrix G_cd = sum r_c . r_d, and the weights
// a >= 0, sum a = 1, that minimise a^T G a (the cross-half error of the combined filter; every
// subset of the candidates is solved, the best one with all weights positive kept). Where the
// raw candidate was chosen (best[i] and choice[i] from the selection) the pixel keeps it when
// its error is still below the combination's. Each pixel from the box sums alone: deterministic.
// dst(x, y) = the sum over dy of the sum over dx of src(clamp(x + dx), clamp(y + dy)), dx and dy
// from -r to r, each sum from 0 in that order: the box sum of (2r + 1)^2 pixels, clamped at the
// borders. The loops run along a row (per pixel the same additions in the same order), so the
// compiler vectorises them; rows is scratch.
void clamped_box_sum(const std::vector<float>& src, std::vector<float>& rows, std::vector<float>& dst, int w, int h, int r) {
    for (int y = 0; y < h; ++y) {
        const float* s = &src[size_t(y) * size_t(w)];
        float* d = &rows[size_t(y) * size_t(w)];
        for (int x = 0; x < w; ++x) d[x] = 0.0f;
        for (int dx = -r; dx <= r; ++dx) {
            const int lo = std::clamp(-dx, 0, w), hi = std::clamp(w - dx, 0, w);  // x + dx inside for x in [lo, hi)
            for (int x = 0; x < lo; ++x) d[x] += s[0];
            for (int x = lo; x < hi; ++x) d[x] += s[x + dx];
            for (int x = hi; x < w; ++x) d[x] += s[w - 1];
        }
    }
    for (int y = 0; y < h; ++y) {
        float* d = &dst[size_t(y) * size_t(w)];
        for (int x = 0; x < w; ++x) d[x] = 0.0f;
        for (int dy = -r; dy <= r; ++dy) {
            const float* s = &rows[size_t(std::clamp(y + dy, 0, h - 1)) * size_t(w)];
            for (int x = 0; x < w; ++x) d[x] += s[x];
        }
    }
}

void combine_candidates(const Buffers& b, const DenoiseSettings& st, int candidates, const std::vector<vec3>* filtered,
                        const std::vector<float>* raw_best, const std::vector<uint8_t>& choice, int no_filter, std::vector<vec3>& out) {
    const int w = b.w, h = b.h, sr = std::max(0, st.selection_radius);
    const size_t n = size_t(w) * size_t(h);
    int pairs = 0;
    int pair_of[kMaxCandidates][kMaxCandidates];
    for (int c = 0; c < candidates; ++c)
        for (int d = c; d < candidates; ++d) pair_of[c][d] = pair_of[d][c] = pairs++;
    std::vector<float> gram(n * size_t(pairs)), rows(n), point(n), box(n);
    for (int c = 0; c < candidates; ++c)
        for (int d = c; d < candidates; ++d) {
            for (size_t i = 0; i < n; ++i) {
                float s = 0.0f;
                for (int hh = 0; hh < 2; ++hh) {
                    const vec3 rc = filtered[2 * c + hh][i] - b.u[1 - hh][i], rd = filtered[2 * d + hh][i] - b.u[1 - hh][i];
                    s += mean3(rc * rd);
                }
                point[i] = s;
            }
            clamped_box_sum(point, rows, box, w, h, sr);
            const int pc = pair_of[c][d];
            for (size_t i = 0; i < n; ++i) gram[i * size_t(pairs) + size_t(pc)] = box[i];
        }
    tbb::task_arena arena(st.threads > 0 ? st.threads : tbb::task_arena::automatic);
    arena.execute([&] { tbb::parallel_for(0, h, [&](int y) {
        for (int x = 0; x < w; ++x) {
            const size_t i = b.at(x, y);
            double g[kMaxCandidates][kMaxCandidates];
            double scale = 0.0;
            for (int c = 0; c < candidates; ++c)
                for (int d = 0; d < candidates; ++d) g[c][d] = double(gram[i * size_t(pairs) + size_t(pair_of[c][d])]);
            double least = std::numeric_limits<double>::infinity();
            for (int c = 0; c < candidates; ++c) {
                scale = std::max(scale, g[c][c]);
                least = std::min(least, g[c][c]);
            }
            if (!(scale > 0.0)) continue;
            for (int c = 0; c < candidates; ++c) g[c][c] += double(st.combine_ridge) * scale;
            // Only candidates whose own error is within combine_margin of the best one's enter: the
            // weights are fitted to noisy sums, and a far worse candidate (one that hardly filters)
            // took a share it did not earn.
            int allowed = 0;
            for (int c = 0; c < candidates; ++c)
                if (g[c][c] <= (1.0 + double(st.combine_margin)) * least + double(st.combine_ridge) * scale) allowed |= 1 << c;
            double best_err = std::numeric_limits<double>::infinity(), best_a[kMaxCandidates] = {};
            for (int mask = 1; mask < (1 << candidates); ++mask) {
                if (mask & ~allowed) continue;
                int idx[kMaxCandidates], m = 0;
                for (int c = 0; c < candidates; ++c)
                    if (mask & (1 << c)) idx[m++] = c;
                // a = G_s^-1 1 / (1^T G_s^-1 1): Gaussian elimination on the m x m block
                double a[kMaxCandidates][kMaxCandidates + 1];
                for (int p = 0; p < m; ++p) {
                    for (int q = 0; q < m; ++q) a[p][q] = g[idx[p]][idx[q]];
                    a[p][m] = 1.0;
                }
                bool ok = true;
                for (int p = 0; p < m && ok; ++p) {
                    if (!(a[p][p] > 1e-12 * scale)) {
                        ok = false;
                        break;
                    }
                    for (int q = p + 1; q < m; ++q) {
                        const double f = a[q][p] / a[p][p];
                        for (int k = p; k <= m; ++k) a[q][k] -= f * a[p][k];
                    }
                }
                if (!ok) continue;
                double z[kMaxCandidates], sum = 0.0;
                for (int p = m - 1; p >= 0; --p) {
                    double s = a[p][m];
                    for (int k = p + 1; k < m; ++k) s -= a[p][k] * z[k];
                    z[p] = s / a[p][p];
                    sum += z[p];
                }
                bool positive = sum > 0.0;
                for (int p = 0; p < m && positive; ++p) positive = z[p] > 0.0;
                if (!positive) continue;
                const double err = 1.0 / sum;  // a^T G a at the optimum
                if (err < best_err) {
                    best_err = err;
                    for (int c = 0; c < candidates; ++c) best_a[c] = 0.0;
                    for (int p = 0; p < m; ++p) best_a[idx[p]] = z[p] / sum;
                }
            }
            if (!std::isfinite(best_err)) continue;
            if (raw_best && choice[i] == no_filter && double((*raw_best)[i]) <= best_err) continue;
            vec3 v(0.0f);
            for (int c = 0; c < candidates; ++c)
                v += float(best_a[c]) * 0.5f * (filtered[2 * c][i] + filtered[2 * c + 1][i]);
            out[i] = v * b.divisor[i];
        }
    }); });
}

std::vector<vec3> denoise_finite(const DenoiseInput& in, const DenoiseSettings& st) {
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
    if (!in.split.empty()) {
        check(in.split.size(), "split");
        for (int g = 0; g < 2; ++g) {
            check(in.split_albedo[g].size(), "split_albedo");
            check(in.split_normal[g].size(), "split_normal");
            check(in.split_position[g].size(), "split_position");
            if (!in.split_reflected[0].empty()) check(in.split_reflected[g].size(), "split_reflected");
        }
    }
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
    std::vector<LaneCoefficients> coef(n);
    std::vector<float> divergence[2 * kMaxCandidates];
    for (int s = 0; s < systems; ++s) {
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
    std::vector<float> error(n), rows(n), box(n), best(n, std::numeric_limits<float>::infinity());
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
        clamped_box_sum(error, rows, box, in.width, in.height, sr);
        for (size_t i = 0; i < n; ++i)
            if (box[i] < best[i]) {
                best[i] = box[i];
                choice[i] = uint8_t(c);
            }
    }
    for (size_t i = 0; i < n; ++i) {
        const int c = choice[i];
        out[i] = c == no_filter ? 0.5f * (in.half[0][i] + in.half[1][i])  // exactly the raw value
                                : 0.5f * (filtered[2 * c][i] + filtered[2 * c + 1][i]) * b.divisor[i];
    }
    if (st.combine && candidates > 1) combine_candidates(b, st, candidates, filtered, no_filter >= 0 ? &best : nullptr, choice, no_filter, out);
    split_pixels(in, st, b, out);
    // A partly covered pixel's reflected light is its coverage times its surface's, its emitted
    // light (against the sky) the sky's share: both rescaled to the re-estimated coverage.
    const std::vector<float> cover = refine_coverage(in, st);
    const std::vector<vec3> emitter = emitter_edge_light(in, st);
    const std::vector<vec3> reflected = st.coverage_whole ? out : std::vector<vec3>();
    if (!in.emitted.empty())
        for (size_t i = 0; i < n; ++i) {
            if (cover[i] == in.coverage[i]) {
                out[i] += emitter[i];
                continue;
            }
            if (in.coverage[i] > 0.0f && in.coverage[i] < 1.0f) {
                out[i] = out[i] * (cover[i] / in.coverage[i]) + in.emitted[i] * ((1.0f - cover[i]) / (1.0f - in.coverage[i]));
                continue;
            }
            // A pixel all of whose samples hit (or missed) given a share of sky (of surface): the
            // sky's light from its sky neighbours, the surface's from its hit neighbours' reflected
            // light per hit, weighted by their coverage (coverage_whole).
            const int x = int(i % size_t(in.width)), y = int(i / size_t(in.width)), r = st.coverage_radius;
            vec3 sum(0.0f);
            float wsum = 0.0f;
            for (int dy = -r; dy <= r; ++dy)
                for (int dx = -r; dx <= r; ++dx) {
                    const int qx = x + dx, qy = y + dy;
                    if (qx < 0 || qy < 0 || qx >= in.width || qy >= in.height) continue;
                    const size_t j = size_t(qy) * size_t(in.width) + size_t(qx);
                    if (in.coverage[i] >= 1.0f && in.coverage[j] <= 0.0f) {
                        sum += in.emitted[j];
                        wsum += 1.0f;
                    } else if (in.coverage[i] <= 0.0f && in.coverage[j] > 0.0f) {
                        sum += reflected[j];  // its coverage times its light per hit
                        wsum += in.coverage[j];
                    }
                }
            const vec3 other = wsum > 0.0f ? sum / wsum : vec3(0.0f);
            out[i] = in.coverage[i] >= 1.0f ? out[i] * cover[i] + other * (1.0f - cover[i]) : other * cover[i] + in.emitted[i] * (1.0f - cover[i]);
        }
    return out;
}

// A non-finite value (a corrupted file, another tool's NaN or infinity) would enter every running
// sum and regression it meets: one NaN in a half made NaNs of a block of pixels and changed a
// 32 x 32 tile. The buffers are checked first and, only if one holds such a value, copied with
// each pixel's bad value replaced: radiance, albedo and normal by 0 (a zero normal is "none";
// zero in one half makes the pixel look noisy, so its value comes from its neighbours), a position
// by a point 1000 km away on every axis (the pixel then stands apart from its neighbours), a
// coverage or split share by 0 (and both clamped to [0, 1]).
struct FiniteInput {
    FiniteInput() = default;
    FiniteInput(const FiniteInput&) = delete;  // `in`'s spans point into the vectors
    FiniteInput& operator=(const FiniteInput&) = delete;
    DenoiseInput in;
    std::vector<std::vector<vec3>> vectors;
    std::vector<std::vector<float>> floats;
};

void make_finite(std::span<const vec3>& buffer, std::vector<std::vector<vec3>>& keep, vec3 replacement = vec3(0.0f)) {
    if (std::all_of(buffer.begin(), buffer.end(), [](const vec3& v) { return all_finite(v); })) return;
    std::vector<vec3>& copy = keep.emplace_back(buffer.begin(), buffer.end());
    for (vec3& v : copy)
        if (!all_finite(v)) v = replacement;
    buffer = copy;
}

void make_share(std::span<const float>& buffer, std::vector<std::vector<float>>& keep) {
    if (std::all_of(buffer.begin(), buffer.end(), [](float f) { return f >= 0.0f && f <= 1.0f; })) return;  // false for NaN
    std::vector<float>& copy = keep.emplace_back(buffer.begin(), buffer.end());
    for (float& f : copy) f = f >= 0.0f ? std::min(f, 1.0f) : 0.0f;
    buffer = copy;
}

void finite_input(const DenoiseInput& in, FiniteInput& f) {
    f.in = in;
    for (std::span<const vec3>* b : {&f.in.half[0], &f.in.half[1], &f.in.albedo, &f.in.normal, &f.in.emitted, &f.in.split_albedo[0],
                                     &f.in.split_albedo[1], &f.in.split_normal[0], &f.in.split_normal[1], &f.in.split_reflected[0],
                                     &f.in.split_reflected[1]})
        make_finite(*b, f.vectors);
    // A position far outside any scene (1000 km), so that no surface's plane test takes it in.
    for (std::span<const vec3>* b : {&f.in.position, &f.in.split_position[0], &f.in.split_position[1]})
        make_finite(*b, f.vectors, vec3(1e6f));
    for (std::span<const float>* b : {&f.in.coverage, &f.in.split}) make_share(*b, f.floats);
}

}  // namespace

std::vector<vec3> denoise(const DenoiseInput& in, const DenoiseSettings& st) {
    FiniteInput f;
    finite_input(in, f);
    return denoise_finite(f.in, st);
}

std::vector<float> refined_coverage(const DenoiseInput& in, const DenoiseSettings& settings) {
    if (in.coverage.size() != size_t(std::max(0, in.width)) * size_t(std::max(0, in.height)) ||
        in.normal.size() != in.coverage.size() || (!in.emitted.empty() && in.emitted.size() != in.coverage.size()))
        throw std::invalid_argument("refined_coverage: a buffer has the wrong pixel count");
    FiniteInput f;
    finite_input(in, f);
    return refine_coverage(f.in, settings);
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
    // The denoiser's albedo and normal: behind sharp first bounces the second hit's (RenderOutput).
    in.albedo = out.feature_albedo.size() == n ? out.feature_albedo : out.albedo;
    in.normal = out.feature_normal.size() == n ? out.feature_normal : out.normal;
    in.position = out.position;
    in.coverage = coverage;
    in.emitted = out.emitted;
    in.samples = float(out.stats.spp_mean);
    if (out.split.size() == n) {
        in.split = out.split;
        for (int g = 0; g < 2; ++g) {
            in.split_albedo[g] = out.split_albedo[size_t(g)];
            in.split_normal[g] = out.split_normal[size_t(g)];
            in.split_position[g] = out.split_position[size_t(g)];
            in.split_reflected[g] = out.split_reflected[size_t(g)];
        }
    }
    const std::vector<vec3> clean = denoise(in, settings);
    for (size_t i = 0; i < n; ++i) out.rgba[i] = vec4(clean[i], out.rgba[i].a);
}

}  // namespace orbitrace
