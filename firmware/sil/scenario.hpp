// A software-in-the-loop scenario (board/scenarios/*.toml, schema 1): start
// pose, setpoints, world overrides, disturbances and events. See the README.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "control/trajectory.hpp"
#include "hal/host/world.hpp"

namespace rigidlift::firmware::sil {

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
};

struct ScenarioEvent {
    double t = 0.0;
    EventKind kind = EventKind::kLand;
    double duration = 0.0;
    int vehicle = 0;  // vehicle id, for per-vehicle faults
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
    std::vector<ScenarioEvent> events;
    hal::host::SimParams sim;  // world defaults with the file's [sim] overrides applied
    bool auto_takeoff = true;  // the ground station sends take-off as soon as the team is armed
};

const char* eventKindName(EventKind kind) noexcept;

// Throws ConfigError naming file, key and reason. `vehicle_ids` are the
// board's ids, so per-vehicle events can be checked against the team.
Scenario loadScenario(const std::string& path, const std::vector<int>& vehicle_ids);
Scenario parseScenario(const std::string& text, const std::string& source_name,
                       const std::vector<int>& vehicle_ids);

}  // namespace rigidlift::firmware::sil
