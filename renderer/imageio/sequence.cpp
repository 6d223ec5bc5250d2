#include "imageio/sequence.h"

#include "core/error.h"

#include <cctype>
#include <cstdio>
#include <vector>

namespace orbitrace {

namespace {

struct Field {
    size_t begin = std::string::npos, end = 0;
    int width = 0;
};

// Finds every frame field; only the file-name part may hold one, but a '#' or "%d" anywhere
// counts so that a misplaced field is reported rather than silently ignored.
std::vector<Field> find_fields(const std::string& p) {
    std::vector<Field> out;
    for (size_t i = 0; i < p.size();) {
        if (p[i] == '#') {
            size_t j = i;
            while (j < p.size() && p[j] == '#') ++j;
            out.push_back({i, j, int(j - i)});
            i = j;
        } else if (p[i] == '%' && i + 1 < p.size()) {
            size_t j = i + 1;
            if (p[j] == '%') { i = j + 1; continue; }  // literal percent
            int width = 0;
            while (j < p.size() && std::isdigit(static_cast<unsigned char>(p[j]))) width = width * 10 + (p[j++] - '0');
            if (j < p.size() && p[j] == 'd') {
                out.push_back({i, j + 1, width});
                i = j + 1;
            } else {
                ++i;
            }
        } else {
            ++i;
        }
    }
    return out;
}

}  // namespace

bool has_frame_field(const std::string& pattern) { return find_fields(pattern).size() == 1; }

std::string frame_filename(const std::string& pattern, int frame) {
    const std::vector<Field> fields = find_fields(pattern);
    if (fields.size() != 1)
        throw input_error(pattern, fields.empty() ? "no frame number field in the file name" : "more than one frame number field",
                          "exactly one run of # or one %0Nd", std::to_string(fields.size()) + " fields");
    const Field& f = fields.front();
    char num[32];
    std::snprintf(num, sizeof num, "%0*d", f.width, frame);
    std::string out = pattern.substr(0, f.begin) + num + pattern.substr(f.end);
    // "%%" in a printf-style pattern is a literal percent sign.
    for (size_t i = 0; (i = out.find("%%", i)) != std::string::npos; ++i) out.erase(i, 1);
    return out;
}

}  // namespace orbitrace
