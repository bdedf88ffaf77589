// rigidlift-fw as systemd runs it (rigidlift.service, Type=notify,
// WatchdogSec), on a real process: the notifications reach a real AF_UNIX
// datagram socket that the test binds and names in NOTIFY_SOCKET, as systemd
// does (systemd is not PID 1 here, so the test stands in for its socket
// only). The watchdog pings stop when the real-time thread stalls: stalled
// for real on the allocation-trap build's test-only hook
// (tests/noheap/rt_stall_hook.cpp: SIGUSR1 to the "rl-rt" thread sleeps that
// thread alone; SIGUSR2 releases it). And --status-file.
#include <dirent.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "live_team.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;

namespace {

const char* kBoard = "board/qdrone-pair-tuned.toml";

struct Message {
    long long at_ns;
    std::string text;
};

// The service manager's end of NOTIFY_SOCKET.
class NotifySocket {
  public:
    explicit NotifySocket(const std::string& path) : path_(path) {
        ::unlink(path.c_str());
        fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
        sockaddr_un a{};
        a.sun_family = AF_UNIX;
        std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
        ok_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    }
    ~NotifySocket() {
        if (fd_ >= 0) ::close(fd_);
        ::unlink(path_.c_str());
    }
    bool ok() const { return ok_; }
    // Every datagram until `until_ns` (monotonic), stamped on receipt.
    std::vector<Message> collect(long long until_ns) {
        std::vector<Message> out;
        for (;;) {
            const long long left = until_ns - test::monotonicNs();
            if (left <= 0) return out;
            pollfd p{fd_, POLLIN, 0};
            if (::poll(&p, 1, static_cast<int>(left / 1'000'000) + 1) <= 0) continue;
            char buf[512];
            const ssize_t n = ::recv(fd_, buf, sizeof buf, MSG_DONTWAIT);
            if (n > 0)
                out.push_back({test::monotonicNs(), std::string(buf, static_cast<std::size_t>(n))});
        }
    }
    // Datagrams until one contains `needle` or `seconds` pass.
    std::vector<Message> until(const std::string& needle, double seconds) {
        std::vector<Message> out;
        const long long end = test::monotonicNs() + static_cast<long long>(seconds * 1e9);
        while (test::monotonicNs() < end) {
            for (const Message& m : collect(test::monotonicNs() + 20'000'000)) {
                out.push_back(m);
                if (m.text.find(needle) != std::string::npos) return out;
            }
        }
        return out;
    }

  private:
    std::string path_;
    int fd_ = -1;
    bool ok_ = false;
};

int count(const std::vector<Message>& ms, const std::string& text) {
    int n = 0;
    for (const Message& m : ms) n += m.text == text ? 1 : 0;
    return n;
}

// The thread of `pid` named `name` (/proc/PID/task/TID/comm), or 0.
pid_t threadNamed(pid_t pid, const std::string& name) {
    const std::string dir = "/proc/" + std::to_string(pid) + "/task";
    DIR* d = ::opendir(dir.c_str());
    if (d == nullptr) return 0;
    pid_t found = 0;
    while (dirent* e = ::readdir(d)) {
        if (e->d_name[0] == '.') continue;
        std::string comm = test::slurp(dir + "/" + e->d_name + "/comm");
        if (!comm.empty() && comm.back() == '\n') comm.pop_back();
        if (comm == name) found = static_cast<pid_t>(std::atoi(e->d_name));
    }
    ::closedir(d);
    return found;
}

std::vector<std::string> leaderAlone(int world_port, const std::string& log) {
    // No world server: the leader boots, runs its 1 kHz loop and stays disarmed.
    return {test::binary("rigidlift-fw-alloctrap"),
            "--board",
            test::source(kBoard),
            "--vehicle",
            "1",
            "--hal",
            "host",
            "--world",
            "127.0.0.1:" + std::to_string(world_port),
            "--key-file",
            test::sharedKeyFile(),
            "--log",
            log};
}

}  // namespace

TEST_GROUP(Service){};

// READY=1 once the real-time thread runs, WATCHDOG=1 every WATCHDOG_USEC / 2,
// none while the real-time thread is stalled, again once it runs.
TEST(Service, WatchdogPingsStopWhileTheRealtimeThreadStalls) {
    const std::string dir = "/tmp/rigidlift-live-" + std::to_string(::getpid()) + "-notify";
    std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
    NotifySocket sock(dir + "/notify.sock");
    CHECK(sock.ok());
    // 400 ms: a 200 ms ping period, long against the 5 ms log poll and short
    // enough for a one-second test.
    constexpr double kWatchdog = 0.4, kPeriod = kWatchdog / 2, kStallLimit = 0.1;
    ::setenv("NOTIFY_SOCKET", (dir + "/notify.sock").c_str(), 1);
    ::setenv("WATCHDOG_USEC", "400000", 1);
    test::Process fw(leaderAlone(35000, dir + "/log"), dir + "/fw.out");
    ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("WATCHDOG_USEC");

    const std::vector<Message> boot = sock.until("READY=1", 10.0);
    CHECK_TEXT(!boot.empty() &&
                   boot.back().text.rfind("READY=1\nSTATUS=vehicle 1 (leader) running", 0) == 0,
               fw.output().c_str());
    LONGS_EQUAL(0, count(boot, "WATCHDOG=1"));  // nothing before ready

    // Running: pings at the period. Over 1.2 s, 6 are due; 4 at least on a
    // loaded machine, never two closer than the period less the receipt jitter (50 ms).
    const std::vector<Message> running = sock.collect(test::monotonicNs() + 1'200'000'000LL);
    std::vector<long long> pings;
    for (const Message& m : running)
        if (m.text == "WATCHDOG=1") pings.push_back(m.at_ns);
    CHECK_TEXT(pings.size() >= 4 && pings.size() <= 7, std::to_string(pings.size()).c_str());
    for (std::size_t k = 1; k < pings.size(); ++k)
        CHECK(1e-9 * static_cast<double>(pings[k] - pings[k - 1]) >= kPeriod - 0.05);

    // Stall the real-time thread alone.
    const pid_t rt = threadNamed(fw.pid(), "rl-rt");
    CHECK_TEXT(rt > 0, "no rl-rt thread");
    const long long stalled_at = test::monotonicNs();
    CHECK(::syscall(SYS_tgkill, fw.pid(), rt, SIGUSR1) == 0);
    const std::vector<Message> stall = sock.collect(stalled_at + 1'200'000'000LL);
    long long said = -1, last_ping = -1;
    for (const Message& m : stall) {
        if (m.text.find("STATUS=real-time thread stalled") == 0 && said < 0) said = m.at_ns;
        if (m.text == "WATCHDOG=1") last_ping = m.at_ns;
    }
    CHECK_TEXT(said > 0, fw.output().c_str());
    // Said once the counter has stood still for the limit: the last tick
    // before the signal, the limit, a log poll (5 ms), 100 ms for the load.
    const double said_after = 1e-9 * static_cast<double>(said - stalled_at);
    CHECK_TEXT(said_after >= kStallLimit && said_after <= kStallLimit + 0.005 + 0.1,
               std::to_string(said_after).c_str());
    // No ping after it (for the rest of the 1.2 s: three periods and more).
    CHECK_TEXT(last_ping < said, "a watchdog ping while the real-time thread was stalled");
    // The other threads ran meanwhile: the process is alive and said it on stderr.
    CHECK(fw.running());

    // Released: the pings resume (the stall was shorter than WatchdogSec).
    const long long released_at = test::monotonicNs();
    fw.signal(SIGUSR2);
    const std::vector<Message> after = sock.until("WATCHDOG=1", 2.0);
    CHECK_TEXT(!after.empty() && after.back().text == "WATCHDOG=1", fw.output().c_str());
    CHECK(1e-9 * static_cast<double>(after.back().at_ns - released_at) < 0.5);
    bool resumed = false;
    for (const Message& m : after)
        resumed = resumed || m.text.find("STATUS=real-time thread running again") == 0;
    CHECK(resumed);

    std::printf(
        "\n  watchdog: %zu pings in 1.2 s; stall said %.3f s after SIGUSR1, last ping "
        "%.3f s after it; first ping %.3f s after the release\n",
        pings.size(), said_after,
        last_ping < 0 ? -1.0 : 1e-9 * static_cast<double>(last_ping - stalled_at),
        1e-9 * static_cast<double>(after.back().at_ns - released_at));
    fw.signal(SIGTERM);
    LONGS_EQUAL_TEXT(0, fw.wait(5.0), fw.output().c_str());
    const std::vector<Message> end = sock.collect(test::monotonicNs() + 100'000'000);
    CHECK(count(end, "STOPPING=1") == 1);
    const std::string out = fw.output();
    const std::string line =
        "real-time thread stalled (no tick for 100 ms): systemd watchdog pings stopped";
    CHECK_TEXT(out.find(line) != std::string::npos && out.find(line) == out.rfind(line),
               out.c_str());
    CHECK_TEXT(out.find("rt-alloc-trap: 0 heap allocation(s)") != std::string::npos, out.c_str());
    std::system(("rm -rf " + dir).c_str());
}

// Without WATCHDOG_USEC (a unit without WatchdogSec) the firmware still says
// READY=1 but sends no ping. (Without NOTIFY_SOCKET it cannot send at all:
// the process would have no address, so there is nothing to test there.)
TEST(Service, ReadyButNoPingWithoutWatchdog) {
    const std::string dir = "/tmp/rigidlift-live-" + std::to_string(::getpid()) + "-nowatchdog";
    std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
    NotifySocket sock(dir + "/notify.sock");
    CHECK(sock.ok());
    ::unsetenv("WATCHDOG_USEC");
    {
        ::setenv("NOTIFY_SOCKET", (dir + "/notify.sock").c_str(), 1);
        test::Process fw(leaderAlone(36000, dir + "/b"), dir + "/b.out");
        ::unsetenv("NOTIFY_SOCKET");
        CHECK(!sock.until("READY=1", 10.0).empty());
        const std::vector<Message> ms = sock.collect(test::monotonicNs() + 1'000'000'000LL);
        LONGS_EQUAL(0, count(ms, "WATCHDOG=1"));
        fw.signal(SIGTERM);
        LONGS_EQUAL(0, fw.wait(5.0));
    }
    std::system(("rm -rf " + dir).c_str());
}
