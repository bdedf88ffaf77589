// Whether the log thread may tell systemd "WATCHDOG=1" now: only while the
// real-time thread makes progress. Pure (time and the tick counter come in as
// arguments, no clock, no I/O), so every path is unit-tested
// (tests/runtime/test_watchdog_gate.cpp).
//
// The log thread samples the real-time thread's tick counter every pass
// (about 5 ms). Progress is a change of the counter between two samples, so a
// log thread that was itself delayed (a slow fsync) sees the counter moved
// and does not take its own delay for a stall. The real-time thread is
// stalled when no change was seen for longer than `stall_limit`; while it is,
// no ping goes out, and systemd's WatchdogSec kills the process and restarts
// it (Restart=on-failure). A stall that ends before WatchdogSec lets the
// pings resume: the decision to kill belongs to WatchdogSec, not to us.
// Pings go out at most every `ping_period` (half of WATCHDOG_USEC, as
// sd_watchdog_enabled(3) advises), the first one at the first sample.
#pragma once

#include <cstdint>

#include "hal/clock.hpp"

namespace rigidlift::firmware::runtime {

class WatchdogGate {
  public:
    enum class Event : std::uint8_t { kNone, kStalled, kResumed };
    struct Decision {
        bool ping = false;
        Event event = Event::kNone;  // the stall began or ended at this sample
    };

    // Both > 0.
    WatchdogGate(hal::Nanoseconds ping_period, hal::Nanoseconds stall_limit) noexcept
        : ping_period_(ping_period), stall_limit_(stall_limit) {}

    // One sample of the real-time thread's tick counter at `now` (monotonic).
    Decision step(hal::Nanoseconds now, std::uint64_t ticks) noexcept {
        Decision d;
        if (!started_ || ticks != last_ticks_) {
            last_ticks_ = ticks;
            last_progress_ = now;
        }
        const bool stalled = now - last_progress_ > stall_limit_;
        if (stalled != stalled_) d.event = stalled ? Event::kStalled : Event::kResumed;
        stalled_ = stalled;
        if (!stalled && (!started_ || now - last_ping_ >= ping_period_)) {
            d.ping = true;
            last_ping_ = now;
        }
        started_ = true;
        return d;
    }

    bool stalled() const noexcept { return stalled_; }
    hal::Nanoseconds pingPeriod() const noexcept { return ping_period_; }
    hal::Nanoseconds stallLimit() const noexcept { return stall_limit_; }

  private:
    hal::Nanoseconds ping_period_;
    hal::Nanoseconds stall_limit_;
    bool started_ = false;
    bool stalled_ = false;
    std::uint64_t last_ticks_ = 0;
    hal::Nanoseconds last_progress_ = 0;
    hal::Nanoseconds last_ping_ = 0;
};

}  // namespace rigidlift::firmware::runtime
