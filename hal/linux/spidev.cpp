#include "hal/linux/spidev.hpp"

#include <fcntl.h>
#include <linux/spi/spidev.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace rigidlift::hal::linux_board {

int openSpidev(const std::string& path, const SpidevSettings& settings, std::string& error) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
    if (fd < 0) {
        error = path + ": " + std::strerror(errno);
        return -1;
    }
    auto fail = [&](const char* what) {
        error = path + ": " + what + ": " + std::strerror(errno);
        ::close(fd);
        return -1;
    };
    std::uint8_t mode = settings.mode;
    if (::ioctl(fd, SPI_IOC_WR_MODE, &mode) < 0) return fail("SPI_IOC_WR_MODE");
    std::uint8_t bits = settings.bits_per_word;
    if (::ioctl(fd, SPI_IOC_WR_BITS_PER_WORD, &bits) < 0) return fail("SPI_IOC_WR_BITS_PER_WORD");
    std::uint32_t speed = settings.speed_hz;
    if (::ioctl(fd, SPI_IOC_WR_MAX_SPEED_HZ, &speed) < 0) return fail("SPI_IOC_WR_MAX_SPEED_HZ");
    return fd;
}

SpidevDevice::~SpidevDevice() {
    if (fd_ >= 0) ::close(fd_);
}

bool SpidevDevice::transfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) noexcept {
    ++counters_.transfers;
    if (tx.size() != rx.size() || tx.size() > kMaxTransfer || tx.empty()) {
        ++counters_.failures;
        counters_.last_errno = EINVAL;
        return false;
    }
    spi_ioc_transfer xfer{};
    xfer.tx_buf = reinterpret_cast<std::uintptr_t>(tx.data());
    xfer.rx_buf = reinterpret_cast<std::uintptr_t>(rx.data());
    xfer.len = static_cast<std::uint32_t>(tx.size());
    xfer.speed_hz = speed_hz_;
    xfer.bits_per_word = bits_per_word_;
    xfer.cs_change = 0;
    if (::ioctl(fd_, SPI_IOC_MESSAGE(1), &xfer) < 0) {
        ++counters_.failures;
        counters_.last_errno = errno;
        return false;
    }
    return true;
}

}  // namespace rigidlift::hal::linux_board
