#include "drivers/dronecan/messages.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace rigidlift::drivers::dronecan {

namespace {

void putBit(std::uint8_t* buffer, std::size_t bit, bool one) noexcept {
    const std::uint8_t mask = static_cast<std::uint8_t>(0x80u >> (bit % 8));
    if (one)
        buffer[bit / 8] = static_cast<std::uint8_t>(buffer[bit / 8] | mask);
    else
        buffer[bit / 8] = static_cast<std::uint8_t>(buffer[bit / 8] & ~mask);
}

bool getBit(const std::uint8_t* buffer, std::size_t bit) noexcept {
    return (buffer[bit / 8] & (0x80u >> (bit % 8))) != 0;
}

}  // namespace

// Byte by byte of the little-endian value: a full byte goes MSB first, the
// last partial byte contributes its low (bits mod 8) bits, MSB first.
void putBits(std::uint8_t* buffer, std::size_t bit_offset, int bits, std::uint64_t value) noexcept {
    std::size_t pos = bit_offset;
    for (int byte = 0; byte * 8 < bits; ++byte) {
        const int width = std::min(8, bits - byte * 8);
        const unsigned part = static_cast<unsigned>(value >> (8 * byte)) & ((1u << width) - 1u);
        for (int b = width - 1; b >= 0; --b) putBit(buffer, pos++, ((part >> b) & 1u) != 0);
    }
}

std::uint64_t getBits(const std::uint8_t* buffer, std::size_t bit_offset, int bits) noexcept {
    std::uint64_t value = 0;
    std::size_t pos = bit_offset;
    for (int byte = 0; byte * 8 < bits; ++byte) {
        const int width = std::min(8, bits - byte * 8);
        unsigned part = 0;
        for (int b = 0; b < width; ++b) part = (part << 1) | (getBit(buffer, pos++) ? 1u : 0u);
        value |= static_cast<std::uint64_t>(part) << (8 * byte);
    }
    return value;
}

std::int64_t getSignedBits(const std::uint8_t* buffer, std::size_t bit_offset, int bits) noexcept {
    const std::uint64_t raw = getBits(buffer, bit_offset, bits);
    if (bits < 64 && (raw >> (bits - 1)) & 1u)
        return static_cast<std::int64_t>(raw | (~std::uint64_t{0} << bits));
    return static_cast<std::int64_t>(raw);
}

std::uint16_t floatToHalf(float value) noexcept {
    std::uint32_t f;
    std::memcpy(&f, &value, sizeof f);
    const std::uint16_t sign = static_cast<std::uint16_t>((f >> 16) & 0x8000u);
    const std::uint32_t exponent = (f >> 23) & 0xFFu;
    std::uint32_t mantissa = f & 0x7FFFFFu;
    if (exponent == 0xFF) return static_cast<std::uint16_t>(sign | (mantissa ? 0x7E00u : 0x7C00u));
    const int e = static_cast<int>(exponent) - 127 + 15;  // half's biased exponent
    if (e >= 31) return static_cast<std::uint16_t>(sign | 0x7C00u);
    std::uint32_t half_bits;  // exponent and mantissa before rounding, with `shift` bits to drop
    int shift;
    if (e <= 0) {  // subnormal half (or zero)
        if (e < -10) return sign;
        mantissa |= 0x800000u;  // the implicit 1
        shift = 14 - e;         // 13 + (1 - e)
        half_bits = 0;
    } else {
        shift = 13;
        half_bits = static_cast<std::uint32_t>(e) << 10;
    }
    const std::uint32_t kept = mantissa >> shift;
    const std::uint32_t rest = mantissa & ((1u << shift) - 1u);
    const std::uint32_t halfway = 1u << (shift - 1);
    std::uint32_t result = half_bits + kept;
    if (rest > halfway || (rest == halfway && (kept & 1u)))
        ++result;  // may carry into the exponent
    return static_cast<std::uint16_t>(sign | result);
}

float halfToFloat(std::uint16_t half) noexcept {
    const float sign = (half & 0x8000u) ? -1.0f : 1.0f;
    const int exponent = (half >> 10) & 0x1F;
    const int mantissa = half & 0x3FF;
    if (exponent == 0) return sign * std::ldexp(static_cast<float>(mantissa), -24);
    if (exponent == 31) return mantissa ? NAN : sign * INFINITY;
    return sign * std::ldexp(static_cast<float>(mantissa + 1024), exponent - 25);
}

std::size_t encodeRawCommand(const int* values, int count, std::uint8_t* out) noexcept {
    count = std::clamp(count, 0, kRawCommandMaxChannels);
    const std::size_t size = (static_cast<std::size_t>(count) * 14 + 7) / 8;
    std::fill(out, out + size, std::uint8_t{0});
    for (int k = 0; k < count; ++k) {
        const int v = std::clamp(values[k], kRawCommandMin, kRawCommandMax);
        putBits(out, static_cast<std::size_t>(k) * 14, 14, static_cast<std::uint64_t>(v) & 0x3FFFu);
    }
    return size;
}

bool decodeRawCommand(const std::uint8_t* payload, std::size_t size, RawCommand& out) noexcept {
    const std::size_t count = size * 8 / 14;
    if (count > kRawCommandMaxChannels) return false;
    if ((count * 14 + 7) / 8 != size) return false;
    out.count = static_cast<int>(count);
    for (std::size_t k = 0; k < count; ++k)
        out.cmd[k] = static_cast<std::int16_t>(getSignedBits(payload, k * 14, 14));
    return true;
}

std::size_t encodeNodeStatus(const NodeStatus& m, std::uint8_t* out) noexcept {
    std::fill(out, out + kNodeStatusSize, std::uint8_t{0});
    putBits(out, 0, 32, m.uptime_sec);
    putBits(out, 32, 2, m.health & 0x3u);
    putBits(out, 34, 3, m.mode & 0x7u);
    putBits(out, 37, 3, m.sub_mode & 0x7u);
    putBits(out, 40, 16, m.vendor_specific_status_code);
    return kNodeStatusSize;
}

bool decodeNodeStatus(const std::uint8_t* payload, std::size_t size, NodeStatus& out) noexcept {
    if (size != kNodeStatusSize) return false;
    out.uptime_sec = static_cast<std::uint32_t>(getBits(payload, 0, 32));
    out.health = static_cast<std::uint8_t>(getBits(payload, 32, 2));
    out.mode = static_cast<std::uint8_t>(getBits(payload, 34, 3));
    out.sub_mode = static_cast<std::uint8_t>(getBits(payload, 37, 3));
    out.vendor_specific_status_code = static_cast<std::uint16_t>(getBits(payload, 40, 16));
    return true;
}

std::size_t encodeArmingStatus(std::uint8_t status, std::uint8_t* out) noexcept {
    out[0] = status;
    return 1;
}

bool decodeArmingStatus(const std::uint8_t* payload, std::size_t size,
                        std::uint8_t& status) noexcept {
    if (size != 1) return false;
    status = payload[0];
    return true;
}

std::size_t encodeEscStatus(const EscStatus& m, std::uint8_t* out) noexcept {
    std::fill(out, out + kEscStatusSize, std::uint8_t{0});
    putBits(out, 0, 32, m.error_count);
    putBits(out, 32, 16, floatToHalf(m.voltage));
    putBits(out, 48, 16, floatToHalf(m.current));
    putBits(out, 64, 16, floatToHalf(m.temperature));
    const std::int32_t rpm = std::clamp<std::int32_t>(m.rpm, -131072, 131071);
    putBits(out, 80, 18, static_cast<std::uint64_t>(rpm) & 0x3FFFFu);
    putBits(out, 98, 7, std::min<unsigned>(m.power_rating_pct, 127u));
    putBits(out, 105, 5, m.esc_index & 0x1Fu);
    return kEscStatusSize;
}

bool decodeEscStatus(const std::uint8_t* payload, std::size_t size, EscStatus& out) noexcept {
    if (size != kEscStatusSize) return false;
    out.error_count = static_cast<std::uint32_t>(getBits(payload, 0, 32));
    out.voltage = halfToFloat(static_cast<std::uint16_t>(getBits(payload, 32, 16)));
    out.current = halfToFloat(static_cast<std::uint16_t>(getBits(payload, 48, 16)));
    out.temperature = halfToFloat(static_cast<std::uint16_t>(getBits(payload, 64, 16)));
    out.rpm = static_cast<std::int32_t>(getSignedBits(payload, 80, 18));
    out.power_rating_pct = static_cast<std::uint8_t>(getBits(payload, 98, 7));
    out.esc_index = static_cast<std::uint8_t>(getBits(payload, 105, 5));
    return true;
}

}  // namespace rigidlift::drivers::dronecan
