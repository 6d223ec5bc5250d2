// libFuzzer target: read_exr, which reads whatever is at a frame's output path on --resume (and
// every reference of a golden check). Any input must either read into an image whose layers hold
// width x height x channels values, or be rejected with an exception; no crash, no overread.
// The bytes go through a memfd, so read_exr sees a real file without touching the disk.
#include "imageio/exr.h"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <exception>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const int fd = memfd_create("fuzz.exr", MFD_CLOEXEC);
    if (fd < 0) std::abort();
    for (size_t done = 0; done < size;) {
        const ssize_t n = ::write(fd, data + done, size - done);
        if (n <= 0) std::abort();
        done += size_t(n);
    }
    try {
        // 2^26 values (256 MiB as float): headers claiming more are refused before allocation,
        // so the fuzzer explores the decoder, not the allocator.
        const orbitrace::ExrImage image = orbitrace::read_exr("/proc/self/fd/" + std::to_string(fd), int64_t(1) << 26);
        for (const orbitrace::ExrLayer& layer : image.layers)
            if (layer.pixels.size() != size_t(image.width) * size_t(image.height) * layer.channels.size()) std::abort();
    } catch (const std::exception&) {
    }
    ::close(fd);
    return 0;
}
