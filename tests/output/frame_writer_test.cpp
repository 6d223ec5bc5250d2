// The background frame writer: frames land complete and in order, at most one write is in
// flight, and a failed write is reported by the next submit() or by finish().
#include "output/frame_writer.h"

#include "scratch.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <chrono>
#include <filesystem>
#include <thread>

#include <unistd.h>

namespace orbitrace {
namespace {

namespace fs = std::filesystem;

ExrImage tiny(float value) {
    ExrImage img;
    img.width = 4;
    img.height = 2;
    img.layers.push_back({"", {"R", "G", "B", "A"}, std::vector<float>(4 * 2 * 4, value)});
    return img;
}

fs::path frame_file(const fs::path& dir, int f) {
    char name[32];
    std::snprintf(name, sizeof name, "f%d.exr", f);
    return dir / name;
}

fs::path fresh(const std::string& name) { return test::scratch_dir("writer_" + name); }

TEST(FrameWriter, WritesEveryFrameInOrderWithOneInFlight) {
    const fs::path dir = fresh("order");
    FrameWriter w;
    std::atomic<int> in_flight{0}, most{0}, last{-1};
    bool in_order = true;
    for (int f = 0; f < 6; ++f) {
        w.submit(
            frame_file(dir, f),
            [&, f] {
                most = std::max(most.load(), ++in_flight);
                std::this_thread::sleep_for(std::chrono::milliseconds(20));
                return tiny(float(f));
            },
            ExrPixelType::float32, ExrCompression::zip,
            [&, f] {
                --in_flight;
                in_order = in_order && last.load() == f - 1;
                last = f;
            });
    }
    w.finish();
    EXPECT_EQ(last.load(), 5);
    EXPECT_TRUE(in_order);
    EXPECT_EQ(most.load(), 1);
    for (int f = 0; f < 6; ++f) {
        const ExrImage back = read_exr(frame_file(dir, f));
        EXPECT_EQ(back.layers.at(0).pixels.at(0), float(f));
    }
}

TEST(FrameWriter, AFailedWriteIsReportedAndLeavesNothingBehind) {
    const fs::path dir = fresh("fail");
    FrameWriter w;
    // The second frame's folder does not exist: its write fails on the writer thread.
    w.submit(dir / "a.exr", [] { return tiny(1.0f); }, ExrPixelType::half, ExrCompression::zip);
    w.submit(dir / "missing" / "b.exr", [] { return tiny(2.0f); }, ExrPixelType::half, ExrCompression::zip);
    EXPECT_ANY_THROW(w.finish());
    EXPECT_NO_THROW(w.finish());  // reported once
    EXPECT_TRUE(fs::exists(dir / "a.exr"));
    // The same failure surfaces at the next submit, which then does not write its frame.
    w.submit(dir / "missing" / "c.exr", [] { return tiny(3.0f); }, ExrPixelType::half, ExrCompression::zip);
    EXPECT_ANY_THROW(w.submit(dir / "d.exr", [] { return tiny(4.0f); }, ExrPixelType::half, ExrCompression::zip));
    w.finish();
    EXPECT_FALSE(fs::exists(dir / "d.exr"));
}

}  // namespace
}  // namespace orbitrace
