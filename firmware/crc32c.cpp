#include "firmware/crc32c.hpp"

#include <array>

namespace rigidlift::firmware {

namespace {

// One table entry per byte value: the state change of eight bitwise steps.
// Built at compile time so it lives in read-only memory and the 1 kHz path
// does one lookup per byte instead of eight shift-and-test steps.
constexpr std::array<std::uint32_t, 256> makeTable() {
    std::array<std::uint32_t, 256> table{};
    for (std::uint32_t byte = 0; byte < 256; ++byte) {
        std::uint32_t crc = byte;
        for (int bit = 0; bit < 8; ++bit) crc = (crc & 1u) ? (crc >> 1) ^ 0x82F63B78u : crc >> 1;
        table[byte] = crc;
    }
    return table;
}

constexpr std::array<std::uint32_t, 256> kTable = makeTable();

}  // namespace

std::uint32_t crc32cUpdate(std::uint32_t state, std::span<const std::uint8_t> data) noexcept {
    for (const std::uint8_t byte : data) state = (state >> 8) ^ kTable[(state ^ byte) & 0xFFu];
    return state;
}

}  // namespace rigidlift::firmware
