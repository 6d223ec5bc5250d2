#include "imageio/sequence.h"

#include "core/error.h"
#include "imageio/test_util.h"

#include <gtest/gtest.h>

#include <fstream>

namespace orbitrace {
namespace {

TEST(FrameFilename, HashRunsAreZeroPadded) {
    EXPECT_EQ(frame_filename("out/frame_####.exr", 7), "out/frame_0007.exr");
    EXPECT_EQ(frame_filename("out/frame_####.exr", 12345), "out/frame_12345.exr");  // not cut
    EXPECT_EQ(frame_filename("f#.png", 3), "f3.png");
    EXPECT_EQ(frame_filename("####", 0), "0000");
    EXPECT_EQ(frame_filename("f_###.exr", -4), "f_-04.exr");  // as printf %03d
}

TEST(FrameFilename, PrintfFields) {
    EXPECT_EQ(frame_filename("out/frame_%04d.exr", 42), "out/frame_0042.exr");
    EXPECT_EQ(frame_filename("frame_%d.exr", 42), "frame_42.exr");
    EXPECT_EQ(frame_filename("100%%_%03d.exr", 5), "100%_005.exr");
    EXPECT_EQ(frame_filename("%010d", 5), "0000000005");
}

void expect_input_error(const std::string& pattern, const std::string& message) {
    try {
        frame_filename(pattern, 1);
        FAIL() << "expected InputError for " << pattern;
    } catch (const InputError& e) {
        EXPECT_EQ(e.what(), message);
    }
}

TEST(FrameFilename, BadPatternsAreInputErrors) {
    expect_input_error("out/frame.exr",
                       "out/frame.exr: the frame pattern has no frame field; expected one frame "
                       "field: a run of '#' or %d / %0Nd");
    expect_input_error("f_##_v##.exr",
                       "f_##_v##.exr: the frame pattern has more than one frame field; expected "
                       "one frame field: a run of '#' or %d / %0Nd");
    expect_input_error("f_%04d_%d.exr",
                       "f_%04d_%d.exr: the frame pattern has more than one frame field; expected "
                       "one frame field: a run of '#' or %d / %0Nd");
    expect_input_error("f_%s.exr",
                       "f_%s.exr: unsupported printf field in the frame pattern; expected %d or "
                       "%0Nd, e.g. %04d, found '%s'");
    expect_input_error("f_%4d.exr",
                       "f_%4d.exr: unsupported printf field in the frame pattern; expected %d or "
                       "%0Nd, e.g. %04d, found '%4d'");
    expect_input_error("f_%", "f_%: unsupported printf field in the frame pattern; expected %d or "
                              "%0Nd, e.g. %04d, found '%'");
    expect_input_error("100%%.exr",
                       "100%%.exr: the frame pattern has no frame field; expected one frame "
                       "field: a run of '#' or %d / %0Nd");
}

TEST(HasFrameField, PlainNamesFieldsAndMalformedFields) {
    EXPECT_FALSE(has_frame_field("out/cornell.exr"));
    EXPECT_TRUE(has_frame_field("out/f_####.exr"));
    EXPECT_TRUE(has_frame_field("out/f_%04d.exr"));
    EXPECT_THROW(has_frame_field("out/f_%s.exr"), InputError);
    EXPECT_THROW(has_frame_field("out/f_##_##.exr"), InputError);
}

TEST(FindSequenceFrames, ListsCanonicalNamesInFrameOrder) {
    test::ScratchDir dir;
    for (const char* name : {"f_0010.exr", "f_0002.exr", "f_0003.exr", "f_12345.exr",
                             "f_002.exr", "f_00002.exr", "f_abcd.exr", "f_0004.exr.tmp",
                             ".f_0005.exr.tmp-1", "g_0001.exr", "f_.exr"})
        std::ofstream(dir / name) << "x";
    const auto frames = find_sequence_frames((dir.path() / "f_####.exr").string());
    ASSERT_EQ(frames.size(), 4u);
    EXPECT_EQ(frames[0].frame, 2);
    EXPECT_EQ(frames[0].file, dir / "f_0002.exr");
    EXPECT_EQ(frames[1].frame, 3);
    EXPECT_EQ(frames[2].frame, 10);
    EXPECT_EQ(frames[3].frame, 12345);

    const auto unpadded = find_sequence_frames((dir.path() / "f_%d.exr").string());
    ASSERT_EQ(unpadded.size(), 1u);  // only f_12345.exr spells its number without padding
    EXPECT_EQ(unpadded[0].frame, 12345);
}

TEST(FindSequenceFrames, RelativePatternAndErrors) {
    test::ScratchDir dir;
    std::ofstream(dir / "a_01.png") << "x";
    const auto old = std::filesystem::current_path();
    std::filesystem::current_path(dir.path());
    const auto frames = find_sequence_frames("a_##.png");
    std::filesystem::current_path(old);
    ASSERT_EQ(frames.size(), 1u);
    EXPECT_EQ(frames[0].file, "a_01.png");

    EXPECT_TRUE(find_sequence_frames((dir.path() / "none_##.png").string()).empty());
    EXPECT_THROW(find_sequence_frames((dir.path() / "missing/a_##.png").string()), InputError);
    EXPECT_THROW(find_sequence_frames((dir.path() / "shot_##/a.png").string()), InputError);
    EXPECT_THROW(find_sequence_frames((dir.path() / "a.png").string()), InputError);
}

}  // namespace
}  // namespace orbitrace
