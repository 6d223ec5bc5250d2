#include "imageio/sequence.h"

#include "core/error.h"

#include <algorithm>
#include <cctype>
#include <cstdio>

namespace orbitrace {
namespace {

// The pattern split around its single frame field, with '%%' already unescaped.
struct ParsedPattern {
    std::string prefix;
    int width = 0;  // minimum digits, zero padded
    std::string suffix;
};

constexpr const char* kExpectedField = "one frame field: a run of '#' or %d / %0Nd";

ParsedPattern parse_pattern(const std::string& pattern) {
    ParsedPattern parsed;
    bool found = false;
    std::string* out = &parsed.prefix;
    auto field = [&](int width) {
        if (found)
            throw input_error(pattern, "the frame pattern has more than one frame field",
                              kExpectedField);
        // A frame number has at most 10 digits; a wider field would be cut off by the
        // formatting buffer and every frame would get the same name.
        if (width > 10)
            throw input_error(pattern, "frame field too wide", "at most 10 digits (##########)",
                              std::to_string(width) + " digits");
        found = true;
        parsed.width = width;
        out = &parsed.suffix;
    };
    for (size_t i = 0; i < pattern.size();) {
        const char c = pattern[i];
        if (c == '#') {
            const size_t end = pattern.find_first_not_of('#', i);
            const size_t run = (end == std::string::npos ? pattern.size() : end) - i;
            field(int(run));
            i += run;
        } else if (c == '%') {
            if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
                *out += '%';
                i += 2;
                continue;
            }
            // %d, %0Nd or %Nd (printf pads the latter with spaces; frames want zeros, so only
            // the zero-padded and unpadded forms are accepted).
            size_t j = i + 1;
            bool zero = false;
            if (j < pattern.size() && pattern[j] == '0') { zero = true; ++j; }
            const size_t digits_start = j;
            while (j < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[j]))) ++j;
            const std::string digits = pattern.substr(digits_start, j - digits_start);
            if (j >= pattern.size() || pattern[j] != 'd' || (!digits.empty() && !zero) ||
                (zero && digits.empty()) || digits.size() > 2)
                throw input_error(pattern, "unsupported printf field in the frame pattern",
                                  "%d or %0Nd, e.g. %04d",
                                  "'" + pattern.substr(i, std::min(j + 1, pattern.size()) - i) + "'");
            field(digits.empty() ? 0 : std::stoi(digits));
            i = j + 1;
        } else {
            *out += c;
            ++i;
        }
    }
    if (!found)
        throw input_error(pattern, "the frame pattern has no frame field", kExpectedField);
    return parsed;
}

std::string format_number(int frame, int width) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%0*d", width, frame);
    return buf;
}

}  // namespace

std::string frame_filename(const std::string& pattern, int frame) {
    const ParsedPattern p = parse_pattern(pattern);
    return p.prefix + format_number(frame, p.width) + p.suffix;
}

bool has_frame_field(const std::string& pattern) {
    if (pattern.find_first_of("#%") == std::string::npos) return false;
    parse_pattern(pattern);
    return true;
}

std::vector<SequenceFrame> find_sequence_frames(const std::string& pattern) {
    const ParsedPattern p = parse_pattern(pattern);
    if (p.suffix.find('/') != std::string::npos)
        throw input_error(pattern, "the frame field must be in the file name, not a folder");
    const size_t slash = p.prefix.rfind('/');
    const std::string folder_prefix = slash == std::string::npos ? "" : p.prefix.substr(0, slash + 1);
    const std::string name_prefix = p.prefix.substr(folder_prefix.size());
    const std::filesystem::path folder = folder_prefix.empty() ? "." : folder_prefix;
    std::error_code ec;
    if (!std::filesystem::is_directory(folder, ec))
        throw input_error(pattern, "the folder of the frames does not exist", {},
                          "no folder " + folder.string());

    std::vector<SequenceFrame> frames;
    for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
        const std::string name = entry.path().filename().string();
        if (name.size() <= name_prefix.size() + p.suffix.size() ||
            name.compare(0, name_prefix.size(), name_prefix) != 0 ||
            name.compare(name.size() - p.suffix.size(), p.suffix.size(), p.suffix) != 0)
            continue;
        const std::string number =
            name.substr(name_prefix.size(), name.size() - name_prefix.size() - p.suffix.size());
        const size_t first_digit = number[0] == '-' ? 1 : 0;
        if (number.size() == first_digit || number.size() > 10 ||
            !std::all_of(number.begin() + first_digit, number.end(),
                         [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
            continue;
        const long long value = std::stoll(number);
        if (value < -1000000000LL || value > 1000000000LL) continue;
        // Only canonical spellings, so one frame number maps to one file.
        if (format_number(int(value), p.width) != number) continue;
        frames.push_back({int(value), folder_prefix + name});
    }
    if (ec) throw input_error(folder.string(), "cannot list the folder: " + ec.message());
    std::sort(frames.begin(), frames.end(),
              [](const SequenceFrame& a, const SequenceFrame& b) { return a.frame < b.frame; });
    return frames;
}

}  // namespace orbitrace
