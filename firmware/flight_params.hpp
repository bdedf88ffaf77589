// What each role needs to fly, as plain values built once at boot by the
// team-file loader (firmware/config/role_params.hpp): durations in clock
// nanoseconds, ids, the team hash, and the control/ modules' own parameter
// structs. The flight core knows no file format and holds no strings.
//
// Parameters that may change at run time are apart (the *Tunables structs):
// the roles keep them in a base::DoubleBuffer and take a new set at a tick
// boundary, never in the middle of one. A set is built whole off the
// real-time thread (firmware/config/role_params), with everything derived
// from it, by the parameter store (firmware/tuning) the console drives.
#pragma once

#include <array>
#include <cstdint>

#include "base/rates.hpp"
#include "control/math.hpp"
#include "control/mixer.hpp"
#include "control/team_controller.hpp"
#include "firmware/flight_supervisor.hpp"
#include "firmware/follower_machine.hpp"
#include "firmware/leader_estimation.hpp"
#include "firmware/link_credentials.hpp"
#include "hal/clock.hpp"

namespace rigidlift::firmware {

enum class Role : std::uint8_t { kLeader, kFollower };

struct TeamIdentity {
    std::uint64_t team_hash = 0;  // of the team file's bytes, in every datagram header
    int vehicle_count = 0;
    int leader_index = 0;                          // file order
    std::array<int, control::kMaxVehicles> ids{};  // file order
    // The team key and this boot's session nonce, set by the composer (the
    // loader that builds the rest of these parameters reads no key file).
    link::Credentials credentials{};
};

// What a follower runs on that can change at run time. The leader pushes it
// (link::FollowerParams) and each follower confirms the revision it applied.
struct FollowerTunables {
    FollowerMachineParams machine;  // timeouts.command, timeouts.command_hold
    double idle_command = 0.0;      // airframe.idle_command
    std::uint32_t revision = 0;     // 0: the follower's own boot values, never confirmed
};

// One accepted parameter change, as the logs and the telemetry report it.
inline constexpr int kMaxParamChanges = 40;  // parameters one change may set (the table has 40)
inline constexpr std::size_t kParamNameSize = 32;
struct ParamChange {
    std::array<char, kParamNameSize> name{};  // "control.kp", NUL-terminated
    int width = 1;                            // values used below
    bool from_slow_step = false;  // acts from the next 100 Hz step (else from the tick itself)
    std::array<double, 4> old_value{};
    std::array<double, 4> new_value{};
};
struct ParamChangeSet {
    int count = 0;
    std::array<ParamChange, kMaxParamChanges> changes{};
};

// The first tick `change` acts in, when its set became current at `set_tick`:
// that tick, or for a position-loop parameter the next 100 Hz step (slot 0).
inline std::uint64_t tickInForce(const ParamChange& change, std::uint64_t set_tick) noexcept {
    if (!change.from_slow_step) return set_tick;
    const std::uint64_t into = set_tick % base::kTicksPerSlowTick;
    return into == 0 ? set_tick : set_tick + (base::kTicksPerSlowTick - into);
}

// The leader's run-time tunables: one revision of the parameter set.
struct LeaderTunables {
    std::uint32_t revision = 1;  // 1: the values at boot; +1 for each accepted change
    control::TeamControllerGains control;
    LeaderEstimationGains estimation;
    SupervisorParams supervisor;
    hal::Nanoseconds mocap_timeout = 0;  // timeouts.mocap
    hal::Nanoseconds follower_timeout =
        0;  // timeouts.follower: a follower unheard this long is lost
    // u_i of every vehicle armed on the ground: each rotor at idle_command, no torque.
    control::Vec4 idle_input = control::Vec4::Zero();
    FollowerTunables followers;  // pushed to every follower; revision == this revision
    // The board runtime's attitude.csv: a row every this many ticks (log.attitude_rate).
    std::uint32_t attitude_log_every = 1;
    ParamChangeSet changes;  // what this revision changed (none at boot)
    // It changes a ParamGuard::kDisarmed parameter: the leader takes it only
    // while disarmed, and drops it otherwise (the team armed meanwhile).
    bool requires_disarmed = false;
};

struct LeaderParams {
    TeamIdentity team;
    control::TeamControllerParams control;
    control::MixerParams mixer;  // its own vehicle's
    LeaderEstimationParams estimation;
    SupervisorParams supervisor;
    LeaderTunables tunables;  // the boot set: in force from the first tick
    // A number drawn at each boot (rigidlift-fw: getrandom), salting the
    // revision pushed to the followers (high 16 bits); 0 = none (the lockstep
    // SIL and tests, for determinism).
    std::uint16_t session = 0;
};

struct FollowerParams {
    TeamIdentity team;
    int own_id = 0;
    control::MixerParams mixer;
    std::int64_t imu_tick_limit = 0;  // as LeaderEstimationParams::imu_tick_limit
    // Streams its IMU (FollowerInertial, 1 kHz) for the leader's standby
    // attitude lane: the first follower in the team file alone, the one whose
    // stream the lane uses, so that the leader's tick checks one stream's MAC,
    // not one per follower.
    bool streams_inertial = false;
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
