// The team file (board/*.toml, schema 1): one file describes the whole team.
// Loading validates every key; see the README's board reference.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "control/allocation.hpp"
#include "control/team_controller.hpp"
#include "control/team_model.hpp"
#include "firmware/config/device_config.hpp"
#include "firmware/config/mocap_config.hpp"
#include "firmware/config/network_config.hpp"
#include "firmware/config/parameters.hpp"
#include "firmware/config/reference_config.hpp"
#include "firmware/flight_params.hpp"  // Role

namespace rigidlift::firmware {

inline constexpr std::int64_t kBoardSchema = 1;

// control.allocator: "paper" | "bounded" (control/team_controller.hpp).
using control::AllocatorKind;

struct VehicleEntry {
    int id = 0;  // unique positive integer
    Role role = Role::kFollower;
    control::Vec3 position = control::Vec3::Zero();  // CoM in the design frame, m
    control::Vec3 attitude = control::Vec3::Zero();  // roll, pitch, yaw of R_i, rad (eq. 21)
    control::Vec4 weight = control::Vec4::Ones();    // diagonal of w_i (eq. 22)
};

// [console]: the leader's serial console (rigidlift-fw --console).
struct ConsoleConfig {
    int baud = 115200;                   // a serial device's rate (8N1, no flow control)
    bool allow_flight_commands = false;  // arm, disarm and kill from the console
};

struct BoardConfig {
    std::string file;  // where it was loaded from, for messages
    std::string name;
    control::TeamDescription team;  // physics, for control/
    control::AllocationParams allocation;
    AllocatorKind allocator = AllocatorKind::kBounded;
    ControlGains gains;         // [control], Table 2 and the loops' limits
    RotorLayout rotors;         // [airframe], the X layout for the mixer
    Timeouts timeouts;          // [timeouts]
    LogParams log;              // [log]
    NetworkConfig network;      // [network] and each vehicle's address
    RealtimeConfig realtime;    // [realtime]
    MocapConfig mocap;          // [mocap], how the ground station maps the tracked body
    ReferenceConfig reference;  // [reference], how the ground station streams the scenario
    DeviceConfig devices;       // [imu] and [esc], the board's devices
    ConsoleConfig console;      // [console]
    std::string text;           // the file's bytes, for the team-file hash the links carry
    std::array<VehicleEntry, control::kMaxVehicles> vehicles{};  // file order
    int vehicle_count = 0;
    int leader_index = 0;  // index into vehicles of the one leader

    const VehicleEntry* findVehicle(int id) const;
};

// Parse a team file. Throws ConfigError naming file, key and reason.
BoardConfig loadBoardConfig(const std::string& path);
// Same, from text already in memory; `source_name` stands in for the file name.
BoardConfig parseBoardConfig(std::string_view text, const std::string& source_name);

// The stacked diagonal of W (eq. 22) in file order, for control::computeAllocation.
control::InputVector allocationWeights(const BoardConfig& config);
// The thrust of one rotor at a normalised command c (the board's thrust model).
double rotorThrustAt(const BoardConfig& config, double command);

}  // namespace rigidlift::firmware
