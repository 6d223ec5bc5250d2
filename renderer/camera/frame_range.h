// Frame selections given on the command line: "A-B" (inclusive), "A-B:STEP" or a single "K",
// 0-based and within a path's frame count. Shared by `orbitrace path` and `orbitrace render`.
#pragma once

#include <string>
#include <vector>

namespace orbitrace {

struct FrameRange {
    int first = 0;            // first selected frame
    int last = 0;             // last frame of the range (inclusive; a frame only if on a step)
    int step = 1;             // stride, >= 1
    std::vector<int> frames;  // first, first + step, ... <= last
};

// Every frame of a path with `frame_count` frames.
FrameRange all_frames(int frame_count);

// Throws InputError ("--frames: ...") on bad syntax, A > B, STEP < 1 or frames outside
// [0, frame_count).
FrameRange parse_frame_range(const std::string& text, int frame_count);

}  // namespace orbitrace
