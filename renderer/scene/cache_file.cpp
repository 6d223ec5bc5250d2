#include "scene/cache_file.h"

#include "core/hash.h"

#include <tbb/parallel_for.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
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

uint64_t cache_payload_hash(const uint8_t* data, size_t size) {
    constexpr size_t kChunk = size_t(1) << 20;
    std::vector<uint64_t> chunks((size + kChunk - 1) / kChunk);
    tbb::parallel_for(size_t(0), chunks.size(), [&](size_t i) {
        const size_t begin = i * kChunk;
        chunks[i] = ContentHash().add(std::span(data + begin, std::min(kChunk, size - begin))).value();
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
