// The chi-square test the BSDF tests run (as pbrt-v4 and Mitsuba 3 test their BSDFs): sampled
// directions binned, against the counts pdf() predicts for each bin.
#pragma once

#include <cmath>
#include <vector>

namespace orbitrace::test {

struct ChiSquare {
    double chi2 = 0.0;
    int dof = -1;
    double p = 1.0;         // the probability of a chi2 this large if sample() follows pdf()
    int impossible_bin = -1;  // a bin with samples where pdf() is 0 (-1: none)
};

// `expected` are counts (probability x samples). Bins expecting fewer than 5 samples are pooled
// into one, as the test requires; p from Wilson-Hilferty: (chi2 / k)^(1/3) is nearly normal with
// mean 1 - 2/(9k) and variance 2/(9k).
inline ChiSquare chi_square(const std::vector<double>& observed, const std::vector<double>& expected) {
    ChiSquare r;
    double pooled_o = 0.0, pooled_e = 0.0;
    for (size_t i = 0; i < observed.size(); ++i) {
        const double e = expected[i];
        if (e == 0.0) {
            if (observed[i] != 0.0 && r.impossible_bin < 0) r.impossible_bin = int(i);
        } else if (e < 5.0) {
            pooled_o += observed[i];
            pooled_e += e;
        } else {
            r.chi2 += (observed[i] - e) * (observed[i] - e) / e;
            ++r.dof;
        }
    }
    if (pooled_e > 0.0) {
        r.chi2 += (pooled_o - pooled_e) * (pooled_o - pooled_e) / pooled_e;
        ++r.dof;
    }
    if (r.dof > 0) {
        const double k = r.dof, z = (std::cbrt(r.chi2 / k) - (1.0 - 2.0 / (9.0 * k))) / std::sqrt(2.0 / (9.0 * k));
        r.p = 0.5 * std::erfc(z / std::sqrt(2.0));
    }
    return r;
}

}  // namespace orbitrace::test
