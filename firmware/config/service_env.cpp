#include "firmware/config/service_env.hpp"

#include <cmath>
#include <fstream>

#include "firmware/config/config_error.hpp"

namespace rigidlift::firmware {

int readVehicleIdFile(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw ConfigError(path, "vehicle-id", "cannot open the vehicle-id file");
    long long id = 0;
    std::string rest;
    if (!(in >> id) || (in >> rest) || id < 1 || id > 65535) {
        throw ConfigError(path, "vehicle-id",
                          "must hold one integer 1..65535 (the vehicle's id in the team file)");
    }
    return static_cast<int>(id);
}

namespace {

// The loader bounds the interface name's length, not its characters; the
// service hands it to `ip link`, so only what a Linux interface name is made
// of in practice passes.
bool shellSafe(const std::string& s) {
    if (s.empty()) return false;
    for (const char c : s) {
        const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                        (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
        if (!ok) return false;
    }
    return true;
}

}  // namespace

std::string serviceEnvironment(const BoardConfig& config, int vehicle_id) {
    const VehicleEntry* me = config.findVehicle(vehicle_id);
    if (me == nullptr) {
        throw ConfigError(config.file, "vehicle",
                          "no vehicle with id " + std::to_string(vehicle_id) + " in the team file");
    }
    const EscDeviceConfig& esc = config.devices.esc;
    if (!shellSafe(esc.interface)) {
        throw ConfigError(
            config.file, "esc.interface",
            "\"" + esc.interface + "\" is not an interface name (letters, digits, '_', '-', '.')");
    }
    std::string out;
    const auto line = [&out](const char* key, const std::string& value) {
        out += std::string(key) + "=" + value + "\n";
    };
    line("RIGIDLIFT_VEHICLE", std::to_string(vehicle_id));
    line("RIGIDLIFT_ROLE", me->role == Role::kLeader ? "leader" : "follower");
    line("RIGIDLIFT_CAN_INTERFACE", esc.interface);
    line("RIGIDLIFT_CAN_BITRATE", std::to_string(esc.bitrate));
    line("RIGIDLIFT_CAN_RESTART_MS", std::to_string(esc.restart_ms));
    line("RIGIDLIFT_RT_PRIORITY", std::to_string(config.realtime.priority));
    line("RIGIDLIFT_RT_CPU", std::to_string(config.realtime.cpu));
    // Whole seconds, rounded up: the unit's TimeoutStopSec must exceed it.
    line("RIGIDLIFT_SHUTDOWN_LANDING_S",
         std::to_string(static_cast<long long>(std::ceil(config.timeouts.shutdown_landing))));
    return out;
}

}  // namespace rigidlift::firmware
