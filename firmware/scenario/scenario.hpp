// A scenario file (board/scenarios/*.toml, schema 1) as the operator reads
// it: start pose, setpoints, events, disturbances. The world's parameters (its
// [sim] table) are the simulator's: firmware/sil/scenario.hpp adds them, so
// the ground station (rigidlift-gcs), which plays the operator, carries no
// simulator code. See the README.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "control/trajectory.hpp"

namespace rigidlift::firmware {
class TomlFields;
}

namespace rigidlift::firmware::scenario {

// The longest scenario (24 h): every time of a file (event, setpoint,
// disturbance, a fault's duration) is at most this, so any sum of two stays
// exact in nanoseconds.
inline constexpr double kMaxScenarioDuration = 24 * 3600.0;  // s

enum class EventKind {
    kArm,
    kTakeoff,
    kLand,
    kDisarm,
    kKill,
    kMocapDropout,      // motion capture delivers nothing for `duration`
    kFollowerLinkLoss,  // leader <-> follower `vehicle` link down for `duration`
    kGroundLinkLoss,    // ground station <-> leader link down for `duration`
    kImuFault,          // vehicle `vehicle`'s IMU stops delivering for `duration`
    kImuStuck,          // vehicle `vehicle`'s IMU data frozen at its last values for `duration`
    kEscSilent,    // vehicle `vehicle`'s ESC of rotor `rotor` silent (and stopped) for `duration`
    kRotorThrust,  // vehicle `vehicle`'s rotor `rotor` gives `scale` of its thrust for `duration`
};

struct ScenarioEvent {
    double t = 0.0;
    EventKind kind = EventKind::kLand;
    double duration = 0.0;
    int vehicle = 0;     // vehicle id, for per-vehicle faults
    int rotor = -1;      // 0-based rotor (the file's `rotor` 1..4, the mixer's order), rotor faults
    double scale = 1.0;  // rotor_thrust: the fraction of its thrust the rotor delivers
};

// A line typed into the leader's console at time t (the lockstep simulator
// feeds them; the live SIL's console is a real pseudo-terminal instead).
struct ConsoleLine {
    double t = 0.0;
    std::string line;  // printable ASCII, at most 256 characters
};

struct Disturbance {
    double from = 0.0, to = 0.0;
    control::Vec3 force = control::Vec3::Zero();   // N, world frame
    control::Vec3 torque = control::Vec3::Zero();  // N m, system body frame
};

struct Scenario {
    std::string file;
    std::string name;
    double duration = 0.0;
    std::uint64_t seed = 1;
    control::Vec3 start_position = control::Vec3::Zero();
    double start_yaw = 0.0;
    std::vector<control::Setpoint> setpoints;
    std::vector<Disturbance> disturbances;
    std::vector<ScenarioEvent> events;  // by time, operator commands and world faults alike
    std::vector<ConsoleLine> console;   // by time
    bool auto_takeoff = true;  // the ground station sends take-off as soon as the team is armed
};

const char* eventKindName(EventKind kind) noexcept;

// The ground station's reference for `scenario`: its setpoints from its start
// pose, with each velocity corner blended over `corner_blend` seconds either
// side (the team file's [reference] corner_blend; 0: the setpoints exactly).
// Setpoints beyond control::kMaxSetpoints were refused by the loader.
control::Trajectory scenarioTrajectory(const Scenario& scenario, double corner_blend) noexcept;

// Reads the file's [sim] table (the world's parameters) and rejects its
// unknown keys; without one the table is accepted unread, for the world
// that is simulated elsewhere (the live SIL's rigidlift-sim --serve checks it).
using SimTableReader = std::function<void(TomlFields& sim)>;

// Throws ConfigError naming file, key and reason. `vehicle_ids` are the
// board's ids, so per-vehicle events can be checked against the team.
Scenario loadScenario(const std::string& path, const std::vector<int>& vehicle_ids,
                      const SimTableReader& sim = {});
Scenario parseScenario(const std::string& text, const std::string& source_name,
                       const std::vector<int>& vehicle_ids, const SimTableReader& sim = {});

}  // namespace rigidlift::firmware::scenario
