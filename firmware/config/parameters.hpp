// Every tunable numeric parameter of a team file, declared once (Betaflight's
// settings-table idea): table, key, unit, range, default (or required), what it
// means and when a change takes effect. The board loader, the README's
// reference and (later) the console's get/set/save are driven from this table.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "control/math.hpp"
#include "firmware/config/toml_fields.hpp"

namespace rigidlift::firmware {

struct BoardConfig;

// The numbers of Table 2 and the loops around them.
struct ControlGains {
    double w0 = 0.0;                           // ESO bandwidth, eq. 9
    control::Vec3 kp = control::Vec3::Zero();  // eq. 13
    control::Vec3 ki = control::Vec3::Zero();
    control::Vec3 kd = control::Vec3::Zero();
    double gamma = 0.0;               // Gamma, eq. 16
    double takeoff_gamma = 0.0;       // 1/s: eq. 16's Gamma for a window after take-off (0: off)
    double takeoff_gamma_time = 0.0;  // s: that window
    double k_r = 0.0;                 // eq. 19
    double k_omega = 0.0;             // eq. 19
    control::Vec3 attitude_axis_scale = control::Vec3::Ones();  // eq. 19's feedback per body axis
    double max_tilt = 0.0;           // rad, limit on R_d's tilt from the world z axis
    double integral_limit = 0.0;     // N, clamp on K_i * integral in eq. 13 (anti-windup)
    double max_force = 0.0;          // N, limit on |f_d|
    double disturbance_limit = 0.0;  // N, clamp on each axis of m q3-hat (the ESO's disturbance)
    double estimator_kp = 0.0;  // attitude estimator: accelerometer correction gain, rad/s per rad
    double estimator_ki = 0.0;  // attitude estimator: gyro-bias integral gain
    double accel_rejection = 0.0;   // m/s^2: accelerometer ignored when | |a| - g | exceeds this
    double accel_filter_w0 = 0.0;   // 1/s: bandwidth of the mocap acceleration estimate (0: none,
                                    // the paper's IMU attitude)
    double min_rotor_thrust = 0.0;  // N: the bounded allocator's t_min while airborne
    // Per system body axis x y z, 0 or 1: 1 compares that axis of the accelerometer
    // delay-matched to the mocap acceleration (0 0 0: the raw sample on every axis).
    control::Vec3 accel_match = control::Vec3::Zero();
    double eso_applied_force = 0.0;  // 1: the ESO predicts with the applied force, not f_d (eq. 9)
    double reference_bandwidth = 0.0;  // 1/s: reference shaper (0: off, the paper's reference)
    double tilt_trim_rate = 0.0;  // 1/s: undeliverable body-lateral force into R_d's tilt (0: off)
    double ground_tilt_limit = 0.0;  // rad: the ESO starts at the ground estimate's tilt (0: off)
};

// The X airframe of each (identical) quadrotor, for its mixer.
struct RotorLayout {
    double arm_length = 0.0;             // m, vehicle centre to rotor axis
    double yaw_moment_per_thrust = 0.0;  // m, rotor reaction torque per newton of thrust
    double thrust_model_factor = 0.0;    // PX4 THR_MDL_FAC: T = (Tmax/4)((1-k)c + k c^2)
    control::Vec4 rotor_azimuth =
        control::Vec4::Zero();  // rad from body +x, counter-clockwise (z up)
    control::Vec4 rotor_spin =
        control::Vec4::Zero();  // +1 counter-clockwise seen from above, -1 clockwise
    double idle_command = 0.0;  // normalised command of every rotor while armed on the ground
};

// Health and failsafe timing, judged by each receiver's own clock.
struct Timeouts {
    double mocap = 0.0;     // s: leader, motion capture older than this is lost
    double imu = 0.0;       // s: an IMU silent for this long is unhealthy
    double follower = 0.0;  // s: leader, a follower not heard from for this long is lost
    double command = 0.0;   // s: follower, leader commands older than this are lost
    double command_hold =
        0.0;  // s: follower, after the timeout it descends for this long, then stops
    double land_speed = 0.0;        // m/s: descent speed of a commanded landing
    double shutdown_landing = 0.0;  // s: after SIGTERM, the longest wait for touch-down before exit
};

// [log]: the board's logs (rigidlift-fw --log).
struct LogParams {
    double attitude_rate = 0.0;  // Hz: attitude.csv rows a second (a divisor of 1000)
};

// eq. 22's weights divide A's columns (W^-1 A^T) and only matter relative to
// each other: [1e-3, 1e3] spans a ratio of 1e6, far beyond any tuning (Table 2
// spans 20), and keeps W^-1 and G = A W^-1 A^T far from denormals and overflow.
inline constexpr Range kAllocationWeight{1e-3, 1e3, true, true};
// delta of eq. 27: the damped branch inverts G + delta I, and G of a team that
// cannot push sideways (the paper's pair) has zero eigenvalues, so u carries
// 1/delta times their round-off (~1e-16 of G's largest): from 1e-12 that stays
// below 1e-4 N per newton of wrench (1e-320 made the allocation NaN). At most
// 1e-2: eq. 32 drops delta against G's other eigenvalues (n/w_1 ... >= 0.2 for
// Table 2's weights), an error of at most 5 % there.
inline constexpr Range kAllocationDelta{1e-12, 1e-2, true, true};

enum class ParamShape { kScalar, kVec3, kVec4 };

// When a change made at run time (the console, an overlay at boot) takes effect.
enum class ParamApply {
    kBoot,          // read once at boot: not settable at run time
    kPositionStep,  // from the next 100 Hz position-loop step
    kTick,          // from the next 1 kHz tick
};
// When a run-time change is refused (ParamSpec::guard_reason says why).
enum class ParamGuard {
    kAnytime,   // on the ground or in flight
    kDisarmed,  // refused while armed or airborne
};

const char* paramApplyName(ParamApply apply) noexcept;
int paramWidth(ParamShape shape) noexcept;

struct ParamSpec {
    const char* table;  // "control", "airframe", "timeouts"
    const char* key;
    ParamShape shape;
    const char* unit;
    Range range;
    bool required;
    double default_value;  // used when !required and the key is absent (every element for vectors)
    const double* default_vector;  // element defaults for vectors, or nullptr
    ParamApply apply;
    const char* description;
    double* (*field)(BoardConfig&);  // where the value lives
    ParamGuard guard;
    const char* guard_reason;  // why it is refused while armed, or nullptr
    // 0: the team's. k >= 1: the k-th [[vehicle]] of the file (its entry holds
    // the key; the vehicle loader reads it, and a team of fewer vehicles has none).
    int vehicle = 0;
    // A vector key that was once a scalar: a team file or a saved overlay
    // written then holds one number, read as that value on every element, so
    // an upgrade keeps its meaning (and an overlay is not thrown away).
    bool scalar_on_every_element = false;

    bool tunable() const noexcept { return apply != ParamApply::kBoot; }
    const double* value(const BoardConfig& config) const noexcept {
        return field(const_cast<BoardConfig&>(config));
    }
};

std::span<const ParamSpec> parameterTable() noexcept;
// The parameter exists in `config`: a team-wide one, or one of a vehicle it has.
bool paramApplies(const ParamSpec& spec, const BoardConfig& config) noexcept;
// The spec of "table.key", or nullptr.
const ParamSpec* findParameter(std::string_view name) noexcept;

// Reads every parameter of `table_name` from `fields` into `config`.
void readParameters(TomlFields& fields, const char* table_name, BoardConfig& config);

// The reference table in Markdown (README), generated from parameterTable().
std::string parameterReferenceMarkdown();

}  // namespace rigidlift::firmware
