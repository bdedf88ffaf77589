// The status file (firmware/runtime/status_file.hpp) in the contract's
// format, and its atomic replacement; systemd's notification environment as
// sd_watchdog_enabled(3) reads it, and a notification on a real AF_UNIX
// datagram socket bound here as NOTIFY_SOCKET.
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "firmware/runtime/service_notify.hpp"
#include "firmware/runtime/status_file.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::firmware::runtime;

namespace {

std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

std::string tmpPath(const char* tag) {
    return "/tmp/rigidlift-runtime-" + std::to_string(::getpid()) + "-" + tag;
}

}  // namespace

TEST_GROUP(StatusFile){};

TEST(StatusFile, TheContractsLinesInOrder) {
    ServiceStatus s;
    s.valid = true;
    s.mode = "flying";
    s.armed = true;
    s.airborne = true;
    STRCMP_EQUAL("vehicle 1\nrole leader\nmode flying\narmed 1\nairborne 1\ntime_ns 123456789\n",
                 formatStatusFile(1, true, s, 123456789).c_str());
    s.mode = "idle";
    s.armed = false;
    s.airborne = false;
    STRCMP_EQUAL("vehicle 2\nrole follower\nmode idle\narmed 0\nairborne 0\ntime_ns 5\n",
                 formatStatusFile(2, false, s, 5).c_str());
}

TEST(StatusFile, ReplacedWholeAndNoTemporaryLeft) {
    const std::string path = tmpPath("status");
    std::string error;
    CHECK_TEXT(writeFileAtomically(path, "first\n", error), error.c_str());
    CHECK_TEXT(writeFileAtomically(path, "second\n", error), error.c_str());
    STRCMP_EQUAL("second\n", slurp(path).c_str());
    CHECK_FALSE(std::ifstream(path + ".tmp").good());
    std::remove(path.c_str());
}

TEST(StatusFile, AMissingDirectoryIsNamed) {
    std::string error;
    CHECK_FALSE(writeFileAtomically("/nonexistent-dir/status", "x\n", error));
    CHECK_TEXT(error.find("/nonexistent-dir/status.tmp") != std::string::npos, error.c_str());
}

TEST_GROUP(ServiceNotifier){void teardown() override{::unsetenv("WATCHDOG_USEC");
::unsetenv("WATCHDOG_PID");
::unsetenv("NOTIFY_SOCKET");
}
}
;

TEST(ServiceNotifier, WatchdogTimeoutFromTheEnvironment) {
    ::unsetenv("WATCHDOG_USEC");
    CHECK_FALSE(ServiceNotifier::fromEnvironment().watchdogEnabled());
    ::setenv("WATCHDOG_USEC", "400000", 1);
    CHECK_EQUAL(400'000'000LL, ServiceNotifier::fromEnvironment().watchdogTimeout());
    // Another process's watchdog (systemd sets WATCHDOG_PID to the main PID).
    ::setenv("WATCHDOG_PID", "1", 1);
    CHECK_FALSE(ServiceNotifier::fromEnvironment().watchdogEnabled());
    ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
    CHECK(ServiceNotifier::fromEnvironment().watchdogEnabled());
}

TEST(ServiceNotifier, ReadyReachesTheNotifySocket) {
    const std::string path = tmpPath("notify");
    ::unlink(path.c_str());
    const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    CHECK(fd >= 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
    CHECK(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
    ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
    ServiceNotifier::fromEnvironment().ready("vehicle 1 (leader) running");
    char buf[256] = {};
    const ssize_t n = ::recv(fd, buf, sizeof buf - 1, MSG_DONTWAIT);
    ::close(fd);
    ::unlink(path.c_str());
    CHECK(n > 0);
    STRCMP_EQUAL("READY=1\nSTATUS=vehicle 1 (leader) running", buf);
}
