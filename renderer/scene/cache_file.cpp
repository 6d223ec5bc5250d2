#include "scene/cache_file.h"

#include "core/hash.h"

#include <tbb/parallel_for.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <cstring>

namespace orbitrace {

namespace fs = std::filesystem;

namespace {

bool write_all(int fd, const void* data, size_t size) {
    const auto* p = static_cast<const uint8_t*>(data);
    while (size > 0) {
        const ssize_t n = ::write(fd, p, size);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return false;
        p += n;
        size -= size_t(n);
    }
    return true;
}

bool fail(std::string* why, const std::string& what) {
    if (why) *why = what;
    return false;
}

}  // namespace

CacheFd::~CacheFd() {
    if (m_fd >= 0) ::close(m_fd);
}

namespace {

// One chunk's hash: four independent lanes over 32-byte stripes (xxHash64's round: acc += word *
// P2, rotate, acc *= P1), so the CPU runs four multiply chains at once instead of ContentHash's
// one; the tail and the lanes are then folded by ContentHash. Each round is a bijection of the
// lane's state for a given word and of the word for a given state, so a change to any one word
// always changes its lane's final value. About 3x ContentHash's speed (13 against 3.8 GB/s on
// one core here): verifying a warm courtyard's 600 MB of texture entries was a third of its 8 x 8
// process (docs/performance.md).
uint64_t chunk_hash(const uint8_t* data, size_t size) {
    constexpr uint64_t kP1 = 0x9e3779b185ebca87ull, kP2 = 0xc2b2ae3d27d4eb4full;
    auto round = [](uint64_t acc, uint64_t word) {
        acc += word * kP2;
        acc = (acc << 31) | (acc >> 33);
        return acc * kP1;
    };
    auto load = [](const uint8_t* p) {
        uint64_t v;
        std::memcpy(&v, p, 8);
        if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap64(v);
        return v;
    };
    uint64_t v0 = kP1 + kP2, v1 = kP2, v2 = 0, v3 = 0 - kP1;
    size_t i = 0;
    for (; i + 32 <= size; i += 32) {
        v0 = round(v0, load(data + i));
        v1 = round(v1, load(data + i + 8));
        v2 = round(v2, load(data + i + 16));
        v3 = round(v3, load(data + i + 24));
    }
    return ContentHash().add(v0).add(v1).add(v2).add(v3).add(std::span(data + i, size - i)).value();
}

}  // namespace

int cache_open_entry(const fs::path& file, void* header, size_t header_size, size_t header_bytes,
                     uint64_t* file_size, std::string* why) {
    CacheFd fd(::open(file.c_str(), O_RDONLY | O_CLOEXEC));
    if (fd.get() < 0) {
        if (why) *why = errno == ENOENT ? "not cached" : std::strerror(errno);
        return -1;
    }
    struct stat st{};
    if (::fstat(fd.get(), &st) != 0 || uint64_t(st.st_size) < header_bytes ||
        ::pread(fd.get(), header, header_size, 0) != ssize_t(header_size)) {
        if (why) *why = "truncated header";
        return -1;
    }
    *file_size = uint64_t(st.st_size);
    return fd.release();
}

uint64_t cache_payload_hash(const uint8_t* data, size_t size) {
    constexpr size_t kChunk = size_t(1) << 20;
    std::vector<uint64_t> chunks((size + kChunk - 1) / kChunk);
    tbb::parallel_for(size_t(0), chunks.size(), [&](size_t i) {
        const size_t begin = i * kChunk;
        chunks[i] = chunk_hash(data + begin, std::min(kChunk, size - begin));
    });
    ContentHash all;
    all.add(uint64_t(size));
    for (uint64_t c : chunks) all.add(c);
    return all.value();
}

bool cache_write_atomic(const fs::path& file, const std::vector<std::span<const uint8_t>>& parts, std::string* why) {
    std::error_code ec;
    fs::create_directories(file.parent_path(), ec);
    if (ec) return fail(why, file.parent_path().string() + ": " + ec.message());
    static std::atomic<uint64_t> counter{0};
    std::string temp_name = file.string();
    temp_name += ".tmp.";
    temp_name += std::to_string(::getpid());
    temp_name += '.';
    temp_name += std::to_string(counter++);
    const fs::path temp = temp_name;
    CacheFd fd(::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644));
    if (fd.get() < 0) return fail(why, temp.string() + ": " + std::strerror(errno));
    bool written = true;
    for (const std::span<const uint8_t>& part : parts)
        if (!(written = write_all(fd.get(), part.data(), part.size()))) break;
    const int write_errno = errno;
    if (!written || ::close(fd.release()) != 0) {
        const int err = written ? errno : write_errno;
        fs::remove(temp, ec);
        return fail(why, temp.string() + ": " + std::strerror(err));
    }
    if (::rename(temp.c_str(), file.c_str()) != 0) {
        const int err = errno;
        fs::remove(temp, ec);
        return fail(why, file.string() + ": " + std::strerror(err));
    }
    return true;
}

std::shared_ptr<void> cache_map_readonly(int fd, size_t length, std::string* why) {
    void* map = ::mmap(nullptr, length, PROT_READ, MAP_PRIVATE, fd, 0);
    if (map == MAP_FAILED) {
        fail(why, std::string("mmap: ") + std::strerror(errno));
        return nullptr;
    }
    return std::shared_ptr<void>(map, [length](void* p) { ::munmap(p, length); });
}

}  // namespace orbitrace
