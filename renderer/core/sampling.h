// Warps from [0,1)^2 to directions and points, with their densities, and discrete
// distributions. Densities are per unit solid angle unless named otherwise.
#pragma once

#include "core/math.h"

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

namespace orbitrace {

// sin and cos of t in [-pi/4, pi/4] by their Taylor polynomials, accurate there to 3e-7 (the
// first omitted terms are t^9/9! and t^10/10!): the concentric map only needs that range.
inline void sincos_quarter(float t, float& s, float& c) {
    const float t2 = t * t;
    s = t * (1.0f + t2 * (-1.0f / 6.0f + t2 * (1.0f / 120.0f + t2 * (-1.0f / 5040.0f))));
    c = 1.0f + t2 * (-0.5f + t2 * (1.0f / 24.0f + t2 * (-1.0f / 720.0f + t2 * (1.0f / 40320.0f))));
}

// Shirley-Chiu concentric map of [0,1)^2 onto the unit disk.
inline vec2 sample_concentric_disk(vec2 u) {
    const float a = 2.0f * u.x - 1.0f, b = 2.0f * u.y - 1.0f;
    // Written with selects rather than branches: which wedge a point falls in is a coin toss
    // the branch predictor cannot learn, and branch-free code vectorises over a group of paths.
    //   |a| > |b|: r = a, phi = t            with t = (pi/4) b/a
    //   else:      r = b, phi = pi/2 - t     with t = (pi/4) a/b: cos(phi) = sin t, sin(phi) = cos t
    // r = 0 exactly at the centre (a = b = 0), where t is 0/0 and the point is the origin.
    const bool wide = a * a > b * b;
    const float r = wide ? a : b;
    float s, c;
    sincos_quarter((kPi / 4.0f) * ((wide ? b : a) / r), s, c);
    const bool centre = r == 0.0f;
    return {centre ? 0.0f : r * (wide ? c : s), centre ? 0.0f : r * (wide ? s : c)};
}

// Cosine-weighted hemisphere around +Z (Malley's method over the concentric disk).
inline vec3 sample_cosine_hemisphere(vec2 u) {
    const vec2 d = sample_concentric_disk(u);
    return {d.x, d.y, std::sqrt(std::max(0.0f, 1.0f - d.x * d.x - d.y * d.y))};
}
inline float pdf_cosine_hemisphere(float cos_theta) { return std::max(cos_theta, 0.0f) * kInvPi; }

inline vec3 sample_uniform_sphere(vec2 u) {
    const float z = 1.0f - 2.0f * u.x;
    const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
    const float phi = 2.0f * kPi * u.y;
    return {r * std::cos(phi), r * std::sin(phi), z};
}

// Uniform point on a triangle as barycentrics (b1, b2) (Heitz 2019 low-distortion map).
inline vec2 sample_triangle(vec2 u) {
    float b0, b1;
    if (u.x < u.y) { b0 = u.x / 2.0f; b1 = u.y - b0; }
    else { b1 = u.y / 2.0f; b0 = u.x - b1; }
    return {b0, b1};  // weights of vertices 1 and 2; vertex 0 gets 1 - b0 - b1
}

// Veach's power heuristic (beta = 2) for two strategies.
inline float power_heuristic(float pdf_a, float pdf_b) {
    const float a = pdf_a * pdf_a, b = pdf_b * pdf_b;
    return a + b > 0.0f ? a / (a + b) : 0.0f;
}

// A piecewise-constant 1D distribution over n bins.
class Distribution1D {
public:
    Distribution1D() = default;
    explicit Distribution1D(std::span<const float> weights) { build(weights); }

    void build(std::span<const float> weights) {
        m_pdf.assign(weights.begin(), weights.end());
        m_cdf.assign(m_pdf.size() + 1, 0.0f);
        double total = 0.0;
        for (float& w : m_pdf) { w = std::isfinite(w) ? std::max(w, 0.0f) : 0.0f; total += w; }
        if (total <= 0.0) { std::fill(m_pdf.begin(), m_pdf.end(), 1.0f); total = double(m_pdf.size()); }
        double run = 0.0;
        for (size_t i = 0; i < m_pdf.size(); ++i) {
            run += m_pdf[i];
            m_cdf[i + 1] = float(run / total);
            m_pdf[i] = float(m_pdf[i] / total);  // probability of bin i
        }
        m_cdf.back() = 1.0f;
        m_total = float(total);
    }
    size_t size() const { return m_pdf.size(); }
    bool empty() const { return m_pdf.empty(); }
    float total() const { return m_total; }
    float probability(size_t i) const { return m_pdf[i]; }

    // Returns bin i with probability(i); `remapped` is u rescaled to [0,1) within the bin.
    size_t sample(float u, float* remapped = nullptr) const {
        const auto it = std::upper_bound(m_cdf.begin(), m_cdf.end(), u);
        size_t i = size_t(std::clamp<std::ptrdiff_t>(it - m_cdf.begin() - 1, 0, std::ptrdiff_t(m_pdf.size()) - 1));
        while (m_pdf[i] == 0.0f && i + 1 < m_pdf.size()) ++i;  // never return an empty bin
        if (remapped) {
            const float w = m_cdf[i + 1] - m_cdf[i];
            *remapped = w > 0.0f ? std::clamp((u - m_cdf[i]) / w, 0.0f, 0.99999994f) : 0.5f;
        }
        return i;
    }

private:
    std::vector<float> m_pdf, m_cdf;
    float m_total = 0.0f;
};

// Walker's alias method (Vose's construction): O(1) sampling of a discrete distribution with
// one comparison, for choosing among many lights per shading point.
class AliasTable {
public:
    void build(std::span<const float> weights) {
        const size_t n = weights.size();
        m_bins.assign(n, Bin{});
        double total = 0.0;
        for (float w : weights) total += std::max(0.0, double(w));
        if (n == 0 || !(total > 0.0)) {
            m_bins.clear();
            return;
        }
        std::vector<double> scaled(n);
        std::vector<uint32_t> small, large;
        for (size_t i = 0; i < n; ++i) {
            m_bins[i].probability = float(std::max(0.0, double(weights[i])) / total);
            scaled[i] = std::max(0.0, double(weights[i])) / total * double(n);
            (scaled[i] < 1.0 ? small : large).push_back(uint32_t(i));
        }
        while (!small.empty() && !large.empty()) {
            const uint32_t s = small.back(), l = large.back();
            small.pop_back();
            m_bins[s].threshold = float(scaled[s]);
            m_bins[s].alias = l;
            scaled[l] -= 1.0 - scaled[s];
            if (scaled[l] < 1.0) {
                large.pop_back();
                small.push_back(l);
            }
        }
        // What is left is full up to rounding: such a bin always keeps its own index.
        for (uint32_t i : small) { m_bins[i].threshold = 1.0f; m_bins[i].alias = i; }
        for (uint32_t i : large) { m_bins[i].threshold = 1.0f; m_bins[i].alias = i; }
    }
    bool empty() const { return m_bins.empty(); }
    size_t size() const { return m_bins.size(); }
    float probability(size_t i) const { return m_bins[i].probability; }
    size_t sample(float u) const {
        const float scaled = u * float(m_bins.size());
        const size_t i = std::min(size_t(scaled), m_bins.size() - 1);
        const Bin& b = m_bins[i];
        return scaled - float(i) < b.threshold ? i : b.alias;
    }

private:
    struct Bin {
        float threshold = 1.0f;  // keep bin i when the fraction within it is below this
        uint32_t alias = 0;
        float probability = 0.0f;
    };
    std::vector<Bin> m_bins;
};

}  // namespace orbitrace
