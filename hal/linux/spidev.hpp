// SPI through the kernel's spidev (/dev/spidevB.C, Documentation/spi/spidev):
// split in two, so the transfer I/O is testable on a machine without spidev.
//   * openSpidev(): open and configure (mode, bits per word, speed); the only
//     part that needs a real spidev node.
//   * SpidevDevice: hal::SpiDevice over an open descriptor, one
//     ioctl(SPI_IOC_MESSAGE(1)) per transfer (chip select held for the whole
//     transfer, released after it: cs_change = 0).
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "hal/spi_device.hpp"

namespace rigidlift::hal::linux_board {

struct SpidevSettings {
    // SPI mode 3 (CPOL = CPHA = 1), as PX4 runs the BMI160 (protocols.md B2).
    std::uint8_t mode = 3;
    std::uint8_t bits_per_word = 8;
    // 10 MHz, the BMI160's maximum as PX4 and Betaflight use it.
    std::uint32_t speed_hz = 10'000'000;
};

// Opens `path` read-write and applies `settings`. Returns the descriptor, or
// -1 with `error` naming the path (and the request that failed) and the
// system's reason, e.g. "/dev/spidev3.0: No such file or directory".
int openSpidev(const std::string& path, const SpidevSettings& settings, std::string& error);

class SpidevDevice final : public SpiDevice {
  public:
    struct Counters {
        std::uint64_t transfers = 0;
        std::uint64_t failures = 0;  // ioctl errors and refused sizes
        int last_errno = 0;
    };

    // Takes ownership of `fd` (closed by the destructor).
    SpidevDevice(int fd, std::uint32_t speed_hz, std::uint8_t bits_per_word = 8) noexcept
        : fd_(fd), speed_hz_(speed_hz), bits_per_word_(bits_per_word) {}
    SpidevDevice(const SpidevDevice&) = delete;
    SpidevDevice& operator=(const SpidevDevice&) = delete;
    ~SpidevDevice() override;

    bool transfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) noexcept override;
    const Counters& counters() const noexcept { return counters_; }
    int fd() const noexcept { return fd_; }

  private:
    int fd_;
    std::uint32_t speed_hz_;
    std::uint8_t bits_per_word_;
    Counters counters_;
};

}  // namespace rigidlift::hal::linux_board
