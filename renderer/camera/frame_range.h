// Frame selections given on the command line, shared by `orbitrace path`, `orbitrace frames` and
// `orbitrace render`: a single "K", a range "A-B" (inclusive) or "A-B:STEP", and lists of those
// separated by commas ("1-3,5,7-20:4", the way render managers such as OpenJD and Deadline hand
// out chunks). Numbers are frame numbers as the user sees them: a path's frames 0 .. count-1,
// plus --frame-offset when one is given.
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

// One item: "K", "A-B" or "A-B:STEP" within [lowest, lowest + frame_count). Throws InputError
// ("--frames: ...") on bad syntax, A > B, STEP < 1 or frames outside that range.
FrameRange parse_frame_range(const std::string& text, int frame_count, int lowest = 0);

// A comma-separated list of items; the union, ascending, each frame once.
std::vector<int> parse_frame_list(const std::string& text, int frame_count, int lowest = 0,
                                  const std::string& flag = "--frames");

// "K/N": keeps the frames f with (f - lowest) mod N == K, so N shards split any selection and
// together give the same frames as one run. Throws InputError ("--shard: ...").
std::vector<int> select_shard(const std::vector<int>& frames, const std::string& shard, int lowest = 0);

// The output frame numbers of a render or of `orbitrace frames`: `frame` ("K", --frame) or
// `frames` (a list, --frames), else all `frame_count` frames, numbered from `offset`
// (--frame-offset); then `shard` ("K/N", --shard) if given. Throws InputError naming the flag.
std::vector<int> select_frames(int frame_count, int offset, const std::string& frame, const std::string& frames,
                               const std::string& shard);

}  // namespace orbitrace
