#include "firmware/crc32c.hpp"

#include <array>

#if defined(__x86_64__)
#include <nmmintrin.h>
#elif defined(__aarch64__)
#include <arm_acle.h>
#include <sys/auxv.h>
#ifndef HWCAP_CRC32
#define HWCAP_CRC32 (1 << 7)  // asm/hwcap.h of arm64
#endif
#endif

namespace rigidlift::firmware {

namespace {

constexpr std::uint32_t kReflectedPolynomial = 0x82F63B78u;

// Slicing-by-8 (Kounavis and Berry, "Novel Table Lookup-Based Algorithms for
// High-Performance CRC Generation", IEEE Trans. Computers 57(11), 2008).
// kTables[0][b] is the state change of eight bitwise steps on byte b (the
// bytewise table); kTables[j][b] = kTables[j-1][b] advanced by one more zero
// byte, i.e. byte b's contribution when j more bytes follow it. Eight bytes
// then cost eight independent lookups instead of eight dependent ones. Built
// at compile time (read-only memory, 8 KiB).
using Tables = std::array<std::array<std::uint32_t, 256>, 8>;

constexpr Tables makeTables() {
    Tables t{};
    for (std::uint32_t byte = 0; byte < 256; ++byte) {
        std::uint32_t crc = byte;
        for (int bit = 0; bit < 8; ++bit)
            crc = (crc & 1u) ? (crc >> 1) ^ kReflectedPolynomial : crc >> 1;
        t[0][byte] = crc;
    }
    for (std::size_t j = 1; j < t.size(); ++j) {
        for (std::uint32_t byte = 0; byte < 256; ++byte)
            t[j][byte] = (t[j - 1][byte] >> 8) ^ t[0][t[j - 1][byte] & 0xFFu];
    }
    return t;
}

constexpr Tables kTables = makeTables();

// Little-endian load, whatever the host's order (the CRC is reflected: the
// first byte is the lowest).
inline std::uint32_t load32(const std::uint8_t* p) noexcept {
    return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
           static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

#if defined(__x86_64__)
// SSE4.2's crc32 instruction computes exactly this CRC (Castagnoli, reflected;
// Intel SDM vol. 2, CRC32): on every x86-64 board we fly (Silvermont has SSE4.2).
__attribute__((target("sse4.2"))) std::uint32_t hardwareUpdate(
    std::uint32_t state, std::span<const std::uint8_t> data) noexcept {
    const std::uint8_t* p = data.data();
    std::size_t n = data.size();
    std::uint64_t s = state;
    for (; n >= 8; n -= 8, p += 8) {
        const std::uint64_t word =
            static_cast<std::uint64_t>(load32(p)) | static_cast<std::uint64_t>(load32(p + 4)) << 32;
        s = _mm_crc32_u64(s, word);
    }
    auto s32 = static_cast<std::uint32_t>(s);
    for (; n > 0; --n, ++p) s32 = _mm_crc32_u8(s32, *p);
    return s32;
}

bool detectHardware() noexcept {
#if defined(__SSE4_2__)
    return true;  // the build's -march has it (the Aero's silvermont)
#else
    return __builtin_cpu_supports("sse4.2");
#endif
}
#elif defined(__aarch64__)
// ARMv8.1-A makes the CRC32 instructions mandatory; ARMv8.0 cores (the Pi 3's
// Cortex-A53, the Jetson's A57) have them optionally: HWCAP_CRC32 says.
__attribute__((target("+crc"))) std::uint32_t hardwareUpdate(
    std::uint32_t state, std::span<const std::uint8_t> data) noexcept {
    const std::uint8_t* p = data.data();
    std::size_t n = data.size();
    for (; n >= 8; n -= 8, p += 8) {
        const std::uint64_t word =
            static_cast<std::uint64_t>(load32(p)) | static_cast<std::uint64_t>(load32(p + 4)) << 32;
        state = __crc32cd(state, word);
    }
    for (; n > 0; --n, ++p) state = __crc32cb(state, *p);
    return state;
}

bool detectHardware() noexcept {
    return (::getauxval(AT_HWCAP) & HWCAP_CRC32) != 0;
}
#endif

}  // namespace

std::uint32_t crc32cUpdateBytewise(std::uint32_t state,
                                   std::span<const std::uint8_t> data) noexcept {
    for (const std::uint8_t byte : data) state = (state >> 8) ^ kTables[0][(state ^ byte) & 0xFFu];
    return state;
}

std::uint32_t crc32cUpdatePortable(std::uint32_t state,
                                   std::span<const std::uint8_t> data) noexcept {
    const std::uint8_t* p = data.data();
    std::size_t n = data.size();
    for (; n >= 8; n -= 8, p += 8) {
        const std::uint32_t lo = load32(p) ^ state;
        const std::uint32_t hi = load32(p + 4);
        state = kTables[7][lo & 0xFFu] ^ kTables[6][(lo >> 8) & 0xFFu] ^
                kTables[5][(lo >> 16) & 0xFFu] ^ kTables[4][lo >> 24] ^ kTables[3][hi & 0xFFu] ^
                kTables[2][(hi >> 8) & 0xFFu] ^ kTables[1][(hi >> 16) & 0xFFu] ^
                kTables[0][hi >> 24];
    }
    return crc32cUpdateBytewise(state, std::span<const std::uint8_t>(p, n));
}

bool crc32cHardwareAvailable() noexcept {
#if defined(__x86_64__) || defined(__aarch64__)
    // Asked once (a function-local static: thread-safe initialisation, then
    // one load a call).
    static const bool available = detectHardware();
    return available;
#else
    return false;
#endif
}

std::uint32_t crc32cUpdateHardware(std::uint32_t state,
                                   std::span<const std::uint8_t> data) noexcept {
#if defined(__x86_64__) || defined(__aarch64__)
    if (crc32cHardwareAvailable()) return hardwareUpdate(state, data);
#endif
    return crc32cUpdatePortable(state, data);
}

std::uint32_t crc32cUpdate(std::uint32_t state, std::span<const std::uint8_t> data) noexcept {
    return crc32cUpdateHardware(state, data);
}

}  // namespace rigidlift::firmware
