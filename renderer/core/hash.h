// A 64-bit content hash for fingerprints: which scene, path and settings made a frame. Not
// cryptographic (nothing here defends against a forged collision); it only has to tell two
// different inputs apart, and to be the same on every machine and run. Eight bytes a step
// (a multiply-xorshift mix in the manner of wyhash / MurmurHash3's finaliser), little-endian
// reads, so a file hashes the same whatever the CPU.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>

namespace orbitrace {

class ContentHash {
public:
    ContentHash& add(std::span<const uint8_t> bytes) {
        const uint8_t* p = bytes.data();
        size_t n = bytes.size();
        m_length += n;
        for (; n >= 8; p += 8, n -= 8) mix(load8(p));
        if (n) mix(load_le(p, n) ^ (uint64_t(n) << 56));
        return *this;
    }
    ContentHash& add(std::string_view s) {
        add(std::span(reinterpret_cast<const uint8_t*>(s.data()), s.size()));
        return add(uint64_t(s.size()));  // "ab","c" and "a","bc" differ
    }
    ContentHash& add(uint64_t v) {
        mix(v);
        return *this;
    }

    uint64_t value() const { return finalise(m_state ^ m_length); }
    std::string hex() const { return to_hex(value()); }

    static std::string to_hex(uint64_t v) {
        static const char digits[] = "0123456789abcdef";
        std::string s(16, '0');
        for (int i = 15; i >= 0; --i, v >>= 4) s[size_t(i)] = digits[v & 15];
        return s;
    }

private:
    static uint64_t load8(const uint8_t* p) {
        uint64_t v;
        std::memcpy(&v, p, 8);
        if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap64(v);
        return v;
    }
    static uint64_t load_le(const uint8_t* p, size_t n) {
        uint64_t v = 0;
        for (size_t i = 0; i < n; ++i) v |= uint64_t(p[i]) << (8 * i);
        return v;
    }
    static uint64_t finalise(uint64_t x) {
        x ^= x >> 33;
        x *= 0xff51afd7ed558ccdull;
        x ^= x >> 33;
        x *= 0xc4ceb9fe1a85ec53ull;
        x ^= x >> 33;
        return x;
    }
    void mix(uint64_t word) {
        m_state = (m_state ^ finalise(word + 0x9e3779b97f4a7c15ull)) * 0x100000001b3ull;
        m_state = (m_state << 27) | (m_state >> 37);
    }

    uint64_t m_state = 0xcbf29ce484222325ull;
    uint64_t m_length = 0;
};

}  // namespace orbitrace
