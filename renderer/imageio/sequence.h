// Frame sequences on disk. A pattern names every frame with one frame field in its file name:
// a run of '#' ("frame_####.exr" -> frame_0007.exr) or a printf field ("frame_%04d.exr", "%d").
// Numbers wider than the field are not cut ("#" with frame 12 -> "12"), as with printf.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace orbitrace {

// Throws InputError naming the pattern if it has no frame field, more than one, or an
// unsupported printf conversion ('%%' is a literal percent sign).
std::string frame_filename(const std::string& pattern, int frame);

// True when the name has a frame field; false when it has neither '#' nor '%' (a plain file
// name); throws like frame_filename when it tries to have one but the field is malformed.
bool has_frame_field(const std::string& pattern);

struct SequenceFrame {
    int frame = 0;
    std::filesystem::path file;
};

// The existing files of the pattern, by increasing frame number (exactly the names that
// frame_filename produces, so "f_####" does not match f_7 or f_00007). The frame field must be
// in the file name, not in a folder. Throws InputError for a bad pattern or a missing folder.
std::vector<SequenceFrame> find_sequence_frames(const std::string& pattern);

}  // namespace orbitrace
