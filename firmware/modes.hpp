// The flight-mode state machine, as one pure function of the current mode, a
// set of conditions and the ground station's command (Crazyflie's supervisor
// idea): no clocks, no I/O, so it is tested exhaustively.
//
//   disarmed --arm, pre-arm ok--> armed --takeoff--> flying --land--> landing
//      ^  ^                         |                  |                |
//      |  +---------disarm----------+                  | fault          | landed
//      |                                               v                v
//      +-----------------landed------------------- failsafe        disarmed
//   kill: any mode -> disarmed, motors stopped at once.
#pragma once

#include <cstdint>

namespace rigidlift::firmware {

enum class Mode : std::uint8_t {
    kDisarmed = 0,
    kArmed = 1,
    kFlying = 2,
    kLanding = 3,
    kFailsafe = 4
};
// The last code, so ranges (the link protocol's mode fields) follow the enum.
inline constexpr Mode kLastMode = Mode::kFailsafe;

enum class GroundCommandKind : std::uint8_t {
    kNone = 0,
    kArm = 1,
    kTakeoff = 2,
    kLand = 3,
    kDisarm = 4,
    kKill = 5,
};
// The commands that travel on the link (GroundCommand): all but kNone.
inline constexpr GroundCommandKind kFirstWireCommand = GroundCommandKind::kArm;
inline constexpr GroundCommandKind kLastWireCommand = GroundCommandKind::kKill;

// What the leader knows this tick. Each false condition names a failure.
struct ModeConditions {
    bool imu_healthy = false;
    bool mocap_fresh = false;
    bool estimator_converged = false;
    bool followers_ok = false;  // every follower alive, same protocol version, same team-file hash
    bool escs_ok = false;       // no ESC fault on any vehicle (each driver's hal::EscHealth)
    // Every follower alive and confirmed the leader's current FollowerParams
    // revision (PROTOCOL.md, parameter push). Checked before arming only.
    bool followers_configured = false;
    bool landed = false;  // on the ground after a landing or failsafe descent
};

// Why the mode machine refused or left a mode; a bit set per failed condition.
enum FailureBits : std::uint8_t {
    kFailImu = 1u << 0,
    kFailMocap = 1u << 1,
    kFailEstimator = 1u << 2,
    kFailFollowers = 1u << 3,
    kFailEsc = 1u << 4,
    kFailParams = 1u << 5,  // a follower has not confirmed the pushed parameters
};
inline constexpr std::uint8_t kAllFailureBits =
    kFailImu | kFailMocap | kFailEstimator | kFailFollowers | kFailEsc | kFailParams;

std::uint8_t preArmFailures(const ModeConditions& c) noexcept;
// In the air only the sensors, the ESCs and the team matter (convergence and
// the followers' parameters were checked at arming: the leader takes no
// change that needs a push while armed, and a follower takes none while its
// motors run). An ESC fault refuses arming on the ground and fails safe in
// the air: the descent still flies on the remaining thrust.
std::uint8_t inFlightFailures(const ModeConditions& c) noexcept;

Mode nextMode(Mode current, const ModeConditions& conditions, GroundCommandKind command) noexcept;

const char* modeName(Mode mode) noexcept;
// True in the modes whose rotors spin.
inline bool motorsEnabled(Mode mode) noexcept {
    return mode != Mode::kDisarmed;
}
// True in the modes in which the controllers close the loops.
inline bool airborneMode(Mode mode) noexcept {
    return mode == Mode::kFlying || mode == Mode::kLanding || mode == Mode::kFailsafe;
}

}  // namespace rigidlift::firmware
