// How the motion-capture rigid body maps onto the team (the team file's
// optional [mocap] table; the ground station applies it, firmware/gcs/
// mocap_mapping.hpp). Absent table: identity, which is what the live SIL's
// world streams (z-up, the tracked point is C, zero yaw offset).
//
//   [mocap]
//   axes = "y-up"                    # required in the table: "z-up" or "y-up"
//   marker_offset = [0.0, 0.0, 0.0]  # m, default 0: C minus the rigid body's
//                                    #   origin, in the system body frame
//   yaw_offset = 0.0                 # rad in [-pi, pi], default 0: the system
//                                    #   body frame's yaw in the rigid body's frame
#pragma once

#include "control/math.hpp"

namespace rigidlift::firmware {

class TomlFields;
struct BoardConfig;

enum class MocapAxes {
    kZUp,  // the stream's axes are the world's (x, y, z up)
    kYUp,  // OptiTrack Motive's default: x, y up, z; world = (x, -z, y)
};

struct MocapConfig {
    bool present = false;  // the file has a [mocap] table
    MocapAxes axes = MocapAxes::kZUp;
    control::Vec3 marker_offset = control::Vec3::Zero();
    double yaw_offset = 0.0;
};

// Reads [mocap] (board loader). Throws ConfigError naming file:line, key, reason.
void readMocap(TomlFields& root, BoardConfig& config);

const char* mocapAxesName(MocapAxes axes) noexcept;

}  // namespace rigidlift::firmware
