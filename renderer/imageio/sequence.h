// Frame-sequence file names: a run of '#' (zero-padded to its length) or a printf-style %d /
// %0Nd field stands for the frame number, e.g. out/frame_####.exr -> out/frame_0007.exr.
#pragma once

#include <string>

namespace orbitrace {

// True when the pattern has exactly one frame-number field.
bool has_frame_field(const std::string& pattern);

// Throws InputError when the pattern has no frame field or more than one.
std::string frame_filename(const std::string& pattern, int frame);

}  // namespace orbitrace
