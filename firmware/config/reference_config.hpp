// How the ground station streams the scenario's reference (the team file's
// optional [reference] table; firmware/ground and rigidlift-gcs apply it
// through scenario::scenarioTrajectory). Absent table: the setpoints exactly.
//
//   [reference]
//   corner_blend = 1.75   # s in [0, 10], default 0: each velocity corner of
//                         #   the setpoints is rounded over [t_k - T, t_k + T]
//                         #   (control/trajectory.hpp, docs/robustness.md)
#pragma once

namespace rigidlift::firmware {

class TomlFields;
struct BoardConfig;

struct ReferenceConfig {
    double corner_blend = 0.0;  // s, the blend's half-width T; 0: off
};

// A blend longer than this rounds a corner by more than a tenth of a 0.1 m/s
// change per second of it: a typing error, not a plan.
inline constexpr double kMaxCornerBlend = 10.0;  // s

// Reads [reference] (board loader). Throws ConfigError naming file:line, key, reason.
void readReference(TomlFields& root, BoardConfig& config);

}  // namespace rigidlift::firmware
