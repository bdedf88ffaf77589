// The DroneCAN messages of the ESC traffic, bit-exact per the DSDL
// serialization rules (protocols.md A3, A4): little-endian values, bit stream
// filled MSB first, a field's last partial byte contributing its low bits.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace rigidlift::drivers::dronecan {

inline constexpr int kRawCommandId = 1030;    // uavcan.equipment.esc.RawCommand
inline constexpr int kEscStatusId = 1034;     // uavcan.equipment.esc.Status
inline constexpr int kNodeStatusId = 341;     // uavcan.protocol.NodeStatus
inline constexpr int kArmingStatusId = 1100;  // uavcan.equipment.safety.ArmingStatus
inline constexpr std::uint64_t kRawCommandSignature = 0x217F5C87D7EC951DULL;
inline constexpr std::uint64_t kEscStatusSignature = 0xA9AF28AEA2FBB254ULL;
inline constexpr std::uint64_t kNodeStatusSignature = 0x0F0868D0C1A7C6F1ULL;
inline constexpr std::uint64_t kArmingStatusSignature = 0x8700F375556A8003ULL;

// Bit-stream primitives: a field of `bits` (1..64) at `bit_offset`.
void putBits(std::uint8_t* buffer, std::size_t bit_offset, int bits, std::uint64_t value) noexcept;
std::uint64_t getBits(const std::uint8_t* buffer, std::size_t bit_offset, int bits) noexcept;
std::int64_t getSignedBits(const std::uint8_t* buffer, std::size_t bit_offset, int bits) noexcept;

// IEEE 754 binary16, round to nearest, ties to even (so an exact tie may
// differ by 1 ULP from libcanard, which rounds ties away from zero); overflow
// gives +-inf, NaN gives 0x7E00 (a quiet NaN).
std::uint16_t floatToHalf(float value) noexcept;
float halfToFloat(std::uint16_t half) noexcept;

// RawCommand: int14[<=20] cmd, tail array optimised (no length prefix).
inline constexpr int kRawCommandMaxChannels = 20;
inline constexpr int kRawCommandMin = -8192;
inline constexpr int kRawCommandMax = 8191;
struct RawCommand {
    int count = 0;
    std::array<std::int16_t, kRawCommandMaxChannels> cmd{};
};
// Values clamped to [-8192, 8191] first; count clamped to 0..20. Returns the
// payload size, ceil(14 * count / 8) bytes; `out` holds at least 35.
std::size_t encodeRawCommand(const int* values, int count, std::uint8_t* out) noexcept;
// count = floor(8 * size / 14); false when size is not exactly the bytes
// that count needs (padded payloads are rejected, as dsdlc decoders do) or
// count > 20.
bool decodeRawCommand(const std::uint8_t* payload, std::size_t size, RawCommand& out) noexcept;

// NodeStatus: uint32 uptime_sec, uint2 health, uint3 mode, uint3 sub_mode,
// uint16 vendor_specific_status_code; 7 bytes.
inline constexpr std::size_t kNodeStatusSize = 7;
enum class NodeHealth : std::uint8_t { kOk = 0, kWarning = 1, kError = 2, kCritical = 3 };
enum class NodeMode : std::uint8_t {
    kOperational = 0,
    kInitialization = 1,
    kMaintenance = 2,
    kSoftwareUpdate = 3,
    kOffline = 7
};
struct NodeStatus {
    std::uint32_t uptime_sec = 0;
    std::uint8_t health = 0;
    std::uint8_t mode = 0;
    std::uint8_t sub_mode = 0;
    std::uint16_t vendor_specific_status_code = 0;
};
std::size_t encodeNodeStatus(const NodeStatus& message, std::uint8_t* out) noexcept;
bool decodeNodeStatus(const std::uint8_t* payload, std::size_t size, NodeStatus& out) noexcept;

// ArmingStatus: uint8 status (0 disarmed, 255 fully armed); 1 byte.
inline constexpr std::uint8_t kArmingDisarmed = 0;
inline constexpr std::uint8_t kArmingFullyArmed = 255;
std::size_t encodeArmingStatus(std::uint8_t status, std::uint8_t* out) noexcept;
bool decodeArmingStatus(const std::uint8_t* payload, std::size_t size,
                        std::uint8_t& status) noexcept;

// esc.Status: uint32 error_count, float16 voltage (V), current (A),
// temperature (K), int18 rpm, uint7 power_rating_pct, uint5 esc_index;
// 110 bits, 14 bytes (three frames).
inline constexpr std::size_t kEscStatusSize = 14;
struct EscStatus {
    std::uint32_t error_count = 0;
    float voltage = 0.0f;
    float current = 0.0f;
    float temperature = 0.0f;
    std::int32_t rpm = 0;               // clamped to int18 on encode
    std::uint8_t power_rating_pct = 0;  // 0..127
    std::uint8_t esc_index = 0;         // 0..31
};
std::size_t encodeEscStatus(const EscStatus& message, std::uint8_t* out) noexcept;
bool decodeEscStatus(const std::uint8_t* payload, std::size_t size, EscStatus& out) noexcept;

}  // namespace rigidlift::drivers::dronecan
