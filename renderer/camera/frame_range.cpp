#include "camera/frame_range.h"

#include "core/error.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <limits>
#include <sstream>

namespace orbitrace {
namespace {

// Parses digits only: no sign, no spaces, no "+", so "-3" or " 3" cannot slip through as 3.
bool parse_index(const std::string& text, size_t begin, size_t end, int& out) {
    if (begin >= end) return false;
    for (size_t i = begin; i < end; ++i)
        if (!std::isdigit(static_cast<unsigned char>(text[i]))) return false;
    const auto [ptr, ec] = std::from_chars(text.data() + begin, text.data() + end, out);
    return ec == std::errc() && ptr == text.data() + end;
}

FrameRange make_range(int first, int last, int step) {
    FrameRange r{first, last, step, {}};
    for (long long f = first; f <= last; f += step) r.frames.push_back(int(f));
    return r;
}

}  // namespace

FrameRange all_frames(int frame_count) { return make_range(0, frame_count - 1, 1); }

FrameRange parse_frame_range(const std::string& text, int frame_count, int lowest) {
    const long long highest = (long long)lowest + frame_count - 1;
    const std::string syntax = "A-B, A-B:STEP or K with " + std::to_string(lowest) + " <= A <= B <= " +
                               std::to_string(highest) + " and STEP >= 1";
    const std::string found = "\"" + text + "\"";
    const size_t dash = text.find('-');
    const size_t colon = text.find(':');
    int first = 0, last = 0, step = 1;
    bool ok;
    if (dash == std::string::npos) {
        ok = colon == std::string::npos && parse_index(text, 0, text.size(), first);
        last = first;
    } else {
        const size_t last_end = colon == std::string::npos ? text.size() : colon;
        ok = colon == std::string::npos || colon > dash;
        ok = ok && parse_index(text, 0, dash, first) && parse_index(text, dash + 1, last_end, last);
        if (ok && colon != std::string::npos) ok = parse_index(text, colon + 1, text.size(), step);
    }
    if (!ok) throw input_error("--frames", "malformed frame range", syntax, found);
    if (step < 1) throw input_error("--frames", "step must be at least 1", syntax, found);
    if (first > last) throw input_error("--frames", "range runs backwards", syntax, found);
    if (first < lowest || last > highest) throw input_error("--frames", "frame out of range", syntax, found);
    return make_range(first, last, step);
}

std::vector<int> parse_frame_list(const std::string& text, int frame_count, int lowest, const std::string& flag) {
    std::vector<int> frames;
    size_t begin = 0;
    while (true) {
        const size_t comma = text.find(',', begin);
        const std::string item = text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
        try {
            const FrameRange r = parse_frame_range(item, frame_count, lowest);
            frames.insert(frames.end(), r.frames.begin(), r.frames.end());
        } catch (const InputError& e) {
            // Name the whole list and the flag the user typed, not just the item.
            std::string what = e.what();
            what = what.substr(what.find(':') + 2);
            if (text.find(',') != std::string::npos) what += " (in the list \"" + text + "\")";
            throw InputError(flag + ": " + what);
        }
        if (comma == std::string::npos) break;
        begin = comma + 1;
    }
    std::sort(frames.begin(), frames.end());
    frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
    return frames;
}

std::vector<int> select_shard(const std::vector<int>& frames, const std::string& shard, int lowest) {
    int k = -1, n = -1;
    char slash = 0, extra = 0;
    std::istringstream in(shard);
    if (!(in >> k >> slash >> n) || slash != '/' || (in >> extra) || n < 1 || k < 0 || k >= n)
        throw input_error("--shard", "malformed shard", "K/N with 0 <= K < N", "'" + shard + "'");
    std::vector<int> mine;
    for (int f : frames)
        if ((long long)(f - (long long)lowest) % n == k) mine.push_back(f);
    return mine;
}

std::vector<int> select_frames(int frame_count, int offset, const std::string& frame, const std::string& frames,
                               const std::string& shard) {
    if (offset < 0 || offset > 100000000)
        throw input_error("--frame-offset", "out of range", "0 <= N <= 100000000", std::to_string(offset));
    if (!frame.empty() && !frames.empty()) throw input_error("--frame/--frames", "given together", "one of them");
    if (frame.find_first_of(",-") != std::string::npos)
        throw input_error("--frame", "one frame number expected", "K (use --frames for ranges and lists)", "'" + frame + "'");
    std::vector<int> selected;
    if (!frame.empty()) selected = parse_frame_list(frame, frame_count, offset, "--frame");
    else if (!frames.empty()) selected = parse_frame_list(frames, frame_count, offset);
    else
        for (int f = 0; f < frame_count; ++f) selected.push_back(f + offset);
    return shard.empty() ? selected : select_shard(selected, shard, offset);
}

}  // namespace orbitrace
