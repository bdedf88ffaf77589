// The allocation trap of the real-time thread, linked into a test build of
// rigidlift-fw (rigidlift-fw-alloctrap) with allocation_functions.cpp (every
// global operator new and delete replaced): each allocation made by a thread whose name is
// runtime::kRealtimeThreadName ("rl-rt") is counted. The runtime gives its
// real-time thread that name only once its initialisation is over, so the
// count is exactly "heap allocations in the 1 kHz loop". At exit a non-zero
// count is reported and turns the exit status into 3.
#include <sys/prctl.h>
#include <unistd.h>

#include <atomic>
#include <cstddef>
#include <cstdio>
#include <cstring>

#include "allocation_functions.hpp"

namespace {

std::atomic<unsigned long> g_realtime_allocations{0};
std::atomic<unsigned long> g_first_size{0};

bool onRealtimeThread() noexcept {
    // Once a thread has the name it keeps it (the runtime never renames it back).
    thread_local bool known_realtime = false;
    if (known_realtime) return true;
    char name[16] = {};
    if (::prctl(PR_GET_NAME, name, 0, 0, 0) != 0) return false;
    known_realtime = std::strcmp(name, "rl-rt") == 0;
    return known_realtime;
}

}  // namespace

void noteAllocation(std::size_t size) noexcept {
    if (onRealtimeThread() && g_realtime_allocations.fetch_add(1) == 0) g_first_size.store(size);
}

namespace {

struct Report {
    ~Report() {
        const unsigned long n = g_realtime_allocations.load();
        char line[160];
        const int len = std::snprintf(
            line, sizeof line,
            "rt-alloc-trap: %lu heap allocation(s) on the real-time thread after initialisation"
            "%s\n",
            n, n > 0 ? " (FAIL)" : "");
        if (len > 0) (void)!::write(2, line, static_cast<std::size_t>(len));
        if (n > 0) {
            std::snprintf(line, sizeof line, "rt-alloc-trap: the first was %lu bytes\n",
                          g_first_size.load());
            (void)!::write(2, line, std::strlen(line));
            ::_exit(3);
        }
    }
} g_report;

}  // namespace

// For the trap's own test.
extern "C" unsigned long rigidlift_rt_allocations() {
    return g_realtime_allocations.load();
}
extern "C" void rigidlift_rt_allocations_reset() {
    g_realtime_allocations.store(0);
}
