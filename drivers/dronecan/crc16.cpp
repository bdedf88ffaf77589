#include "drivers/dronecan/crc16.hpp"

namespace rigidlift::drivers::dronecan {

std::uint16_t crc16Add(std::uint16_t crc, const std::uint8_t* data, std::size_t size) noexcept {
    for (std::size_t k = 0; k < size; ++k) {
        crc = static_cast<std::uint16_t>(crc ^ (static_cast<std::uint16_t>(data[k]) << 8));
        for (int bit = 0; bit < 8; ++bit) {
            crc = (crc & 0x8000u) ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021u)
                                  : static_cast<std::uint16_t>(crc << 1);
        }
    }
    return crc;
}

std::uint16_t crc16Signature(std::uint64_t signature) noexcept {
    std::uint8_t bytes[8];
    for (int k = 0; k < 8; ++k) bytes[k] = static_cast<std::uint8_t>(signature >> (8 * k));
    return crc16Add(kCrc16Init, bytes, sizeof bytes);
}

}  // namespace rigidlift::drivers::dronecan
