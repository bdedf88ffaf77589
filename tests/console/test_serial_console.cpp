// hal/linux's console descriptors. A pty slave is a real terminal, so
// openSerialConsole's termios settings can be read back on it.
#include "hal/linux/serial_console.hpp"

#include <fcntl.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "console/pty_client.hpp"
#include "firmware/console/console_server.hpp"

#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::hal::linux_board;
using namespace console_test;

namespace {

// A pty pair made by the test: the master stands for the wire's far end.
struct PtyPair {
    int master = -1;
    std::string slave;
    PtyPair() {
        master = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
        if (master < 0 || ::grantpt(master) < 0 || ::unlockpt(master) < 0) return;
        char name[128];
        if (::ptsname_r(master, name, sizeof name) == 0) slave = name;
    }
    ~PtyPair() {
        if (master >= 0) ::close(master);
    }
};

void checkRaw(int fd) {
    termios tio{};
    CHECK_EQUAL(0, ::tcgetattr(fd, &tio));
    CHECK_EQUAL(0u, tio.c_lflag & (ICANON | ECHO | ECHONL | ISIG | IEXTEN));
    CHECK_EQUAL(0u, tio.c_iflag & (ICRNL | INLCR | IGNCR | IXON | IXOFF | IXANY | ISTRIP));
    CHECK_EQUAL(0u, tio.c_oflag & OPOST);
    CHECK_EQUAL(static_cast<tcflag_t>(CS8), tio.c_cflag & CSIZE);
    CHECK_EQUAL(0u, tio.c_cflag & (PARENB | CSTOPB | CRTSCTS));
    CHECK_EQUAL(static_cast<tcflag_t>(CLOCAL | CREAD), tio.c_cflag & (CLOCAL | CREAD));
}

void checkNonBlockingCloexec(int fd) {
    CHECK(::fcntl(fd, F_GETFL) & O_NONBLOCK);
    CHECK(::fcntl(fd, F_GETFD) & FD_CLOEXEC);
}

}  // namespace

TEST_GROUP(SerialConsole){};

TEST(SerialConsole, APtySlaveOpensRawAtTheBaud) {
    PtyPair pty;
    CHECK(!pty.slave.empty());
    std::string error;
    const int fd = openSerialConsole(pty.slave, 115200, error);
    CHECK_TEXT(fd >= 0, error.c_str());
    checkRaw(fd);
    checkNonBlockingCloexec(fd);
    termios tio{};
    ::tcgetattr(fd, &tio);
    CHECK_EQUAL(static_cast<speed_t>(B115200), ::cfgetospeed(&tio));
    CHECK_EQUAL(static_cast<speed_t>(B115200), ::cfgetispeed(&tio));
    ::close(fd);
}

TEST(SerialConsole, EveryStandardBaudReadsBack) {
    if (rigidlift::test::skippedUnderEmulator("the serial speeds above 460800")) return;
    const struct {
        int baud;
        speed_t speed;
    } rates[] = {{9600, B9600},     {19200, B19200},   {38400, B38400},   {57600, B57600},
                 {115200, B115200}, {230400, B230400}, {460800, B460800}, {500000, B500000},
                 {576000, B576000}, {921600, B921600}};
    PtyPair pty;
    for (const auto& rate : rates) {
        std::string error;
        const int fd = openSerialConsole(pty.slave, rate.baud, error);
        CHECK_TEXT(fd >= 0, error.c_str());
        termios tio{};
        ::tcgetattr(fd, &tio);
        CHECK_EQUAL(rate.speed, ::cfgetospeed(&tio));
        ::close(fd);
    }
}

TEST(SerialConsole, AnUnknownBaudIsAnErrorNamingIt) {
    PtyPair pty;
    std::string error;
    CHECK_EQUAL(-1, openSerialConsole(pty.slave, 12345, error));
    STRCMP_CONTAINS("12345", error.c_str());
    STRCMP_CONTAINS(pty.slave.c_str(), error.c_str());
    STRCMP_CONTAINS("115200", error.c_str());  // the supported ones are listed
}

TEST(SerialConsole, AMissingDeviceIsAnErrorNamingIt) {
    std::string error;
    CHECK_EQUAL(-1, openSerialConsole("/dev/rigidlift-no-such-tty", 115200, error));
    STRCMP_CONTAINS("/dev/rigidlift-no-such-tty", error.c_str());
    STRCMP_CONTAINS(std::strerror(ENOENT), error.c_str());
}

TEST(SerialConsole, NotATerminalIsAnError) {
    std::string error;
    CHECK_EQUAL(-1, openSerialConsole("/dev/null", 115200, error));
    STRCMP_CONTAINS("/dev/null", error.c_str());
    STRCMP_CONTAINS(std::strerror(ENOTTY), error.c_str());
}

TEST(SerialConsole, TheConsolePtysSlaveIsRawBeforeAnyClient) {
    std::string slave, error;
    const int master = openConsolePty(slave, error);
    CHECK_TEXT(master >= 0, error.c_str());
    checkNonBlockingCloexec(master);
    STRCMP_CONTAINS("/dev/pts/", slave.c_str());
    const int fd = ::open(slave.c_str(), O_RDWR | O_NOCTTY);
    CHECK(fd >= 0);
    checkRaw(fd);
    ::close(fd);
    // Still raw for the next client: the master keeps the pair's settings.
    const int again = ::open(slave.c_str(), O_RDWR | O_NOCTTY);
    CHECK(again >= 0);
    checkRaw(again);
    ::close(again);
    ::close(master);
}

TEST(SerialConsole, TheServerRunsOnASerialDescriptor) {
    // The board's case: the server on the device (here a pty slave), the
    // user's terminal at the far end of the wire (here the master).
    PtyPair pty;
    std::string error;
    const int fd = openSerialConsole(pty.slave, 115200, error);
    CHECK_TEXT(fd >= 0, error.c_str());
    RecordingHandler handler;
    rigidlift::firmware::console::ConsoleServer server(fd, handler);
    server.start();
    Terminal wire(pty.master);
    pty.master = -1;  // the Terminal closes it
    CHECK(wire.readUntil("rigidlift> ") != std::string::npos);
    CHECK(wire.send("ping\r"));
    CHECK(wire.readUntil("ping\r\ngot: ping\r\nrigidlift> ") != std::string::npos);
    server.stop();
}
