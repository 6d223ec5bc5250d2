// Writes a sequence's frames on a background thread, so frame k+1 renders while frame k is
// encoded, fsynced and renamed into place (write_exr's atomic write). One write is in flight at
// most: submit() first waits for the previous one and rethrows its error, so a failed write
// (disk full) stops the sequence after at most one more rendered frame, and frames are written
// in order. Each frame is still all-or-nothing on disk.
#pragma once

#include "imageio/exr.h"

#include <atomic>
#include <filesystem>
#include <functional>
#include <future>

namespace orbitrace {

class FrameWriter {
public:
    FrameWriter() = default;
    ~FrameWriter();  // waits for a write in flight; its error, if any, is dropped: call finish()
    FrameWriter(const FrameWriter&) = delete;
    FrameWriter& operator=(const FrameWriter&) = delete;

    // `make` builds the image on the writer thread (it may own the rendered buffers); `written`
    // runs there after the rename.
    void submit(std::filesystem::path file, std::function<ExrImage()> make, ExrPixelType type, ExrCompression compression,
                std::function<void()> written = {});
    // Waits for the write in flight, rethrowing its error.
    void finish();

private:
    std::future<void> m_pending;
};

}  // namespace orbitrace
