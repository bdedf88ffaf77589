// What the board runtime records of its vehicle's role: the role's CSV files
// (the leader's flight.csv and attitude.csv, a follower's follower.csv), the
// rings that carry their rows from the 1 kHz thread to the log thread, the
// service status (systemd, --status-file) and the console's status snapshot.
//
// The runtime holds one RoleLogs and never asks which role it is: the one
// place that does is makeRoleLogs(), at construction. Every ring is allocated
// there; the real-time side (beforeTick, afterTick, serviceStatus) then pushes
// into fixed rings, allocates nothing and takes no lock. A full ring drops the
// row and counts it in `dropped` (the log thread fell 2.5 s behind).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "firmware/config/board_config.hpp"
#include "firmware/runtime/status_file.hpp"
#include "firmware/tuning/status_report.hpp"
#include "firmware/vehicle.hpp"
#include "hal/clock.hpp"
#include "hal/linux/realtime.hpp"

namespace rigidlift::firmware::runtime {

// The 1 kHz loop's timing, as the runtime hands it to the role each tick.
struct TickTiming {
    std::uint64_t tick = 0;         // ticks run before this one
    hal::Nanoseconds start = 0;     // this tick's start, on the vehicle's clock
    hal::Nanoseconds boot = 0;      // the runtime's start, on the same clock
    hal::Nanoseconds tick_max = 0;  // the longest tick so far
    // Since the last 100 Hz row: the largest wake-up lateness and tick.
    hal::Nanoseconds lateness_window_max = 0;
    hal::Nanoseconds tick_window_max = 0;
    const hal::linux_board::PeriodicTimer* timer = nullptr;  // misses, lateness histogram
};

class RoleLogs {
  public:
    virtual ~RoleLogs() = default;

    // Before the threads start: creates the role's files in `dir` and writes
    // their headers. False and `error` naming the path and the reason.
    virtual bool open(const std::string& dir, std::string& error) = 0;

    // Real-time thread, before the vehicle's tick: what the role takes from
    // the loop itself (the leader reports its loop timing in the telemetry).
    virtual void beforeTick(const TickTiming& timing) noexcept = 0;
    // Real-time thread, after the vehicle's tick: the rows due this tick.
    virtual void afterTick(const TickTiming& timing) noexcept = 0;
    // Real-time thread: the mode, armed and airborne as the service reports them.
    virtual ServiceStatus serviceStatus() const noexcept = 0;
    // Any thread: the newest console status (only the leader has a console;
    // a follower's is never published).
    virtual tuning::StatusSnapshot latestStatus() noexcept = 0;

    // Log thread: moves the waiting rows into the files (or drops them when
    // `writing` is off: the console's `log stop`).
    virtual void drain(bool writing) noexcept = 0;
    // Log thread: flush (once a second) and close (at the end); false on a write error.
    virtual bool flush() noexcept = 0;
    virtual bool close() noexcept = 0;
};

// The logs of `vehicle`'s role; rows lost to a full ring count in `dropped`.
std::unique_ptr<RoleLogs> makeRoleLogs(Vehicle& vehicle, const BoardConfig& config,
                                       std::atomic<std::uint64_t>& dropped);

}  // namespace rigidlift::firmware::runtime
