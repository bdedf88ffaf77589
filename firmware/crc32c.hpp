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
std::uint32_t crc32cUpdate(std::uint32_t state, std::span<const std::uint8_t> data) noexcept;

// The finished CRC-32C of `data` (init, feed, final XOR).
inline std::uint32_t crc32c(std::span<const std::uint8_t> data) noexcept {
    return crc32cUpdate(kCrc32cInit, data) ^ kCrc32cFinalXor;
}

}  // namespace rigidlift::firmware
