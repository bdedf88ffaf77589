// What each role needs to fly, as plain values built once at boot by the
// team-file loader (firmware/config/role_params.hpp): durations in clock
// nanoseconds, ids, the team hash, and the control/ modules' own parameter
// structs. The flight core knows no file format and holds no strings.
//
// Parameters that may change at run time are apart (the *Tunables structs):
// the roles keep them in a base::DoubleBuffer and take a new set at a tick
// boundary, never in the middle of one.
#pragma once

#include <array>
#include <cstdint>

#include "control/math.hpp"
#include "control/mixer.hpp"
#include "control/team_controller.hpp"
#include "firmware/flight_supervisor.hpp"
#include "firmware/follower_machine.hpp"
#include "firmware/leader_estimation.hpp"
#include "hal/clock.hpp"

namespace rigidlift::firmware {

enum class Role : std::uint8_t { kLeader, kFollower };

struct TeamIdentity {
    std::uint64_t team_hash = 0;  // of the team file's bytes, in every datagram header
    int vehicle_count = 0;
    int leader_index = 0;                          // file order
    std::array<int, control::kMaxVehicles> ids{};  // file order
};

// The leader's run-time tunables.
struct LeaderTunables {
    hal::Nanoseconds follower_timeout =
        0;  // timeouts.follower: a follower unheard this long is lost
};

struct LeaderParams {
    TeamIdentity team;
    control::TeamControllerParams control;
    control::MixerParams mixer;  // its own vehicle's
    LeaderEstimationParams estimation;
    SupervisorParams supervisor;
    hal::Nanoseconds mocap_timeout = 0;  // timeouts.mocap
    // u_i of every vehicle armed on the ground: each rotor at idle_command, no torque.
    control::Vec4 idle_input = control::Vec4::Zero();
    LeaderTunables tunables;
};

// A follower's run-time tunables (the leader will push them: the console issue).
struct FollowerTunables {
    FollowerMachineParams machine;  // timeouts.command, timeouts.command_hold
};

struct FollowerParams {
    TeamIdentity team;
    int own_id = 0;
    control::MixerParams mixer;
    std::int64_t imu_tick_limit = 0;  // as LeaderEstimationParams::imu_tick_limit
    FollowerTunables tunables;
};

// One vehicle at boot: its role and that role's parameters (the other is unused).
struct VehicleParams {
    int id = 0;
    Role role = Role::kFollower;
    LeaderParams leader;
    FollowerParams follower;
};

}  // namespace rigidlift::firmware
