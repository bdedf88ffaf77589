// The scenario's operator: the ground commands a scenario implies, shared by
// the lockstep simulator (LockstepSim) and the live ground station
// (rigidlift-gcs --scenario), so both fly a scenario the same way:
//   - arm at t = 0, repeated every 0.5 s while the leader reports disarmed;
//   - take off once the leader reports armed, when the scenario's
//     auto_takeoff is on (Section 4: the workstation starts the flight);
//   - the arm / takeoff / land / disarm / kill events at their times; a
//     takeoff, disarm or kill event takes over from the automatic arm and
//     take-off for the rest of the run.
// Fault events (mocap_dropout, imu_fault, the link losses) are the world's
// and are ignored here. No clock, no I/O, no heap: the caller passes the
// scenario time and the leader's last known mode, and receives the commands.
#pragma once

#include <cstddef>

#include "firmware/link_protocol.hpp"
#include "firmware/scenario/scenario.hpp"
#include "hal/clock.hpp"

namespace rigidlift::firmware::scenario {

inline constexpr hal::Nanoseconds kArmRepeatPeriod = 500'000'000;  // 0.5 s

class ScenarioOperator {
  public:
    explicit ScenarioOperator(const Scenario& scenario) noexcept : scenario_(scenario) {}

    // Call once per tick with the scenario time `t` (ns since the scenario's
    // start, non-decreasing) and the leader's mode as last reported (the
    // ground station passes kDisarmed while it has heard no telemetry).
    // `sink(link::Command)` receives the commands due, in the order they are
    // to be sent.
    template <class Sink>
    void update(hal::Nanoseconds t, Mode leader_mode, Sink&& sink) noexcept {
        if (!started_) {
            started_ = true;
            next_arm_ = t + kArmRepeatPeriod;
            sink(link::Command::kArm);
        }
        events(t, sink);
        autoPilot(t, leader_mode, sink);
    }

    bool takeoffSent() const noexcept { return takeoff_sent_; }
    bool manual() const noexcept { return manual_; }

  private:
    template <class Sink>
    void events(hal::Nanoseconds t, Sink& sink) noexcept {
        const double seconds = hal::toSeconds(t);
        const auto& list = scenario_.events;
        for (; next_event_ < list.size() && list[next_event_].t <= seconds; ++next_event_) {
            link::Command c = link::Command::kNone;
            if (!commandOf(list[next_event_].kind, c)) continue;
            if (c == link::Command::kTakeoff || c == link::Command::kDisarm ||
                c == link::Command::kKill) {
                manual_ = true;
            }
            sink(c);
        }
    }

    template <class Sink>
    void autoPilot(hal::Nanoseconds t, Mode mode, Sink& sink) noexcept {
        if (manual_ || takeoff_sent_) return;
        if (mode == Mode::kArmed && scenario_.auto_takeoff) {
            sink(link::Command::kTakeoff);
            takeoff_sent_ = true;
        } else if (t >= next_arm_) {
            // Due once per period; a late call (a missed tick) does not
            // bunch the repeats up.
            while (next_arm_ <= t) next_arm_ += kArmRepeatPeriod;
            if (mode == Mode::kDisarmed) sink(link::Command::kArm);
        }
    }

    // The ground command of an operator event; false for the world's faults.
    static bool commandOf(EventKind kind, link::Command& c) noexcept;

    const Scenario& scenario_;
    std::size_t next_event_ = 0;
    hal::Nanoseconds next_arm_ = 0;
    bool started_ = false;
    bool takeoff_sent_ = false;
    bool manual_ = false;
};

}  // namespace rigidlift::firmware::scenario
