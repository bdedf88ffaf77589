#include "firmware/config/parameters.hpp"

#include <cmath>
#include <cstring>
#include <sstream>

#include "control/attitude_loop.hpp"
#include "control/attitude_reference.hpp"
#include "control/position_loop.hpp"
#include "firmware/config/board_config.hpp"

namespace rigidlift::firmware {
namespace {

// PX4's quad-X in a z-up body frame (x forward, y left): 1 front-right CCW,
// 2 rear-left CCW, 3 front-left CW, 4 rear-right CW.
constexpr double kQuadXAzimuth[4] = {-M_PI / 4, 3 * M_PI / 4, M_PI / 4, -3 * M_PI / 4};
constexpr double kQuadXSpin[4] = {1.0, 1.0, -1.0, -1.0};

#define RL_FIELD(expr) [](BoardConfig& c) -> double* { return expr; }
// vehicleK.weight: w_K of eq. 22, in the K-th [[vehicle]] entry (the vehicle loader reads it).
#define RL_WEIGHT_ROW(k)                                                                      \
    {                                                                                         \
        "vehicle" #k, "weight", ParamShape::kVec4, "-", kAllocationWeight, true, 0, nullptr,  \
            ParamApply::kTick,                                                                \
            "w_" #k " of eq. 22 (thrust, roll, pitch, yaw torque) of the file's vehicle " #k  \
            ", in its [[vehicle]] entry; Table 2: 0.5, 10, 1, 1",                             \
            RL_FIELD(c.vehicles[k - 1].weight.data()), ParamGuard::kDisarmed, kWeightGuard, k \
    }

constexpr Range kPositive{0.0, 1e300, false, true};
constexpr const char* kWeightGuard =
    "K of eq. 27 and the bounded allocator are rebuilt for it, and its warm start with them";
constexpr Range kNonNegative{0.0, 1e300, true, true};
// Failsafe timeouts: judged once a 1 kHz tick, so below 1 ms a timeout cannot
// be told from 0; above 1 s the team flies on stale data for 100 mocap frames
// or 1000 commands before reacting (the defaults are 10-100 ms). Capped, every
// timeout converts to nanoseconds exactly (base::checkedNanoseconds).
constexpr Range kFailsafeTimeout{0.001, 1.0, true, true};

const ParamSpec kParams[] = {
    // Table 2 of the paper: required, no defaults.
    {"control", "w0", ParamShape::kScalar, "1/s", Range{0.001, 100.0, true, true}, true, 0, nullptr,
     ParamApply::kPositionStep,
     "ESO bandwidth w0 (eq. 9); Table 2: 1.5. Range: 1/w0 is the ESO's time constant (at most "
     "1000 s); the ESO runs at 100 Hz, so w0 T stays <= 1 up to 100 1/s",
     RL_FIELD(&c.gains.w0), ParamGuard::kDisarmed,
     "the ESO state was estimated with the old bandwidth: a new M in flight kicks the disturbance "
     "estimate"},
    {"control", "kp", ParamShape::kVec3, "N/m", kPositive, true, 0, nullptr,
     ParamApply::kPositionStep, "K_p of eq. 13, x y z; Table 2: 6.9, 5.56, 35",
     RL_FIELD(c.gains.kp.data()), ParamGuard::kAnytime, nullptr},
    {"control", "ki", ParamShape::kVec3, "N/(m s)", kPositive, true, 0, nullptr,
     ParamApply::kPositionStep, "K_i of eq. 13, x y z; Table 2: 0.492, 0.588, 2.8",
     RL_FIELD(c.gains.ki.data()), ParamGuard::kAnytime, nullptr},
    {"control", "kd", ParamShape::kVec3, "N s/m", kPositive, true, 0, nullptr,
     ParamApply::kPositionStep, "K_d of eq. 13, x y z; Table 2: 10.8, 7.87, 23.3",
     RL_FIELD(c.gains.kd.data()), ParamGuard::kAnytime, nullptr},
    {"control", "gamma", ParamShape::kScalar, "1/s", Range{1e-9, 1000.0, true, true}, true, 0,
     nullptr, ParamApply::kTick,
     "Gamma of the disturbance observer (eq. 16); Table 2: 0.0005. Range: 1/Gamma is its time "
     "constant (eqs. 17-18), finite from 1e-9; it runs at 1 kHz, so Gamma T stays <= 1 up to 1000",
     RL_FIELD(&c.gains.gamma), ParamGuard::kAnytime, nullptr},
    {"control", "takeoff_gamma", ParamShape::kScalar, "1/s", Range{0.0, 1000.0, true, true}, false,
     0.0, nullptr, ParamApply::kTick,
     "take-off observer (not in the paper): eq. 16 runs with this Gamma from each take-off "
     "command until takeoff_gamma_time after lift-off (the team 2 cm above where it rested), "
     "then with gamma from the torque it learned, so a CoM offset's torque, "
     "a step at lift-off, is held by the observer instead of by attitude error "
     "(docs/robustness.md, cause 8); 0 = off, gamma throughout (the paper). At most 1000 as gamma",
     RL_FIELD(&c.gains.takeoff_gamma), ParamGuard::kDisarmed,
     "it acts only around a take-off (from the command to seconds after lift-off): set on the "
     "ground, for the next take-off"},
    {"control", "takeoff_gamma_time", ParamShape::kScalar, "s",
     Range{0.0, control::kMaxTakeoffObserverTime, true, true}, false, 0.0, nullptr,
     ParamApply::kTick,
     "how long after lift-off eq. 16 still runs with takeoff_gamma (it unlearns what it learned "
     "against the ground); without a lift-off the window closes 30 s after the take-off "
     "command; 0 (or under half a tick) turns the whole window off. At most 30: a take-off, not "
     "a second Gamma for the flight",
     RL_FIELD(&c.gains.takeoff_gamma_time), ParamGuard::kDisarmed,
     "it acts only around a take-off (from the command to seconds after lift-off): set on the "
     "ground, for the next take-off"},
    {"control", "k_r", ParamShape::kScalar, "N m/rad", kPositive, true, 0, nullptr,
     ParamApply::kTick, "k_R of eq. 19; Table 2: 3.9", RL_FIELD(&c.gains.k_r), ParamGuard::kAnytime,
     nullptr},
    {"control", "k_omega", ParamShape::kScalar, "N m s/rad", kPositive, true, 0, nullptr,
     ParamApply::kTick, "k_Omega of eq. 19; Table 2: 1.3", RL_FIELD(&c.gains.k_omega),
     ParamGuard::kAnytime, nullptr},
    {"control", "attitude_axis_scale", ParamShape::kVec3, "-", Range{0.01, 100.0, true, true},
     false, 1.0, nullptr, ParamApply::kTick,
     "multiplies eq. 19's k_R e_R + k_Omega E_Omega on each body axis, x y z; default 1 1 1 "
     "(eq. 19 exactly). Scales the rate loop of an axis with a small moment of inertia (the "
     "paper's pair: "
     "pitch) down to what a link delay allows (docs/robustness.md, cause 5). Range: a ratio of "
     "1e4 between axes",
     RL_FIELD(c.gains.attitude_axis_scale.data()), ParamGuard::kAnytime, nullptr},
    {"control", "max_tilt", ParamShape::kScalar, "rad", Range{0.0, M_PI / 2, false, false}, true, 0,
     nullptr, ParamApply::kPositionStep,
     "largest tilt of R_d from the world z axis (eq. 15 is clamped to it)",
     RL_FIELD(&c.gains.max_tilt), ParamGuard::kAnytime, nullptr},
    {"control", "integral_limit", ParamShape::kScalar, "N", kNonNegative, true, 0, nullptr,
     ParamApply::kPositionStep,
     "clamp on each axis of K_i * integral in eq. 13 (anti-windup; the paper has none)",
     RL_FIELD(&c.gains.integral_limit), ParamGuard::kAnytime, nullptr},
    {"control", "max_force", ParamShape::kScalar, "N", kPositive, false, -1.0, nullptr,
     ParamApply::kPositionStep, "limit on |f_d|; default 90 % of n * max_thrust",
     RL_FIELD(&c.gains.max_force), ParamGuard::kAnytime, nullptr},
    {"control", "disturbance_limit", ParamShape::kScalar, "N", kPositive, false, -1.0, nullptr,
     ParamApply::kPositionStep,
     "clamp on each axis of m q3-hat, the ESO's disturbance estimate (it would otherwise learn the "
     "ground "
     "reaction before take-off); default 25 % of m g",
     RL_FIELD(&c.gains.disturbance_limit), ParamGuard::kAnytime, nullptr},
    {"control", "estimator_kp", ParamShape::kScalar, "1/s", kPositive, false, 1.0, nullptr,
     ParamApply::kTick, "attitude estimator: accelerometer/yaw correction gain",
     RL_FIELD(&c.gains.estimator_kp), ParamGuard::kAnytime, nullptr},
    {"control", "estimator_ki", ParamShape::kScalar, "1/s^2", kNonNegative, false, 0.02, nullptr,
     ParamApply::kTick, "attitude estimator: gyro-bias integral gain",
     RL_FIELD(&c.gains.estimator_ki), ParamGuard::kAnytime, nullptr},
    {"control", "accel_rejection", ParamShape::kScalar, "m/s^2", kPositive, false, 1.5, nullptr,
     ParamApply::kTick,
     "attitude estimator ignores the accelerometer when | |a| - g | exceeds this",
     RL_FIELD(&c.gains.accel_rejection), ParamGuard::kAnytime, nullptr},
    {"control", "accel_filter_w0", ParamShape::kScalar, "1/s", kNonNegative, false, 20.0, nullptr,
     ParamApply::kTick,
     "attitude estimator: bandwidth of the motion-capture acceleration estimate that compensates "
     "the "
     "accelerometer (a multirotor's accelerometer reads thrust, not gravity); 0 turns it off (the "
     "paper's IMU attitude)",
     RL_FIELD(&c.gains.accel_filter_w0), ParamGuard::kDisarmed,
     "the acceleration filter holds state at the old bandwidth: a new one in flight steps the "
     "attitude estimate"},
    {"control", "min_rotor_thrust", ParamShape::kScalar, "N", kNonNegative, false, -1.0, nullptr,
     ParamApply::kTick,
     "bounded allocator: least rotor thrust while airborne (an ESC restarts a stopped rotor "
     "slowly); below max_thrust / 4; default the thrust of airframe.idle_command",
     RL_FIELD(&c.gains.min_rotor_thrust), ParamGuard::kAnytime, nullptr},
    {"control", "accel_match", ParamShape::kVec3, "-", Range{0.0, 1.0, true, true}, false, 0.0,
     nullptr, ParamApply::kTick,
     "attitude estimator, per body axis x y z, each 0 or 1: 1 passes that axis of the "
     "accelerometer through the same filter as the motion-capture acceleration it is compared "
     "with (no lag between them: the body-y axis corrects roll, x pitch; docs/robustness.md), 0 "
     "compares the raw sample. Default 0 0 0: with no lag the pitch-only x axis of the paper's "
     "pair loses its only damping (cause 4)",
     RL_FIELD(c.gains.accel_match.data()), ParamGuard::kDisarmed,
     "switches the accelerometer path of the attitude estimator: in flight it steps the attitude "
     "estimate",
     0, true},  // a scalar before 2026-12-25 (docs/robustness.md, cause 9): 1 meant 1 1 1
    {"control", "eso_applied_force", ParamShape::kScalar, "-", Range{0.0, 1.0, true, true}, false,
     0.0, nullptr, ParamApply::kPositionStep,
     "position loop: 1 makes the ESO predict with the force the team applied (by the attitude "
     "estimate: on the paper's pair the unreachable body-x part of R^T f_d is dropped and x moves "
     "only as fast as the pitch loop; docs/robustness.md), 0 with f_d as eq. 9 (the paper); 0 or "
     "1",
     RL_FIELD(&c.gains.eso_applied_force), ParamGuard::kAnytime, nullptr},
    {"control", "reference_bandwidth", ParamShape::kScalar, "1/s", kNonNegative, false, 0.0,
     nullptr, ParamApply::kPositionStep,
     "reference shaper: a velocity step of the reference becomes a transient decaying at this "
     "rate (triple pole; smooth references pass unchanged); 0 = off, the paper's reference",
     RL_FIELD(&c.gains.reference_bandwidth), ParamGuard::kDisarmed,
     "the shaper holds the reference transient at the old rate: a new one in flight steps the "
     "reference"},
    {"control", "tilt_trim_rate", ParamShape::kScalar, "1/s",
     Range{0.0, control::kMaxTiltTrimRate, true, true}, false, 0.0, nullptr,
     ParamApply::kPositionStep,
     "tilt trim: the body-lateral force the allocation could not deliver (f = R^T f_d minus what "
     "the team made) is integrated at this rate into a tilt of R_d (at most 0.1 rad), so a "
     "steady attitude error, such as a CoM offset held by e_R, is flown as tilt; only body axes "
     "no pure force reaches (body x on the paper's pair); 0 = off, the paper's R_d (eq. 15); set "
     "to 0 in flight it holds the trim it has until the next take-off. At most 5: an integral "
     "around the attitude loop, below Table 2's slowest pitch root (6.6 1/s)",
     RL_FIELD(&c.gains.tilt_trim_rate), ParamGuard::kAnytime, nullptr},
    {"control", "ground_tilt_limit", ParamShape::kScalar, "rad",
     Range{0.0, control::kMaxGroundTilt, true, true}, false, 0.0, nullptr,
     ParamApply::kPositionStep,
     "level take-off (not in the paper): at each take-off the ESO's horizontal disturbance starts "
     "where f_d points along the tilt the attitude estimate reads on the ground, on the body axes "
     "with a body-lateral force channel (the paper's pair: y), up to this angle, so R_d starts at "
     "the attitude the team sits at; on level ground that tilt is the estimate's own offset (the "
     "leader IMU's mounting error), which otherwise becomes body-lateral force at lift-off "
     "(docs/robustness.md, cause 10). Assumes level ground: a slope is flown off as a "
     "disturbance at w0. 0 = off, q3-hat starts at 0 (the paper). At most 0.1 (5.7 deg): beyond "
     "it the reading is a slope or a wrong mounting in the team file",
     RL_FIELD(&c.gains.ground_tilt_limit), ParamGuard::kDisarmed,
     "it acts only at a take-off command: set on the ground, for the next take-off"},
    // The X airframe.
    {"airframe", "arm_length", ParamShape::kScalar, "m", kPositive, true, 0, nullptr,
     ParamApply::kBoot, "vehicle centre to each rotor axis", RL_FIELD(&c.rotors.arm_length),
     ParamGuard::kAnytime, nullptr},
    {"airframe", "yaw_moment_per_thrust", ParamShape::kScalar, "m", kPositive, true, 0, nullptr,
     ParamApply::kBoot, "rotor reaction torque per newton of its thrust",
     RL_FIELD(&c.rotors.yaw_moment_per_thrust), ParamGuard::kAnytime, nullptr},
    {"airframe", "thrust_model_factor", ParamShape::kScalar, "-", Range{0.0, 1.0, true, true}, true,
     0, nullptr, ParamApply::kBoot,
     "k of rotor thrust = (max_thrust/4)((1-k)c + k c^2) (PX4 THR_MDL_FAC)",
     RL_FIELD(&c.rotors.thrust_model_factor), ParamGuard::kAnytime, nullptr},
    {"airframe", "rotor_azimuth", ParamShape::kVec4, "rad", Range{-M_PI, M_PI, true, true}, false,
     0, kQuadXAzimuth, ParamApply::kBoot,
     "rotors 1-4: angle from body +x, counter-clockwise; default PX4 quad-X (-45, 135, 45, -135 "
     "deg)",
     RL_FIELD(c.rotors.rotor_azimuth.data()), ParamGuard::kAnytime, nullptr},
    {"airframe", "rotor_spin", ParamShape::kVec4, "-", Range{-1.0, 1.0, true, true}, false, 0,
     kQuadXSpin, ParamApply::kBoot,
     "rotors 1-4: +1 counter-clockwise seen from above, -1 clockwise; default 1, 1, -1, -1",
     RL_FIELD(c.rotors.rotor_spin.data()), ParamGuard::kAnytime, nullptr},
    {"airframe", "idle_command", ParamShape::kScalar, "-", Range{0.0, 0.3, true, true}, false, 0.05,
     nullptr, ParamApply::kTick, "normalised rotor command while armed on the ground",
     RL_FIELD(&c.rotors.idle_command), ParamGuard::kDisarmed,
     "pushed to every follower, which must confirm it before the team arms"},
    // Timeouts and failsafe timing.
    {"timeouts", "mocap", ParamShape::kScalar, "s", kFailsafeTimeout, false, 0.1, nullptr,
     ParamApply::kTick,
     "leader: motion capture older than this is lost (10 frames at 100 Hz); 1 ms (a tick) to 1 s "
     "(100 frames)",
     RL_FIELD(&c.timeouts.mocap), ParamGuard::kDisarmed,
     "a failsafe timing changed in flight could trigger or mask a failsafe at once"},
    {"timeouts", "imu", ParamShape::kScalar, "s", kFailsafeTimeout, false, 0.01, nullptr,
     ParamApply::kBoot,
     "an IMU that delivers no sample for this long is unhealthy (10 samples at 1 kHz); 1 ms to 1 "
     "s (1000 samples: the attitude loop flies blind beyond)",
     RL_FIELD(&c.timeouts.imu), ParamGuard::kAnytime, nullptr},
    {"timeouts", "follower", ParamShape::kScalar, "s", kFailsafeTimeout, false, 0.1, nullptr,
     ParamApply::kTick,
     "leader: a follower whose health reports stop this long is lost; 1 ms to 1 s (1000 "
     "unanswered commands)",
     RL_FIELD(&c.timeouts.follower), ParamGuard::kDisarmed,
     "a failsafe timing changed in flight could trigger or mask a failsafe at once"},
    {"timeouts", "command", ParamShape::kScalar, "s", kFailsafeTimeout, false, 0.02, nullptr,
     ParamApply::kTick,
     "follower: leader commands older than this are lost (20 ticks at 1 kHz); 1 ms to 1 s (1000 "
     "ticks on one stale command)",
     RL_FIELD(&c.timeouts.command), ParamGuard::kDisarmed,
     "pushed to every follower, which must confirm it before the team arms"},
    {"timeouts", "command_hold", ParamShape::kScalar, "s", Range{0.001, 60.0, true, true}, false,
     2.0, nullptr, ParamApply::kTick,
     "follower: after losing commands it ramps its thrust down over this time, torques zero, then "
     "stops; 1 ms (a tick: the ramp divides by it) to 60 s (a longer ramp with zero torques is a "
     "flyaway, not a failsafe)",
     RL_FIELD(&c.timeouts.command_hold), ParamGuard::kDisarmed,
     "pushed to every follower, which must confirm it before the team arms"},
    {"timeouts", "land_speed", ParamShape::kScalar, "m/s", Range{0.05, 2.0, true, true}, false, 0.3,
     nullptr, ParamApply::kPositionStep, "descent speed of a landing (commanded or failsafe)",
     RL_FIELD(&c.timeouts.land_speed), ParamGuard::kDisarmed,
     "a descent's reference is its start minus the distance its speed profile (0.5 m/s^2 up to "
     "this speed) has covered: a new speed during a landing steps it"},
    {"timeouts", "shutdown_landing", ParamShape::kScalar, "s", Range{0.001, 600.0, true, true},
     false, 10.0, nullptr, ParamApply::kBoot,
     "after SIGTERM in flight: longest wait for touch-down before exiting; at most 600 s (30 m "
     "at the slowest land_speed, 0.05 m/s)",
     RL_FIELD(&c.timeouts.shutdown_landing), ParamGuard::kAnytime, nullptr},
    // The allocation's weights (eq. 22), one row per vehicle of the file.
    RL_WEIGHT_ROW(1),
    RL_WEIGHT_ROW(2),
    RL_WEIGHT_ROW(3),
    RL_WEIGHT_ROW(4),
    RL_WEIGHT_ROW(5),
    RL_WEIGHT_ROW(6),
    RL_WEIGHT_ROW(7),
    RL_WEIGHT_ROW(8),
    // The board's logs.
    {"log", "attitude_rate", ParamShape::kScalar, "Hz", Range{1.0, 1000.0, true, true}, false,
     1000.0, nullptr, ParamApply::kTick,
     "rigidlift-fw --log: attitude.csv rows a second (1000: every tick); must divide 1000",
     RL_FIELD(&c.log.attitude_rate), ParamGuard::kAnytime, nullptr},
};

#undef RL_WEIGHT_ROW
#undef RL_FIELD

int widthOf(ParamShape shape) {
    return paramWidth(shape);
}

}  // namespace

int paramWidth(ParamShape shape) noexcept {
    return shape == ParamShape::kScalar ? 1 : shape == ParamShape::kVec3 ? 3 : 4;
}

bool paramApplies(const ParamSpec& spec, const BoardConfig& config) noexcept {
    return spec.vehicle == 0 || spec.vehicle <= config.vehicle_count;
}

const char* paramApplyName(ParamApply apply) noexcept {
    switch (apply) {
        case ParamApply::kBoot:
            return "boot";
        case ParamApply::kPositionStep:
            return "next 100 Hz step";
        case ParamApply::kTick:
            return "next tick";
    }
    return "?";
}

const ParamSpec* findParameter(std::string_view name) noexcept {
    for (const ParamSpec& p : kParams) {
        const std::size_t table_length = std::strlen(p.table);
        if (name.size() == table_length + 1 + std::strlen(p.key) &&
            name.compare(0, table_length, p.table) == 0 && name[table_length] == '.' &&
            name.substr(table_length + 1) == p.key)
            return &p;
    }
    return nullptr;
}

std::span<const ParamSpec> parameterTable() noexcept {
    return kParams;
}

void readParameters(TomlFields& fields, const char* table_name, BoardConfig& config) {
    for (const ParamSpec& p : kParams) {
        if (p.vehicle != 0 || std::strcmp(p.table, table_name) != 0) continue;
        double* target = p.field(config);
        const int n = widthOf(p.shape);
        const bool present = fields.has(p.key);
        if (!present && p.required) {
            fields.number(
                p.key);  // throws "missing required key" with the location and a typo hint
        }
        if (!present) {
            for (int k = 0; k < n; ++k)
                target[k] = p.default_vector ? p.default_vector[k] : p.default_value;
            continue;
        }
        if (p.shape == ParamShape::kScalar) {
            target[0] = fields.number(p.key, p.range);
        } else if (p.shape == ParamShape::kVec3 && p.scalar_on_every_element &&
                   fields.hasNumber(p.key)) {
            const double v = fields.number(p.key, p.range);
            for (int k = 0; k < 3; ++k) target[k] = v;
        } else if (p.shape == ParamShape::kVec3) {
            const control::Vec3 v = fields.vector<3>(p.key, p.range);
            for (int k = 0; k < 3; ++k) target[k] = v(k);
        } else {
            const control::Vec4 v = fields.vector<4>(p.key, p.range);
            for (int k = 0; k < 4; ++k) target[k] = v(k);
        }
    }
}

std::string parameterReferenceMarkdown() {
    std::ostringstream s;
    s << "| key | unit | range | default | takes effect | refused while armed | meaning "
         "|\n|---|---|---|---|---|---|---|\n";
    for (const ParamSpec& p : kParams) {
        s << "| `" << p.table << "." << p.key << "` | " << p.unit << " | "
          << p.range.describe().substr(std::strlen("must be in ")) << " | ";
        if (p.required) {
            s << "required";
        } else if (p.default_vector) {
            for (int k = 0; k < widthOf(p.shape); ++k) s << (k ? ", " : "") << p.default_vector[k];
        } else if (p.default_value < 0) {
            s << "see meaning";
        } else {
            s << p.default_value;
        }
        s << " | " << paramApplyName(p.apply) << " | "
          << (p.guard == ParamGuard::kDisarmed ? std::string("yes: ") + p.guard_reason : "no")
          << " | " << p.description << " |\n";
    }
    return s.str();
}

}  // namespace rigidlift::firmware
