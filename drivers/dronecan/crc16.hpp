// DroneCAN (UAVCAN v0) transfer CRC: CRC-16-CCITT-FALSE (poly 0x1021, init
// 0xFFFF, not reflected, no final XOR), seeded with the data type signature for
// multi-frame transfers. Source: DroneCAN specification 4.1 (CAN bus transport
// layer); see ../shared/reference/protocols.md section A2.
#pragma once

#include <cstddef>
#include <cstdint>

namespace rigidlift::drivers::dronecan {

inline constexpr std::uint16_t kCrc16Init = 0xFFFF;

// Feeds `size` bytes into the running CRC `crc` and returns the new value.
std::uint16_t crc16Add(std::uint16_t crc, const std::uint8_t* data, std::size_t size) noexcept;

// The CRC state after feeding the 64-bit data type signature, LSB first: the
// seed a multi-frame transfer's payload CRC starts from.
std::uint16_t crc16Signature(std::uint64_t signature) noexcept;

}  // namespace rigidlift::drivers::dronecan
