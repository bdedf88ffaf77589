// The watchdog gate (firmware/runtime/watchdog_gate.hpp): when the log thread
// may ping systemd. The expected instants follow from the rule, written out
// for a 1 kHz real-time thread sampled every 5 ms, 200 ms ping period
// (WATCHDOG_USEC = 400 ms, halved as sd_watchdog_enabled(3) advises) and the
// 100 ms stall limit (100 ticks missed).
#include <cstdint>
#include <vector>

#include "firmware/runtime/watchdog_gate.hpp"

#include <CppUTest/TestHarness.h>

using rigidlift::firmware::runtime::WatchdogGate;
using Event = WatchdogGate::Event;

namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kPeriod = 200 * kMs;
constexpr std::int64_t kLimit = 100 * kMs;

}  // namespace

TEST_GROUP(WatchdogGate){};

TEST(WatchdogGate, FirstSamplePingsThenOncePerPeriod) {
    WatchdogGate g(kPeriod, kLimit);
    CHECK(g.step(0, 0).ping);  // ready was just sent: the first ping at once
    std::uint64_t ticks = 0;
    for (std::int64_t t = 5 * kMs; t < kPeriod; t += 5 * kMs) {
        ticks += 5;
        CHECK_FALSE(g.step(t, ticks).ping);
    }
    CHECK(g.step(kPeriod, ticks + 5).ping);  // exactly one period after the last ping
    CHECK_FALSE(g.step(kPeriod + 1, ticks + 6).ping);
}

TEST(WatchdogGate, CounterStillForTheLimitIsNotAStallOneNanosecondMoreIs) {
    WatchdogGate g(kPeriod, kLimit);
    g.step(0, 7);
    WatchdogGate::Decision d = g.step(kLimit, 7);
    CHECK(d.event == Event::kNone);
    CHECK_FALSE(g.stalled());
    d = g.step(kLimit + 1, 7);
    CHECK(d.event == Event::kStalled);
    CHECK(g.stalled());
    CHECK_FALSE(d.ping);
    // Said once: later samples of the same stall carry no event and no ping,
    // however long it lasts (systemd's WatchdogSec ends it).
    for (std::int64_t t = kLimit + 2; t < 60'000 * kMs; t += 37 * kMs) {
        d = g.step(t, 7);
        CHECK(d.event == Event::kNone);
        CHECK_FALSE(d.ping);
    }
}

TEST(WatchdogGate, ADelayedLogThreadIsNotAStall) {
    // The log thread itself slept 2 s (a slow fsync): the counter moved
    // meanwhile, so the real-time thread ran and the ping goes out.
    WatchdogGate g(kPeriod, kLimit);
    g.step(0, 0);
    const WatchdogGate::Decision d = g.step(2000 * kMs, 2000);
    CHECK(d.event == Event::kNone);
    CHECK(d.ping);
}

TEST(WatchdogGate, StallAndResumeOfASampledOneKilohertzThread) {
    // Ticks = t / 1 ms, except frozen at 1000 from t = 1.000 s to 1.500 s.
    WatchdogGate g(kPeriod, kLimit);
    std::vector<std::int64_t> pings, stalled, resumed;
    for (std::int64_t t = 0; t <= 3000 * kMs; t += 5 * kMs) {
        const std::uint64_t ticks =
            static_cast<std::uint64_t>((t >= 1000 * kMs && t < 1500 * kMs ? 1000 * kMs : t) / kMs);
        const WatchdogGate::Decision d = g.step(t, ticks);
        if (d.ping) pings.push_back(t);
        if (d.event == Event::kStalled) stalled.push_back(t);
        if (d.event == Event::kResumed) resumed.push_back(t);
    }
    // Last progress seen at 1.000 s; stalled at the first sample more than
    // 100 ms later (1.105 s); running again at the first moved sample (1.500 s).
    LONGS_EQUAL(1, stalled.size());
    CHECK_EQUAL(1105 * kMs, stalled[0]);
    LONGS_EQUAL(1, resumed.size());
    CHECK_EQUAL(1500 * kMs, resumed[0]);
    // Pings every 200 ms up to 1.0 s, none while stalled (1.2 s and 1.4 s
    // are skipped), one at the resume (due since 1.2 s), then every 200 ms.
    const std::vector<std::int64_t> expected{0,    200,  400,  600,  800,  1000, 1500,
                                             1700, 1900, 2100, 2300, 2500, 2700, 2900};
    LONGS_EQUAL(expected.size(), pings.size());
    for (std::size_t k = 0; k < expected.size(); ++k) CHECK_EQUAL(expected[k] * kMs, pings[k]);
}

TEST(WatchdogGate, StalledBeforeTheFirstTickMoves) {
    // The counter never moves after the first sample: the stall is seen
    // after the limit like any other (ready is sent only after a tick ran).
    WatchdogGate g(kPeriod, kLimit);
    CHECK(g.step(10 * kMs, 1).ping);
    CHECK(g.step(10 * kMs + kLimit + 1, 1).event == Event::kStalled);
}

TEST(WatchdogGate, ProgressBetweenSamplesAtTheLimitKeepsPinging) {
    // A counter that moves at every sample, however slowly, is progress:
    // sampled every 99 ms with one tick each, it is never stalled.
    WatchdogGate g(kPeriod, kLimit);
    std::uint64_t ticks = 0;
    int pinged = 0;
    for (std::int64_t t = 0; t < 10'000 * kMs; t += 99 * kMs) {
        const WatchdogGate::Decision d = g.step(t, ++ticks);
        CHECK(d.event == Event::kNone);
        pinged += d.ping ? 1 : 0;
    }
    CHECK_FALSE(g.stalled());
    // Every third sample (297 ms >= 200 ms, 198 ms is not): 102 samples, 34 pings.
    LONGS_EQUAL(34, pinged);
}
