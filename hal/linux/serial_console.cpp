#include "hal/linux/serial_console.hpp"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace rigidlift::hal::linux_board {

namespace {

struct BaudRate {
    int baud;
    speed_t speed;
};

// The standard rates a USB-serial adapter and the terminal programs offer.
constexpr BaudRate kBaudRates[] = {
    {9600, B9600},     {19200, B19200},   {38400, B38400},   {57600, B57600},   {115200, B115200},
    {230400, B230400}, {460800, B460800}, {500000, B500000}, {576000, B576000}, {921600, B921600},
};

std::string supportedRates() {
    std::string list;
    for (const BaudRate& rate : kBaudRates) {
        if (!list.empty()) list += ", ";
        list += std::to_string(rate.baud);
    }
    return list;
}

// "what: strerror(errno)", closing `fd` when it is open. errno is read first:
// close() may change it.
int fail(const std::string& name, int fd, const char* what, std::string& error) {
    const int code = errno;
    error = name + ": " + what + ": " + std::strerror(code);
    if (fd >= 0) ::close(fd);
    return -1;
}

// Raw mode: cfmakeraw (no ICANON, ECHO, ISIG, IEXTEN; no ICRNL, IXON, OPOST;
// CS8 without parity), then everything cfmakeraw leaves alone: one stop bit,
// the modem lines ignored (CLOCAL: no carrier needed, no hangup on it), the
// receiver on, and no flow control in either direction.
void makeRaw(termios& tio) {
    ::cfmakeraw(&tio);
    tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS | PARENB | CSIZE);
    tio.c_cflag |= CS8 | CLOCAL | CREAD;
    tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
    tio.c_cc[VMIN] = 1;  // irrelevant with O_NONBLOCK, but the conventional value
    tio.c_cc[VTIME] = 0;
}

}  // namespace

int openSerialConsole(const std::string& device, int baud, std::string& error) {
    const BaudRate* rate = nullptr;
    for (const BaudRate& candidate : kBaudRates)
        if (candidate.baud == baud) rate = &candidate;
    if (rate == nullptr) {
        error = device + ": unsupported baud rate " + std::to_string(baud) +
                " (supported: " + supportedRates() + ")";
        return -1;
    }
    const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return fail(device, -1, "open", error);
    termios tio{};
    if (::tcgetattr(fd, &tio) < 0) return fail(device, fd, "tcgetattr", error);
    makeRaw(tio);
    if (::cfsetispeed(&tio, rate->speed) < 0 || ::cfsetospeed(&tio, rate->speed) < 0)
        return fail(device, fd, "cfsetspeed", error);
    if (::tcsetattr(fd, TCSANOW, &tio) < 0) return fail(device, fd, "tcsetattr", error);
    // tcsetattr succeeds when any one setting took: read the speed back.
    termios now{};
    if (::tcgetattr(fd, &now) < 0) return fail(device, fd, "tcgetattr", error);
    if (::cfgetospeed(&now) != rate->speed || ::cfgetispeed(&now) != rate->speed) {
        error = device + ": the device refused " + std::to_string(baud) + " baud";
        ::close(fd);
        return -1;
    }
    (void)::tcflush(fd, TCIFLUSH);  // line noise from before the open is no command
    return fd;
}

int openConsolePty(std::string& slave_path, std::string& error) {
    const std::string name = "/dev/ptmx";  // what posix_openpt opens
    const int fd = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return fail(name, -1, "posix_openpt", error);
    if (::grantpt(fd) < 0) return fail(name, fd, "grantpt", error);
    if (::unlockpt(fd) < 0) return fail(name, fd, "unlockpt", error);
    char path[128];
    if (const int code = ::ptsname_r(fd, path, sizeof path); code != 0) {
        errno = code;
        return fail(name, fd, "ptsname_r", error);
    }
    // On Linux the terminal ioctls on a master act on its slave: the slave is
    // raw before any client opens it, so a client that does not set its own
    // mode (cat, a script) cannot get our output echoed back as input.
    termios tio{};
    if (::tcgetattr(fd, &tio) < 0) return fail(path, fd, "tcgetattr", error);
    makeRaw(tio);
    if (::tcsetattr(fd, TCSANOW, &tio) < 0) return fail(path, fd, "tcsetattr", error);
    slave_path = path;
    return fd;
}

}  // namespace rigidlift::hal::linux_board
