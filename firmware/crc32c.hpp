// CRC-32C (Castagnoli): polynomial 0x1EDC6F41 (reflected 0x82F63B78), init
// 0xFFFFFFFF, input and output reflected, final XOR 0xFFFFFFFF. Check value
// ("123456789") 0xE3069283. Chosen over CRC-32 (IEEE) for its larger Hamming
// distance at datagram sizes (Castagnoli 1993; the reason iSCSI, RFC 3720
// B.4, and SCTP use it). It protects against transmission errors only: it is
// no defence against a forger (the authentication tag of PROTOCOL.md is).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace rigidlift::firmware {

inline constexpr std::uint32_t kCrc32cInit = 0xFFFFFFFFu;
inline constexpr std::uint32_t kCrc32cFinalXor = 0xFFFFFFFFu;

// Feeds `data` into a running, not yet finalised CRC state (start from
// kCrc32cInit) and returns the new state; lets a message be fed in pieces.
// The CPU's CRC-32C instruction when it has one (x86-64 SSE4.2, asked once
// at run time unless the build's -march has it; aarch64 HWCAP_CRC32), else
// crc32cUpdatePortable.
std::uint32_t crc32cUpdate(std::uint32_t state, std::span<const std::uint8_t> data) noexcept;

// The paths crc32cUpdate chooses from, each tested against the check values
// (tests/firmware/test_link_protocol.cpp): slicing-by-8 tables (any CPU), the
// bytewise table (the reference the others are compared with), and the
// instruction (falls back to the portable path on a CPU without it).
std::uint32_t crc32cUpdatePortable(std::uint32_t state,
                                   std::span<const std::uint8_t> data) noexcept;
std::uint32_t crc32cUpdateBytewise(std::uint32_t state,
                                   std::span<const std::uint8_t> data) noexcept;
std::uint32_t crc32cUpdateHardware(std::uint32_t state,
                                   std::span<const std::uint8_t> data) noexcept;
bool crc32cHardwareAvailable() noexcept;

// The finished CRC-32C of `data` (init, feed, final XOR).
inline std::uint32_t crc32c(std::span<const std::uint8_t> data) noexcept {
    return crc32cUpdate(kCrc32cInit, data) ^ kCrc32cFinalXor;
}

}  // namespace rigidlift::firmware
