// The board's periodic wake-up and its lateness histogram.
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/realtime.hpp"

#include <pthread.h>
#include <sys/mman.h>

#include <string>

#include <CppUTest/TestHarness.h>

using namespace rigidlift::hal;
using namespace rigidlift::hal::linux_board;

TEST_GROUP(Realtime){};

TEST(Realtime, HistogramBucketsAndQuantiles) {
    LatenessHistogram h;
    // 90 wake-ups 3 us late, 9 at 40 us, 1 at 700 us.
    for (int k = 0; k < 90; ++k) h.add(3'000);
    for (int k = 0; k < 9; ++k) h.add(40'000);
    h.add(700'000);
    CHECK_EQUAL(100u, h.count());
    CHECK_EQUAL(3'000, h.min());
    CHECK_EQUAL(700'000, h.max());
    CHECK_EQUAL(90u, h.buckets()[2]);                 // [2, 4) us
    CHECK_EQUAL(9u, h.buckets()[6]);                  // [32, 64) us
    CHECK_EQUAL(1u, h.buckets()[10]);                 // [512, 1024) us
    CHECK_EQUAL(4'000, h.quantileUpperBound(0.5));    // p50 in [2, 4) us
    CHECK_EQUAL(64'000, h.quantileUpperBound(0.99));  // p99 in [32, 64) us
    CHECK_EQUAL(700'000, h.quantileUpperBound(1.0));  // capped at the maximum seen
    h.add(-5);                                        // a wake-up cannot be early: counted as 0
    CHECK_EQUAL(0, h.min());
}

TEST(Realtime, AbsoluteDeadlinesNeverWakeEarlyOrDrift) {
    // clock_nanosleep on absolute deadlines never returns before the deadline,
    // so 100 periods of 1 ms take at least 100 ms whatever the load; and each
    // recorded lateness is >= 0. (No upper bound is asserted: a shared machine
    // can always be late; the benchmark measures that.)
    const MonotonicClock clock;
    PeriodicTimer timer(1'000'000);
    const Nanoseconds begin = clock.now();
    timer.start();
    for (int k = 0; k < 100; ++k) CHECK(timer.wait() >= 0);
    CHECK(clock.now() - begin >= 100'000'000);
    CHECK_EQUAL(100u, timer.lateness().count());
}

TEST(Realtime, MissingPrivilegeIsAWarningNotAFailure) {
    // Either it works (root with CAP_SYS_NICE) or it explains why not; the
    // process goes on in both cases. Restore normal scheduling afterwards.
    // Memory is not locked here: this test runs under AddressSanitizer.
    const std::string warnings = prepareRealtimeThread(RealtimeSettings{10, -1, false}, 64 * 1024);
    if (!warnings.empty()) STRCMP_CONTAINS(":", warnings.c_str());
    sched_param normal{};
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
}
