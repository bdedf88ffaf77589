#include "firmware/sil/sim_overrides.hpp"

#include <algorithm>
#include <cmath>

namespace rigidlift::firmware::sil {
namespace {

using P = hal::host::SimParams;
constexpr Range kPos{0.0, 1e300, false, true};
constexpr Range kNonNeg{0.0, 1e300, true, true};
constexpr Range kProbability{0.0, 1.0, true, true};
// Latencies and jitters: the team's failsafe timeouts are at most 1 s
// (timeouts.*), so 10 s is already a link or capture system that never
// delivers in time, and every time plus it stays exact in nanoseconds.
constexpr Range kDelay{0.0, 10.0, true, true};
constexpr const char* kSubsteps = "physics_substeps";

const SimParamSpec kSimParams[] = {
    {"physics_step", "s", Range{1e-5, 0.001, true, true}, &P::physics_step,
     "world integration step (<= the 1 kHz tick)"},
    {"motor_time_constant", "s", Range{0.0, 1.0, true, true}, &P::motor_time_constant,
     "first-order lag of each rotor's thrust (tens of ms; 1 s is a rotor that cannot fly)"},
    {"crash_touchdown_speed", "m/s", kPos, &P::crash_touchdown_speed,
     "touching down faster is a crash"},
    {"crash_tilt", "rad", Range{0.0, M_PI, false, true}, &P::crash_tilt,
     "touching down more tilted is a crash"},
    {"ground_roll", "rad", Range{-0.2, 0.2, true, true}, &P::ground_roll,
     "the take-off spot's slope: roll of the ground about world x (11 deg at most)"},
    {"ground_pitch", "rad", Range{-0.2, 0.2, true, true}, &P::ground_pitch,
     "the take-off spot's slope: pitch of the ground about world y"},
    {"mass_error", "-", Range{-0.5, 0.5, true, true}, &P::mass_error,
     "true masses and inertias relative to nominal"},
    {"com_error", "m", Range{0.0, 0.5, true, true}, &P::com_error,
     "true total CoM off the nominal one"},
    {"mounting_error", "rad", Range{0.0, 0.5, true, true}, &P::mounting_error,
     "true mounting angles off nominal, each"},
    {"follower_latency", "s", kDelay, &P::follower_latency, "leader <-> follower link latency"},
    {"follower_jitter", "s", kDelay, &P::follower_jitter, "uniform +- jitter on it"},
    {"follower_loss", "-", kProbability, &P::follower_loss,
     "probability a leader <-> follower datagram is lost"},
    {"ground_latency", "s", kDelay, &P::ground_latency, "ground station <-> leader link latency"},
    {"ground_jitter", "s", kDelay, &P::ground_jitter, "uniform +- jitter on it"},
    {"ground_loss", "-", kProbability, &P::ground_loss,
     "probability a ground <-> leader datagram is lost"},
    {"mocap_rate", "Hz", Range{1.0, 1000.0, true, true}, &P::mocap_rate,
     "motion-capture frame rate"},
    {"mocap_latency", "s", kDelay, &P::mocap_latency, "motion-capture latency"},
    {"mocap_position_noise", "m", kNonNeg, &P::mocap_position_noise,
     "1-sigma position noise per axis"},
    {"mocap_yaw_noise", "rad", kNonNeg, &P::mocap_yaw_noise, "1-sigma yaw noise"},
    {"gyro_noise_density", "rad/s/sqrt(Hz)", kNonNeg, &P::gyro_noise_density,
     "gyro white noise (BMI160: 0.007 deg/s/sqrt(Hz))"},
    {"accel_noise_density", "m/s^2/sqrt(Hz)", kNonNeg, &P::accel_noise_density,
     "accelerometer white noise (BMI160: 180 ug/sqrt(Hz))"},
    {"gyro_bias", "rad/s", kNonNeg, &P::gyro_bias, "constant gyro bias per axis, random sign"},
};
// An integer switch, not a number: 1 the ESC models hold the last throttle
// when RawCommand stops, 0 they stop after esc.command_timeout.
constexpr const char* kEscHold = "esc_hold_on_timeout";

}  // namespace

std::span<const SimParamSpec> simParameterTable() noexcept {
    return kSimParams;
}

void applySimOverrides(TomlFields& sim, hal::host::SimParams& params) {
    for (const SimParamSpec& s : kSimParams) {
        if (sim.has(s.key)) params.*(s.field) = sim.number(s.key, s.range);
    }
    if (sim.has(kEscHold))
        params.esc_hold_on_timeout = static_cast<double>(sim.integer(kEscHold, 0, 1));
    if (sim.has(kSubsteps))
        params.physics_substeps = static_cast<int>(sim.integer(kSubsteps, 1, 100));
}

void applySimSetting(const std::string& setting, hal::host::SimParams& params) {
    const std::string option = "--set " + setting;
    const std::string prefix = "sim.";
    const std::size_t eq = setting.find('=');
    if (setting.compare(0, prefix.size(), prefix) != 0 || eq == std::string::npos)
        throw ConfigError(option, "", "expected sim.KEY=VALUE");
    const std::string key = setting.substr(prefix.size(), eq - prefix.size());
    const std::string value = setting.substr(eq + 1);
    bool known = key == kSubsteps || key == kEscHold;
    std::string keys = std::string(kSubsteps) + ", " + kEscHold;
    for (const SimParamSpec& s : kSimParams) {
        known = known || key == s.key;
        keys += std::string(", ") + s.key;
    }
    if (!known) throw ConfigError(option, "sim." + key, "unknown key (the keys: " + keys + ")");
    // One TOML value on one line: nothing can smuggle in a second key.
    const bool one_line = std::none_of(value.begin(), value.end(),
                                       [](char c) { return c == '\n' || c == '\r' || c == '#'; });
    const ConfigError not_a_number(option, "sim." + key, "'" + value + "' is not a number");
    if (value.empty() || !one_line) throw not_a_number;
    toml::table table;
    try {
        table = parseTomlText(key + " = " + value, option);
    } catch (const ConfigError&) {
        throw not_a_number;
    }
    TomlFields sim(table, option, "sim");
    try {
        applySimOverrides(sim, params);
        sim.finish();
    } catch (const ConfigError& e) {
        throw ConfigError(option, e.key(), e.reason());  // without the snippet's line:column
    }
}

}  // namespace rigidlift::firmware::sil
