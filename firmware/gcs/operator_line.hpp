// The ground station's prompt (rigidlift-gcs without --scenario): one command
// a line. Pure, so every line the operator can type is unit-tested.
//   arm | takeoff | land | disarm | kill      a ground command (GroundCommand)
//   goto X Y Z YAW                            a new setpoint (m, m, m, rad, world frame)
//   status                                    print the telemetry now
//   quit                                      stop streaming and exit
// Words are separated by blanks; `#` starts a comment; an empty line is nothing.
#pragma once

#include <string>
#include <string_view>

#include "control/math.hpp"
#include "firmware/link_protocol.hpp"

namespace rigidlift::firmware {

enum class OperatorAction { kNothing, kCommand, kGoto, kStatus, kQuit };

// Bounds of a goto target: a typing error, not a flight envelope.
inline constexpr double kGotoMaxHorizontal = 100.0;  // m, |x| and |y|
inline constexpr double kGotoMaxAltitude = 20.0;     // m, z in [0, this]
inline constexpr double kGotoMaxYaw = 4 * M_PI;      // rad, as the scenario files

struct OperatorLine {
    OperatorAction action = OperatorAction::kNothing;
    link::Command command = link::Command::kNone;    // kCommand
    control::Vec3 position = control::Vec3::Zero();  // kGoto
    double yaw = 0.0;                                // kGoto
};

struct OperatorLineResult {
    bool ok = false;
    OperatorLine line;
    std::string error;  // why the line was rejected, when !ok
};

OperatorLineResult parseOperatorLine(std::string_view text);

}  // namespace rigidlift::firmware
