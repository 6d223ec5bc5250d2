#include "imageio/flip.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

namespace orbitrace {
namespace {

using Vec3 = std::array<double, 3>;

// Linear Rec.709/sRGB primaries <-> CIE XYZ, D65 white (IEC 61966-2-1).
constexpr double kXyzFromRgb[3][3] = {{0.4124564, 0.3575761, 0.1804375},
                                      {0.2126729, 0.7151522, 0.0721750},
                                      {0.0193339, 0.1191920, 0.9503041}};
constexpr double kRgbFromXyz[3][3] = {{3.2404542, -1.5371385, -0.4985314},
                                      {-0.9692660, 1.8760108, 0.0415560},
                                      {0.0556434, -0.2040259, 1.0572252}};

Vec3 mul(const double m[3][3], const Vec3& v) {
    return {m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2], m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2]};
}

// The reference white: XYZ of RGB (1, 1, 1).
const Vec3& white() {
    static const Vec3 w = mul(kXyzFromRgb, {1.0, 1.0, 1.0});
    return w;
}

// YCxCz is L*a*b* without the cube root: linear in XYZ, so it can be filtered.
Vec3 ycxcz_from_rgb(const Vec3& rgb) {
    const Vec3 xyz = mul(kXyzFromRgb, rgb);
    const double x = xyz[0] / white()[0], y = xyz[1] / white()[1], z = xyz[2] / white()[2];
    return {116.0 * y - 16.0, 500.0 * (x - y), 200.0 * (y - z)};
}

Vec3 rgb_from_ycxcz(const Vec3& v) {
    const double y = (v[0] + 16.0) / 116.0;
    const Vec3 xyz = {(y + v[1] / 500.0) * white()[0], y * white()[1], (y - v[2] / 200.0) * white()[2]};
    return mul(kRgbFromXyz, xyz);
}

// L*a*b* with the Hunt effect: chroma shrinks with lightness (a*, b* scaled by L*/100).
Vec3 hunt_lab_from_rgb(const Vec3& rgb) {
    const Vec3 xyz = mul(kXyzFromRgb, rgb);
    constexpr double delta = 6.0 / 29.0;
    auto f = [&](double t) {
        return t > delta * delta * delta ? std::cbrt(t) : t / (3.0 * delta * delta) + 4.0 / 29.0;
    };
    const double fx = f(xyz[0] / white()[0]), fy = f(xyz[1] / white()[1]), fz = f(xyz[2] / white()[2]);
    const double l = 116.0 * fy - 16.0;
    return {l, 0.01 * l * 500.0 * (fx - fy), 0.01 * l * 200.0 * (fy - fz)};
}

double hyab(const Vec3& a, const Vec3& b) {
    return std::abs(a[0] - b[0]) + std::hypot(a[1] - b[1], a[2] - b[2]);
}

// Every FLIP filter is a sum of separable terms kx(x) ky(y): the contrast-sensitivity functions
// are sums of Gaussians, and the feature detectors' weights change sign with x only. Filtering
// rows and then columns is ~10x faster than the 2D kernels at 67 pixels per degree (1080p: 1 s).
struct Separable {
    int radius = 0;
    std::vector<std::pair<std::vector<double>, std::vector<double>>> terms;  // (kx, ky), 2 radius + 1 each
};

// The contrast sensitivity of one opponent channel as a sum of two Gaussians in visual degrees
// (the paper's a1, b1, a2, b2), normalised to sum 1 over the 2D kernel. Every channel uses the
// radius of the widest Gaussian of the three.
Separable csf_filter(double ppd, double a1, double b1, double a2, double b2) {
    constexpr double pi = std::numbers::pi;
    const double widest = 0.04;  // b1 of blue-yellow, the largest b of all three channels
    Separable f;
    f.radius = int(std::ceil(3.0 * std::sqrt(widest / (2.0 * pi * pi)) * ppd));
    double total = 0.0;
    for (const auto& [a, b] : {std::pair{a1, b1}, std::pair{a2, b2}}) {
        if (a == 0.0) continue;
        std::vector<double> k;
        double sum = 0.0;
        for (int x = -f.radius; x <= f.radius; ++x) {
            k.push_back(std::exp(-pi * pi * (double(x) * x) / (ppd * ppd) / b));
            sum += k.back();
        }
        const double coefficient = a * std::sqrt(pi / b);
        total += coefficient * sum * sum;
        std::vector<double> kx = k;
        for (double& v : kx) v *= coefficient;
        f.terms.push_back({std::move(kx), std::move(k)});
    }
    for (auto& term : f.terms)
        for (double& v : term.first) v /= total;
    return f;
}

// Edge (first derivative of a Gaussian) or point (second derivative) detector along x, with the
// 2D kernel's positive weights summing to 1 and its negative ones to -1, so that a unit step or
// dot reads ~1. The sign depends on x alone, so the normalisation splits between the factors.
Separable feature_filter(double ppd, bool point) {
    const double sd = 0.5 * 0.082 * ppd;  // 0.082 deg: peak to trough of the human edge detector
    Separable f;
    f.radius = int(std::ceil(3.0 * sd));
    std::vector<double> kx, ky;
    double pos = 0.0, neg = 0.0, sum_g = 0.0;
    for (int x = -f.radius; x <= f.radius; ++x) {
        const double g = std::exp(-(double(x) * x) / (2.0 * sd * sd));
        const double v = point ? (double(x) * x / (sd * sd) - 1.0) * g : -x * g;
        kx.push_back(v);
        ky.push_back(g);
        (v > 0 ? pos : neg) += v;
        sum_g += g;
    }
    for (double& v : kx) v = v > 0 ? v / pos : v < 0 ? v / -neg : 0.0;
    for (double& v : ky) v /= sum_g;
    f.terms.push_back({std::move(kx), std::move(ky)});
    return f;
}

// Convolution with the borders clamped (replicated); `transpose` swaps the roles of x and y.
std::vector<double> convolve(const std::vector<double>& img, int w, int h, const Separable& f, bool transpose = false) {
    std::vector<double> out(img.size(), 0.0), rows(img.size());
    const int r = f.radius;
    for (const auto& [kx0, ky0] : f.terms) {
        const std::vector<double>& kx = transpose ? ky0 : kx0;
        const std::vector<double>& ky = transpose ? kx0 : ky0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                double s = 0.0;
                for (int d = -r; d <= r; ++d) s += img[size_t(y) * w + std::clamp(x + d, 0, w - 1)] * kx[size_t(d + r)];
                rows[size_t(y) * w + x] = s;
            }
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                double s = 0.0;
                for (int d = -r; d <= r; ++d) s += rows[size_t(std::clamp(y + d, 0, h - 1)) * w + x] * ky[size_t(d + r)];
                out[size_t(y) * w + x] += s;
            }
    }
    return out;
}

struct Prepared {
    std::vector<Vec3> lab;              // filtered, Hunt-adjusted L*a*b*
    std::vector<double> edge, point;    // feature magnitudes
};

Prepared prepare(const Image& image, double ppd) {
    const int w = image.width, h = image.height;
    const size_t n = size_t(w) * h;
    std::array<std::vector<double>, 3> opp;
    for (auto& c : opp) c.resize(n);
    std::vector<double> grey(n);
    for (size_t p = 0; p < n; ++p) {
        Vec3 rgb;
        for (int c = 0; c < 3; ++c) {
            const float v = image.pixels[p * image.channels + c];
            rgb[c] = std::isnan(v) ? 0.0 : std::clamp(double(v), 0.0, 1.0);  // the display's range
        }
        const Vec3 o = ycxcz_from_rgb(rgb);
        for (int c = 0; c < 3; ++c) opp[c][p] = o[c];
        grey[p] = (o[0] + 16.0) / 116.0;  // achromatic channel, normalised to [0, 1]
    }
    // Table 1 of the paper: achromatic, red-green, blue-yellow (a2 = 0 channels get b2 = 1e-5
    // only to keep the formula finite).
    const Separable ka = csf_filter(ppd, 1.0, 0.0047, 0.0, 1e-5);
    const Separable krg = csf_filter(ppd, 1.0, 0.0053, 0.0, 1e-5);
    const Separable kby = csf_filter(ppd, 34.1, 0.04, 13.5, 0.025);
    opp[0] = convolve(opp[0], w, h, ka);
    opp[1] = convolve(opp[1], w, h, krg);
    opp[2] = convolve(opp[2], w, h, kby);
    Prepared out;
    out.lab.resize(n);
    for (size_t p = 0; p < n; ++p) {
        Vec3 rgb = rgb_from_ycxcz({opp[0][p], opp[1][p], opp[2][p]});
        for (double& v : rgb) v = std::clamp(v, 0.0, 1.0);
        out.lab[p] = hunt_lab_from_rgb(rgb);
    }
    for (bool point : {false, true}) {
        const Separable k = feature_filter(ppd, point);
        const std::vector<double> gx = convolve(grey, w, h, k), gy = convolve(grey, w, h, k, true);
        std::vector<double>& mag = point ? out.point : out.edge;
        mag.resize(n);
        for (size_t p = 0; p < n; ++p) mag[p] = std::hypot(gx[p], gy[p]);
    }
    return out;
}

}  // namespace

FlipResult flip_ldr(const Image& test, const Image& reference, double ppd) {
    if (test.width != reference.width || test.height != reference.height || test.channels < 3 ||
        reference.channels < 3)
        throw std::invalid_argument("flip_ldr: images differ in size or have fewer than 3 channels");
    constexpr double qc = 0.7, qf = 0.5, pc = 0.4, pt = 0.95;
    const Prepared t = prepare(test, ppd), r = prepare(reference, ppd);
    // The largest colour difference: pure green against pure blue.
    const double cmax = std::pow(hyab(hunt_lab_from_rgb({0, 1, 0}), hunt_lab_from_rgb({0, 0, 1})), qc);
    FlipResult out;
    const size_t n = t.lab.size();
    out.map.resize(n);
    double sum = 0.0;
    for (size_t p = 0; p < n; ++p) {
        const double dc = std::pow(hyab(t.lab[p], r.lab[p]), qc);
        const double colour = dc < pc * cmax ? pt * dc / (pc * cmax)
                                             : pt + (dc - pc * cmax) / (cmax - pc * cmax) * (1.0 - pt);
        const double df = std::pow(std::max(std::abs(t.edge[p] - r.edge[p]), std::abs(t.point[p] - r.point[p])) /
                                       std::numbers::sqrt2, qf);
        const double e = std::pow(colour, 1.0 - df);
        out.map[p] = float(e);
        sum += e;
        out.max = std::max(out.max, e);
    }
    out.mean = n ? sum / double(n) : 0.0;
    return out;
}

}  // namespace orbitrace
