#include "output/frame_writer.h"

#include <pthread.h>

#include <csignal>

namespace orbitrace {

FrameWriter::~FrameWriter() {
    if (m_pending.valid()) m_pending.wait();
}

void FrameWriter::submit(std::filesystem::path file, std::function<ExrImage()> make, ExrPixelType type,
                         ExrCompression compression, std::function<void()> written) {
    finish();
    m_pending = std::async(std::launch::async, [file = std::move(file), make = std::move(make), type, compression,
                                                written = std::move(written)] {
        // SIGINT/SIGTERM go to the threads that handle them, never into this thread's write()
        // calls (which would fail with EINTR and lose the frame).
        sigset_t block;
        sigemptyset(&block);
        sigaddset(&block, SIGINT);
        sigaddset(&block, SIGTERM);
        pthread_sigmask(SIG_BLOCK, &block, nullptr);
        write_exr(file, make(), type, compression);
        if (written) written();
    });
}

void FrameWriter::finish() {
    if (!m_pending.valid()) return;
    std::future<void> f = std::move(m_pending);
    f.get();
}

}  // namespace orbitrace
