// Numbers as users type them and as orbitrace prints them: one home for both.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace orbitrace {

// `x` in the shortest %g form with `digits` significant digits: 17 round-trips a double, 9 a
// float (what headers, messages and fingerprints print).
std::string format_number(double x, int digits = 17);

// Exactly `n` comma-separated finite numbers ("1, 2,3"); InputError naming `place` otherwise,
// with `shape` saying what they mean ("x,y,z").
std::vector<double> parse_number_list(const std::string& place, const std::string& text, size_t n, const char* shape);

}  // namespace orbitrace
