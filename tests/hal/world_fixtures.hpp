// The test team of the world and device-model tests.
#pragma once

#include "control/team_model.hpp"

namespace rigidlift::test {

// Two level vehicles at y = +-0.5 m on a 1 kg payload at the origin, each
// vehicle 1 kg, 40 N (10 N a rotor). By hand: m = 3 kg, C at the origin and
//   Jxx = 0.1 + 2 (0.01 + 1 * 0.5^2) = 0.62
//   Jyy = 0.1 + 2 (0.01)             = 0.12
//   Jzz = 0.2 + 2 (0.02 + 1 * 0.5^2) = 0.74
inline control::TeamDescription pairTeam(double gravity = 9.81) {
    using control::Vec3;
    control::TeamDescription t;
    t.gravity = gravity;
    t.payload_mass = 1.0;
    t.payload_inertia = Vec3(0.1, 0.1, 0.2).asDiagonal();
    t.airframe_mass = 1.0;
    t.airframe_inertia = Vec3(0.01, 0.01, 0.02).asDiagonal();
    t.max_thrust = 40.0;
    t.vehicle_count = 2;
    t.vehicles[0].position_design = Vec3(0.0, 0.5, 0.0);
    t.vehicles[1].position_design = Vec3(0.0, -0.5, 0.0);
    return t;
}

}  // namespace rigidlift::test
