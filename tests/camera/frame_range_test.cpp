// --frames parsing shared by `orbitrace path` and `orbitrace render`.
#include "camera/frame_range.h"
#include "core/error.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace orbitrace {
namespace {

std::string error_of(const std::string& text, int frame_count) {
    try {
        parse_frame_range(text, frame_count);
    } catch (const InputError& e) {
        return e.what();
    }
    return "no error";
}

TEST(FrameRange, AcceptedForms) {
    EXPECT_EQ(parse_frame_range("3-5", 120).frames, (std::vector<int>{3, 4, 5}));
    EXPECT_EQ(parse_frame_range("0-10:5", 120).frames, (std::vector<int>{0, 5, 10}));
    EXPECT_EQ(parse_frame_range("1-10:4", 120).frames, (std::vector<int>{1, 5, 9}));
    EXPECT_EQ(parse_frame_range("7", 120).frames, (std::vector<int>{7}));
    EXPECT_EQ(parse_frame_range("119-119", 120).frames, (std::vector<int>{119}));
    EXPECT_EQ(parse_frame_range("0-119", 120).frames.size(), 120u);
    EXPECT_EQ(all_frames(3).frames, (std::vector<int>{0, 1, 2}));
    const FrameRange r = parse_frame_range("2-9:3", 120);
    EXPECT_EQ(r.first, 2);
    EXPECT_EQ(r.last, 9);
    EXPECT_EQ(r.step, 3);
}

TEST(FrameRange, Errors) {
    const std::string expected =
        "; expected A-B, A-B:STEP or K with 0 <= A <= B <= 119 and STEP >= 1, found ";
    EXPECT_EQ(error_of("3-x", 120), "--frames: malformed frame range" + expected + "\"3-x\"");
    EXPECT_EQ(error_of("5-3", 120), "--frames: range runs backwards" + expected + "\"5-3\"");
    EXPECT_EQ(error_of("3-200", 120), "--frames: frame out of range" + expected + "\"3-200\"");
    EXPECT_EQ(error_of("120", 120), "--frames: frame out of range" + expected + "\"120\"");
    EXPECT_EQ(error_of("3-5:0", 120), "--frames: step must be at least 1" + expected + "\"3-5:0\"");
    for (const char* bad : {"", "-3", "3-", " 3", "3 ", "+3", "3-5:", "1-2-3", "3:2", "3-5:-1",
                            "1.5", "99999999999999999999"})
        EXPECT_EQ(error_of(bad, 120).rfind("--frames: malformed frame range", 0), 0u) << bad;
}

TEST(FrameList, UnionOfItemsAscendingEachOnce) {
    EXPECT_EQ(parse_frame_list("1-3,5,7-20:4", 120), (std::vector<int>{1, 2, 3, 5, 7, 11, 15, 19}));
    EXPECT_EQ(parse_frame_list("9,1-3,2", 120), (std::vector<int>{1, 2, 3, 9}));
    EXPECT_EQ(parse_frame_list("1001-1003", 120, 1001), (std::vector<int>{1001, 1002, 1003}));
    EXPECT_THROW(parse_frame_list("1000", 120, 1001), InputError);
    EXPECT_THROW(parse_frame_list("1121", 120, 1001), InputError);
    for (const char* bad : {"", ",", "1,", ",1", "1,,2", "1;2"}) EXPECT_THROW(parse_frame_list(bad, 120), InputError) << bad;
}

TEST(FrameList, ShardsPartitionAnySelection) {
    const std::vector<int> frames = parse_frame_list("1001-1010,1020", 30, 1001);
    std::vector<int> all;
    for (int k = 0; k < 3; ++k) {
        const std::vector<int> mine = select_shard(frames, std::to_string(k) + "/3", 1001);
        for (int f : mine) EXPECT_EQ((f - 1001) % 3, k);
        all.insert(all.end(), mine.begin(), mine.end());
    }
    std::sort(all.begin(), all.end());
    EXPECT_EQ(all, frames);
    for (const char* bad : {"3/3", "-1/3", "1/0", "1", "1/2/3", "a/b"}) EXPECT_THROW(select_shard(frames, bad), InputError) << bad;
}

}  // namespace
}  // namespace orbitrace
