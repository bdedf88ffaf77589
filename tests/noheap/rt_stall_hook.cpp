// A test-only way to stall rigidlift-fw's real-time thread for real, linked
// into the allocation-trap build (rigidlift-fw-alloctrap) alone, never into
// rigidlift-fw: SIGUSR1 sent to the real-time thread itself (tgkill to the
// thread named "rl-rt") runs this handler ON that thread, which then sleeps
// until SIGUSR2 reaches the process (any thread), or 10 s at most. Every other
// thread (the log thread that pings systemd's watchdog above all) keeps
// running, as when a driver or a bug hangs the 1 kHz loop. SIGSTOP would stop
// every thread, and a blocked device read cannot stall a thread that never
// blocks on one.
//
// The handlers are installed before main (a static object), so every thread
// the runtime starts shares them; SIGUSR1 reaching another thread is ignored.
#include <signal.h>
#include <sys/prctl.h>
#include <time.h>

#include <atomic>
#include <cstring>

namespace {

std::atomic<bool> g_stalling{false};

void stallRealtimeThread(int) {
    char name[16] = {};
    if (::prctl(PR_GET_NAME, name, 0, 0, 0) != 0 || std::strcmp(name, "rl-rt") != 0) return;
    g_stalling.store(true);
    const timespec one_ms{0, 1'000'000};
    for (int k = 0; k < 10'000 && g_stalling.load(); ++k) ::nanosleep(&one_ms, nullptr);
    g_stalling.store(false);
}

void releaseRealtimeThread(int) {
    g_stalling.store(false);
}

struct InstallHandlers {
    InstallHandlers() {
        struct sigaction a {};
        a.sa_handler = stallRealtimeThread;
        sigemptyset(&a.sa_mask);
        a.sa_flags = SA_RESTART;
        ::sigaction(SIGUSR1, &a, nullptr);
        a.sa_handler = releaseRealtimeThread;
        ::sigaction(SIGUSR2, &a, nullptr);
    }
} g_install;

}  // namespace
