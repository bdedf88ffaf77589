// The link's messages as the firmware holds them (Section 4 of the paper:
// ground -> leader at 100 Hz, leader -> follower u_i at 1 kHz, and their
// replies): plain structs with units and ranges in the comments. Their byte
// layouts are the tables of link_tables.hpp (and of PROTOCOL.md); the codec
// is link_protocol.hpp. No heap, no behaviour: data only.
#pragma once

#include <array>
#include <cstdint>

#include "control/math.hpp"
#include "firmware/modes.hpp"
#include "hal/clock.hpp"
#include "hal/motors.hpp"

namespace rigidlift::firmware::link {

// Bumped on any change of a header or payload layout (PROTOCOL.md, version policy).
// 2: Telemetry gained drain_bound_ticks and kernel_drops (payload 212 -> 220 bytes).
// 3: FollowerHealth esc_fault, Telemetry failures and each follower's esc_fault.
// 4: FollowerParams and ParamChanged; FollowerHealth params_revision (20 -> 24
//    bytes), Telemetry param_revision (220 -> 224) and each follower's params_confirmed.
// 5: every datagram authenticated: auth fields and a MAC between the payload and
//    the CRC (flags bit 0, auth_tag_length 40); per-link counters (Telemetry,
//    FollowerHealth, LinkReport); physical ranges on ages and durations.
// 6: FollowerInertial (type 8): each follower's IMU samples, 1 kHz, for the
//    leader's standby attitude lane (issue 15); Telemetry's reserved byte 155
//    became the lane flags.
// 7: FollowerHealth esc_rotor (36 -> 37 bytes): the leader allocates around a
//    follower's dead rotor.
inline constexpr std::uint8_t kProtocolVersion = 7;
// Vehicle ids are 1..65535 (team file); 0 names the ground station.
inline constexpr std::uint16_t kGroundStationId = 0;
inline constexpr int kMaxFollowers = control::kMaxVehicles;

// A vehicle's mode as it travels on the wire (leader and follower alike).
// The leader's flight mode on the wire: the firmware's own enum (modes.hpp), one byte.
using Mode = firmware::Mode;

// Ground-station commands on the wire: the firmware's own enum (modes.hpp),
// one byte; only kArm..kKill (1..5) are valid on the wire, kNone never is.
using Command = firmware::GroundCommandKind;

using Vec3Wire = std::array<double, 3>;
using Vec4Wire = std::array<double, 4>;

// Ground station -> leader, 100 Hz: the motion-capture sample of the whole
// system and the reference at the same instant. World frame (West-South-Up).
struct GroundToLeader {
    Vec3Wire mocap_position{};       // m, system CoM C
    double mocap_yaw = 0.0;          // rad
    hal::Nanoseconds mocap_age = 0;  // ns from the mocap sample to this send, >= 0
    bool mocap_valid = false;        // false: no fresh sample (tracking lost)
    Vec3Wire ref_position{};         // m
    Vec3Wire ref_velocity{};         // m/s
    Vec3Wire ref_acceleration{};     // m/s^2
    Vec3Wire ref_jerk{};             // m/s^3, zero where the trajectory does not give it
    double ref_yaw = 0.0;            // rad
    double ref_yaw_rate = 0.0;       // rad/s
};

// Ground station -> leader, on demand. The ground station repeats a command
// until the telemetry shows its effect; every repetition carries the same
// command_sequence, so the leader executes each command_sequence once (the
// header's sequence number differs per datagram and only orders datagrams).
struct GroundCommand {
    std::uint32_t command_sequence = 0;
    Command command = Command::kArm;
};

// Leader -> follower, 1 kHz: that follower's u_i = [f, tau_x, tau_y, tau_z]
// (eq. 27) in its own body frame. Sent as float32: a 24-bit significand keeps
// the relative error under 2^-24 = 6e-8, i.e. under 2e-6 N at a 26 N thrust
// limit, four orders of magnitude below what an ESC resolves (about 0.01 N
// for a 2000-step throttle), so nothing is lost and the 1 kHz datagram shrinks.
struct FollowerCommand {
    std::uint16_t target_id = 0;  // the follower this u_i is for
    std::array<double, 4> u{};    // N, N m, N m, N m; |u_k| <= FLT_MAX
    Mode leader_mode = Mode::kDisarmed;
    bool motors_enabled = false;  // false: motors stopped (u_i ignored)
    bool kill = false;            // stop the motors now, latch until disarmed
};

inline constexpr hal::Nanoseconds kNoCommandYet = -1;

// Upper ends of the ages and durations on the wire (PROTOCOL.md, Range
// column): every time a receiver does arithmetic with is at most seconds, so
// `now - age` cannot overflow whatever a peer sends. A motion-capture sample
// older than kMaxMocapAge is no fix at all (the ground station sends it as
// invalid); reported ages and latencies saturate at kMaxReportedAge; a pushed
// command timeout above kMaxPushedTimeout would let a follower obey a leader
// that has been silent for a minute (timeouts.command is tens of ms).
inline constexpr hal::Nanoseconds kMaxMocapAge = 10 * hal::kNanosecondsPerSecond;
inline constexpr hal::Nanoseconds kMaxReportedAge = 60 * hal::kNanosecondsPerSecond;
inline constexpr hal::Nanoseconds kMaxPushedTimeout = 60 * hal::kNanosecondsPerSecond;

// Follower -> leader, about 100 Hz: what the pre-arm checks and the failsafe
// logic need to know about that follower. Its protocol version and team hash
// also travel in every header.
struct FollowerHealth {
    Mode mode = Mode::kDisarmed;
    std::uint8_t protocol_version = kProtocolVersion;  // of the follower's firmware
    bool imu_healthy = false;
    bool mixer_saturated = false;
    hal::EscFault esc_fault = hal::EscFault::kNone;  // the follower's ESC driver's diagnosis
    std::uint32_t last_command_sequence = 0;         // header sequence of the last accepted command
    std::uint32_t commands_received = 0;             // accepted FollowerCommands since boot
    hal::Nanoseconds command_age = kNoCommandYet;    // ns since it, follower's clock; -1 = none
    // The revision of the FollowerParams it runs on (FollowerTunables::revision);
    // 0: its own boot values, never pushed (or a reboot since).
    std::uint32_t params_revision = 0;
    // Its end of the leader link (LinkReceiver counters): datagrams read and
    // not accepted, of those the unauthenticated and bad-MAC ones, and its
    // own failed sends.
    std::uint32_t link_dropped = 0;
    std::uint32_t link_unauthenticated = 0;
    std::uint32_t send_failures = 0;
    // The rotor esc_fault concerns: 1..4 the mixer's rotor 0..3; 0 none or the bus.
    std::uint8_t esc_rotor = 0;
};

// The BMI160's full scales as the drivers configure them (drivers/bmi160.hpp:
// +-2000 deg/s, +-16 g), rounded up: a sample beyond them is no measurement.
inline constexpr double kMaxInertialRate = 35.0;    // rad/s (2000 deg/s = 34.9 rad/s)
inline constexpr double kMaxInertialForce = 157.0;  // m/s^2 (16 g = 156.9 m/s^2)
// A sample older than this at send is not sent: the leader's standby lane
// would steer on it (the estimator's dt bound is 0.1 s, its rate loop
// tolerates some 30 ms; docs/robustness.md cause 5).
inline constexpr hal::Nanoseconds kMaxInertialAge = 100 * base::kNanosecondsPerMillisecond;

// Follower -> leader, 1 kHz (each follower tick with a fresh IMU sample):
// the follower's raw IMU sample, in ITS OWN body frame, as float32 (a 24-bit
// significand: 2e-6 rad/s at 35 rad/s, far below the BMI160's 1 mrad/s LSB
// at 2000 deg/s, and 1e-5 m/s^2 at 157 m/s^2 against its 4.8e-3 LSB). The
// leader turns it into system axes with that follower's R_i (eq. 21) and
// runs its standby attitude lane on it (leader_estimation.hpp).
struct FollowerInertial {
    std::array<double, 3> gyro{};   // rad/s, |.| <= kMaxInertialRate
    std::array<double, 3> accel{};  // m/s^2 specific force, |.| <= kMaxInertialForce
    // ns from the sample to this send, follower's clock, 0..kMaxInertialAge:
    // the header timestamp minus this is the sample's time on that clock.
    hal::Nanoseconds sample_age = 0;
    std::uint32_t sample_sequence = 0;  // the follower's IMU samples since boot, +1 per sample
    bool imu_healthy = false;           // as FollowerHealth's, at this tick
};

inline constexpr std::uint32_t kNeverHeardMs = 0xFFFFFFFFu;

struct FollowerLinkStatus {
    std::uint16_t id = 0;  // vehicle id (1..65535) of a used slot
    bool alive = false;
    std::uint32_t last_heard_age_ms = kNeverHeardMs;  // saturates below kNeverHeardMs
    hal::EscFault esc_fault = hal::EscFault::kNone;   // its last FollowerHealth's
    bool params_confirmed = false;       // alive and runs the leader's current FollowerParams
    std::uint32_t dropped = 0;           // the leader's end: read and not accepted
    std::uint32_t unauthenticated = 0;   // of those: unauthenticated or bad MAC
    std::uint32_t follower_dropped = 0;  // the follower's end, as its FollowerHealth reports
    std::uint32_t send_failures = 0;     // the leader's sends to it that failed
};

// The leader's link health: the receive counters of its ground-station link
// (LinkReceiver), its failed sends, and the load of its receive loops over
// all its links.
struct LinkCounterSummary {
    std::uint32_t accepted = 0;
    std::uint32_t duplicates = 0;
    std::uint32_t out_of_order = 0;
    std::uint32_t foreign = 0;
    std::uint32_t malformed = 0;
    std::uint32_t lost = 0;
    std::uint32_t send_failures = 0;
    // 1 kHz ticks in which a receive pass stopped at kMaxDatagramsPerDrain
    // (link_receiver.hpp): datagrams may have been left waiting for the next tick.
    std::uint32_t drain_bound_ticks = 0;
    // Datagrams the kernel dropped on the leader's receive sockets (receive
    // buffer full, SO_RXQ_OVFL); wraps at 2^32 like the other counters.
    std::uint32_t kernel_drops = 0;
    // The ground link's authentication and replay drops (LinkCounters).
    std::uint32_t stale = 0;
    std::uint32_t replayed = 0;
    std::uint32_t unauthenticated = 0;
    std::uint32_t bad_mac = 0;
    std::uint32_t strangers = 0;  // from another address, dropped by the socket
};

struct LoopTiming {
    std::uint64_t tick_count = 0;  // 1 kHz ticks since boot
    std::uint32_t deadline_misses = 0;
    hal::Nanoseconds max_lateness = 0;  // ns, worst wake-up lateness, >= 0
};

// Leader -> ground station, 10-100 Hz.
struct Telemetry {
    Mode mode = Mode::kDisarmed;
    Vec3Wire position{};              // m, estimated, world frame
    Vec3Wire velocity{};              // m/s
    Vec3Wire attitude{};              // roll, pitch, yaw of R (eq. 21), rad
    Vec3Wire position_error{};        // m, estimate minus reference
    std::uint8_t follower_count = 0;  // used slots of `followers`, 0..8
    std::uint8_t failures = 0;  // the leader's FailureBits (modes.hpp) of its last mode update
    // The attitude lanes (leader.hpp): the loop flies on the standby lane
    // (the first follower's IMU), and that lane is fit to take over.
    bool standby_lane = false;
    bool standby_ready = false;
    std::array<FollowerLinkStatus, kMaxFollowers> followers{};
    LinkCounterSummary links{};
    LoopTiming timing{};
    std::uint32_t param_revision = 0;  // the leader's tunables revision (1: the values at boot)
};

// airframe.idle_command's range (firmware/config/parameters.cpp), which the
// decoder checks FollowerParams::idle_command against.
inline constexpr double kMaxIdleCommand = 0.3;

// Leader -> follower, 10 Hz to a follower that has not confirmed the current
// revision (its FollowerHealth::params_revision differs), 1 Hz to one that
// has: the run-time tunables every follower runs on. A follower takes them
// at its next tick boundary, and only while its motors are off.
struct FollowerParams {
    std::uint16_t target_id = 0;           // the follower these are for
    std::uint32_t revision = 0;            // >= 1: the leader's FollowerTunables::revision
    hal::Nanoseconds command_timeout = 0;  // ns, > 0: timeouts.command
    double command_hold = 0.0;             // s, > 0: timeouts.command_hold
    double idle_command = 0.0;             // 0..kMaxIdleCommand: airframe.idle_command
};

inline constexpr int kParamValues = 4;                // values of the widest parameter
inline constexpr std::uint16_t kParamNameBytes = 32;  // "control.kp", NUL-padded

// Leader -> ground station, in the telemetry slot after a new tunables
// revision was applied: one accepted parameter change (each of the revision's
// changes in turn, three rounds in all).
struct ParamChanged {
    std::uint32_t revision = 0;                // >= 1: the revision it belongs to
    std::uint64_t tick = 0;                    // the leader tick from which it is in force
    std::uint8_t width = 1;                    // values used, 1..kParamValues
    std::array<char, kParamNameBytes> name{};  // printable ASCII, then NULs
    Vec4Wire old_value{};                      // unused elements 0
    Vec4Wire new_value{};
};

// The authentication fields between the payload and the MAC (PROTOCOL.md,
// "Auth fields"). They prove freshness without synchronised clocks: the
// sender echoes the receiver's session and the newest timestamp it accepted
// from the receiver, on the receiver's own clock (link_receiver.hpp).
struct AuthFields {
    std::uint64_t session = 0;       // the sender's session nonce (this boot), never 0
    std::uint64_t echo_session = 0;  // the receiver's session as the sender last heard it; 0 none
    hal::Nanoseconds echo_timestamp = 0;  // that receiver's newest header timestamp heard; 0 none
};

}  // namespace rigidlift::firmware::link
