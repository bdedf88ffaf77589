// What the board's service needs from the team file before the firmware starts
// (firmware/service/rigidlift-prestart, through `rigidlift-inspect --service-env`):
// the provisioned vehicle id, checked against the team, and the values the
// service applies outside the process (the CAN interface's bitrate and
// restart-ms). The same loader as rigidlift-fw's, so a team file the service
// accepts is one the firmware accepts.
#pragma once

#include <string>

#include "firmware/config/board_config.hpp"

namespace rigidlift::firmware {

// The id in a vehicle-id file (/etc/rigidlift/vehicle, written by scripts/flash):
// one decimal integer 1..65535 and nothing else. Throws ConfigError naming the
// file and why.
int readVehicleIdFile(const std::string& path);

// `KEY=VALUE` lines, one per setting, for a POSIX shell's `read`: the vehicle's
// id and role, the ESC bus's interface, bitrate and restart-ms, the real-time
// thread's priority and CPU. Throws ConfigError when `vehicle_id` is not in
// the team or a value could not be passed to a shell safely.
std::string serviceEnvironment(const BoardConfig& config, int vehicle_id);

}  // namespace rigidlift::firmware
