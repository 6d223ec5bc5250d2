#include "core/numbers.h"

#include "core/error.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace orbitrace {

std::string format_number(double x, int digits) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.*g", digits, x);
    return buf;
}

std::vector<double> parse_number_list(const std::string& place, const std::string& text, size_t n, const char* shape) {
    std::vector<double> out;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        double v = 0.0;
        const char* b = item.data();
        const char* e = b + item.size();
        while (b < e && *b == ' ') ++b;
        auto [ptr, ec] = std::from_chars(b, e, v);
        if (ec != std::errc() || ptr != e || !std::isfinite(v))
            throw input_error(place, "not a list of numbers", std::to_string(n) + " comma-separated finite numbers " + shape,
                              "'" + text + "'");
        out.push_back(v);
    }
    if (out.size() != n)
        throw input_error(place, "wrong number of values", std::to_string(n) + " comma-separated numbers " + shape,
                          std::to_string(out.size()) + " in '" + text + "'");
    return out;
}

}  // namespace orbitrace
