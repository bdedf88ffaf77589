// The board runtime of one vehicle (rigidlift-fw): a SCHED_FIFO thread runs
// the vehicle's task table every 1 ms on absolute CLOCK_MONOTONIC deadlines
// (the 100 Hz group runs inside it at its fixed slots, see leader.hpp), and a
// normal-priority log thread writes what the real-time thread hands it
// through SPSC rings. After initialisation the real-time thread allocates
// nothing, takes no lock and makes no blocking call but its periodic sleep;
// it is named kRealtimeThreadName from that moment on, which is how the
// allocation-trap build (tests/noheap/rt_alloc_trap.cpp) finds it.
//
// systemd (rigidlift.service, Type=notify): the log thread sends READY=1
// once the real-time thread has run its first tick, and WATCHDOG=1 every
// half WATCHDOG_USEC while that thread's tick counter moves (watchdog_gate.hpp);
// the real-time thread only stores its counter, one relaxed atomic store a
// tick. Nothing is sent without NOTIFY_SOCKET (service_notify.hpp).
//
// Shutdown (requestStop, e.g. from SIGINT or SIGTERM): firmware/shutdown.hpp's
// sequence, with timeouts.shutdown_landing, at the top of every tick. Either way the logs are
// drained, flushed and fsync'ed before run() returns.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "firmware/config/board_config.hpp"
#include "firmware/device_tasks.hpp"
#include "firmware/shutdown.hpp"
#include "firmware/tuning/status_report.hpp"
#include "firmware/vehicle.hpp"
#include "hal/clock.hpp"
#include "hal/linux/realtime.hpp"
#include "hal/motors.hpp"

namespace rigidlift::firmware::runtime {

inline constexpr const char* kRealtimeThreadName = "rl-rt";
// Motors-off writes on the way out, 1 ms apart: a zero command or a disarm
// lost to a full transmit queue goes out again.
inline constexpr int kExitMotorWrites = 10;

struct RuntimeOptions {
    hal::linux_board::RealtimeSettings realtime;
    std::string log_dir;  // empty: no on-board log
    // The drivers' background work and after-tick hook (firmware/device_tasks.hpp);
    // null when the devices need none.
    DeviceTasks* devices = nullptr;
    // --status-file: written by the log thread about once a second (status_file.hpp);
    // empty: none. `vehicle_id` is the id it names.
    std::string status_file;
    int vehicle_id = 0;
    // The real-time thread counts as stalled, and the systemd watchdog pings
    // stop, when its tick counter has not moved for longer than this.
    hal::Nanoseconds realtime_stall_limit = 100'000'000;  // 100 ticks
};

struct RuntimeReport {
    std::uint64_t ticks = 0;
    std::uint64_t deadline_misses = 0;
    hal::linux_board::LatenessHistogram lateness;
    hal::Nanoseconds tick_max = 0;
    std::uint64_t log_records_dropped = 0;  // rings full: the log thread fell 2.5 s behind
    bool log_write_error = false;
    bool shutdown_timed_out = false;
    bool status_file_error = false;  // a write of --status-file failed at least once
    std::string realtime_warnings;
};

class FlightRuntime {
  public:
    // `motors` is the vehicle's, for the last "motors off" on the way out.
    FlightRuntime(Vehicle& vehicle, const BoardConfig& config, const hal::Clock& clock,
                  hal::Motors& motors, RuntimeOptions options);
    ~FlightRuntime();
    FlightRuntime(const FlightRuntime&) = delete;
    FlightRuntime& operator=(const FlightRuntime&) = delete;

    // Opens the logs (false and `error` set when it cannot) and starts both threads.
    bool start(std::string& error);
    // Async-signal-safe: one atomic increment.
    void requestStop() noexcept { stop_requests_.fetch_add(1, std::memory_order_relaxed); }
    bool finished() const noexcept { return finished_.load(std::memory_order_acquire); }
    // Waits for both threads; the report is complete afterwards.
    const RuntimeReport& join();

    // The console's side (one console thread; all lock-free, none waits on
    // the real-time thread):
    // the leader's status as the real-time thread last published it (10 Hz);
    tuning::StatusSnapshot latestStatus() noexcept;
    // a command as the ground station's, run at the next tick (a bit each:
    // a kill followed within the tick by a disarm is not overwritten);
    void requestCommand(GroundCommandKind command) noexcept {
        console_commands_.fetch_or(1u << static_cast<unsigned>(command), std::memory_order_acq_rel);
    }
    // flight.csv and attitude.csv rows written (true) or dropped on purpose (false).
    void setLogging(bool on) noexcept { logging_.store(on, std::memory_order_release); }
    bool logging() const noexcept { return logging_.load(std::memory_order_acquire); }

  private:
    struct Shared;
    void realtimeLoop() noexcept;
    void logLoop() noexcept;
    void deviceLoop() noexcept;
    // The shutdown sequence's events to the log thread, on the real-time thread.
    void reportShutdown(const ShutdownEvents& events, hal::Nanoseconds now) noexcept;

    Vehicle& vehicle_;
    const BoardConfig& config_;
    const hal::Clock& clock_;
    hal::Motors& motors_;
    RuntimeOptions options_;
    std::unique_ptr<Shared> shared_;
    std::thread realtime_thread_;
    std::thread log_thread_;
    std::thread device_thread_;
    std::atomic<int> stop_requests_{0};
    std::atomic<unsigned> console_commands_{0};  // bit k: GroundCommandKind k requested
    std::atomic<bool> logging_{true};
    std::atomic<bool> finished_{false};
    RuntimeReport report_;

    // Real-time thread state.
    ShutdownSequencer shutdown_;
};

}  // namespace rigidlift::firmware::runtime
