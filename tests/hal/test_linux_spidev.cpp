// spidev transport (hal/linux/spidev). This machine's kernel has no spidev:
// the open error path runs on a missing node (the real error text), the
// configure path on a real device that is not a spidev (/dev/null: its ioctl
// says ENOTTY), the success path only where a /dev/spidev* exists; the
// transfer I/O on real descriptors that are not spidevs (a pipe, /dev/null),
// whose SPI_IOC_MESSAGE ioctl fails with ENOTTY: transfer() returns false and
// counts it, as it would for a spidev whose controller failed.
#include <dirent.h>
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "hal/linux/spidev.hpp"

#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::hal::linux_board;

namespace {

std::string firstSpidev() {
    DIR* dir = ::opendir("/dev");
    if (dir == nullptr) return {};
    std::string found;
    while (dirent* e = ::readdir(dir))
        if (std::strncmp(e->d_name, "spidev", 6) == 0) {
            found = std::string("/dev/") + e->d_name;
            break;
        }
    ::closedir(dir);
    return found;
}

}  // namespace

TEST_GROUP(LinuxSpidev){};

TEST(LinuxSpidev, AMissingNodeNamesThePathAndTheReason) {
    std::string error;
    CHECK_EQUAL(-1, openSpidev("/dev/spidev3.0-does-not-exist", SpidevSettings{}, error));
    STRCMP_EQUAL("/dev/spidev3.0-does-not-exist: No such file or directory", error.c_str());
}

TEST(LinuxSpidev, ADeviceThatIsNotASpidevFailsItsFirstIoctl) {
    if (rigidlift::test::skippedUnderEmulator(
            "the kernel's ENOTTY for a spidev ioctl on another file"))
        return;
    std::string error;
    CHECK_EQUAL(-1, openSpidev("/dev/null", SpidevSettings{}, error));
    STRCMP_EQUAL("/dev/null: SPI_IOC_WR_MODE: Inappropriate ioctl for device", error.c_str());
}

TEST(LinuxSpidev, ConfiguresARealSpidev) {
    const std::string path = firstSpidev();
    if (path.empty()) {
        std::printf("\nskipped: no spidev in this kernel\n");
        return;
    }
    std::string error;
    const int fd = openSpidev(path, SpidevSettings{}, error);
    CHECK_TEXT(fd >= 0, error.c_str());
    if (fd >= 0) ::close(fd);
}

TEST(LinuxSpidev, TransferFailureIsReportedAndCounted) {
    if (rigidlift::test::skippedUnderEmulator(
            "the kernel's ENOTTY for a spidev ioctl on another file"))
        return;
    int fds[2];
    CHECK_EQUAL(0, ::pipe(fds));
    ::close(fds[1]);
    SpidevDevice pipe_dev(fds[0], 10'000'000);
    const std::uint8_t tx[2] = {0x80, 0x00};
    std::uint8_t rx[2] = {0, 0};
    CHECK_FALSE(pipe_dev.transfer(tx, rx));
    LONGS_EQUAL(1, static_cast<long>(pipe_dev.counters().failures));
    LONGS_EQUAL(ENOTTY, pipe_dev.counters().last_errno);

    SpidevDevice null_dev(::open("/dev/null", O_RDWR | O_CLOEXEC), 10'000'000);
    CHECK(null_dev.fd() >= 0);
    CHECK_FALSE(null_dev.transfer(tx, rx));
    CHECK_FALSE(null_dev.transfer(tx, rx));
    LONGS_EQUAL(2, static_cast<long>(null_dev.counters().failures));
    LONGS_EQUAL(ENOTTY, null_dev.counters().last_errno);
}

TEST(LinuxSpidev, RefusesMismatchedOrOversizeTransfers) {
    SpidevDevice dev(::open("/dev/null", O_RDWR | O_CLOEXEC), 10'000'000);
    std::uint8_t tx[200] = {};
    std::uint8_t rx[200] = {};
    CHECK_FALSE(dev.transfer(std::span<const std::uint8_t>(tx, 3), std::span<std::uint8_t>(rx, 2)));
    CHECK_FALSE(
        dev.transfer(std::span<const std::uint8_t>(tx, 129), std::span<std::uint8_t>(rx, 129)));
    LONGS_EQUAL(2, static_cast<long>(dev.counters().failures));
    LONGS_EQUAL(EINVAL, dev.counters().last_errno);
}
