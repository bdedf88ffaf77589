// What the console's `status` prints: a plain snapshot of the leader, taken on
// the thread that runs it (the 1 kHz thread publishes one every 100 ms through
// base::LatestValue; the lockstep simulator takes one when asked), and its
// text, built on the console's side.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "firmware/leader.hpp"
#include "firmware/vehicle.hpp"

namespace rigidlift::firmware::tuning {

struct FollowerSnapshot {
    int id = 0;
    bool heard = false;                 // a health report ever arrived
    bool params_confirmed = false;      // alive and runs the pushed revision
    std::uint32_t params_revision = 0;  // the revision it reports
    hal::EscFault esc_fault = hal::EscFault::kNone;
    std::uint32_t commands_received = 0;
    link::LinkCounters link{};             // the leader's receiving end of its link
    std::uint32_t link_send_failures = 0;  // the leader's failed sends to it
    std::uint32_t follower_dropped = 0;    // what it reports its own end dropped
};

// The runtime's loop timing (the lockstep simulator has none: `measured` false).
struct LoopTimingSnapshot {
    bool measured = false;
    std::uint64_t deadline_misses = 0;
    hal::Nanoseconds lateness_p50 = 0, lateness_p99 = 0, lateness_p999 = 0, lateness_max = 0;
    hal::Nanoseconds tick_max = 0;
};

struct StatusSnapshot {
    bool valid = false;  // false until the first snapshot
    std::uint64_t tick = 0;
    Mode mode = Mode::kDisarmed;
    std::uint8_t failures = 0;
    control::Vec3 position = control::Vec3::Zero();
    control::Vec3 velocity = control::Vec3::Zero();
    control::Vec3 attitude = control::Vec3::Zero();  // roll, pitch, yaw of the estimated R
    control::Vec3 position_error = control::Vec3::Zero();
    bool mocap_fresh = false, imu_healthy = false, estimator_converged = false;
    hal::ImuFault imu_fault = hal::ImuFault::kStarting;
    hal::EscFault own_esc = hal::EscFault::kNone;
    int esc_fault_vehicle = 0;
    int follower_count = 0;
    std::array<FollowerSnapshot, control::kMaxVehicles> followers{};
    link::LinkCounters ground_link{};
    std::uint32_t follower_link_accepted = 0, follower_link_malformed = 0, follower_link_lost = 0;
    std::uint32_t tunables_revision = 0;
    std::uint32_t followers_revision = 0;  // the revision pushed to the followers
    int unconfirmed_follower = 0;          // the first follower that did not confirm it
    std::uint64_t tunables_tick = 0;
    unsigned tunables_rejected = 0;
    LoopTimingSnapshot timing;
};

// On the thread that runs `leader`: no heap, no lock.
StatusSnapshot snapshotOf(const LeaderCore& leader) noexcept;

// The status text: several lines, "\n"-separated, no OK.
std::string formatStatus(const StatusSnapshot& s);

// Every link of `vehicle`'s role, one line each, with all its receive
// counters by reason and its failed sends (rigidlift-fw prints it at exit, so
// the journal keeps it). Call it when the real-time thread has stopped.
std::string linkReport(const Vehicle& vehicle);

}  // namespace rigidlift::firmware::tuning
