// One chip on an SPI bus, as a driver sees it (spidev on the board, a
// register-level device model in SIL). Each transfer asserts the chip select,
// clocks tx out while clocking rx in (full duplex, equal lengths) and releases
// the chip select: a burst read is one transfer, so auto-increment runs
// inside it and the select's rising edge ends it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace rigidlift::hal {

class SpiDevice {
  public:
    // The longest transfer any driver issues (the BMI160's FIFO burst of a few
    // frames); backends size their buffers from it.
    static constexpr std::size_t kMaxTransfer = 128;

    virtual ~SpiDevice() = default;
    // tx.size() == rx.size() <= kMaxTransfer. False on a bus error (an
    // ioctl that failed, a device that did not answer): rx is then undefined.
    // Never blocks beyond the transfer's own clocking time.
    virtual bool transfer(std::span<const std::uint8_t> tx,
                          std::span<std::uint8_t> rx) noexcept = 0;
};

}  // namespace rigidlift::hal
