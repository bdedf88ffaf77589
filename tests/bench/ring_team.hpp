// The benchmark team: n QDrones on a ring of radius 0.6 m, rolled alternately
// +-0.1 rad and pitched a little, so every n has full-rank allocation.
#pragma once

#include <cmath>

#include "control/team_model.hpp"

namespace rigidlift::bench {

inline control::TeamDescription ringTeam(int n) {
    using control::Vec3;
    control::TeamDescription t;
    t.payload_mass = 0.5;
    t.payload_inertia = Vec3(0.05, 0.05, 0.08).asDiagonal();
    t.airframe_mass = 1.121;
    t.airframe_inertia = Vec3(0.01, 0.0082, 0.0148).asDiagonal();
    t.max_thrust = 26.0;
    t.vehicle_count = n;
    for (int i = 0; i < n; ++i) {
        const double a = 2 * M_PI * i / n;
        t.vehicles[i].position_design = Vec3(0.6 * std::cos(a), 0.6 * std::sin(a), 0.0);
        t.vehicles[i].rotation =
            control::rotationFromRollPitchYaw((i % 2 ? 0.1 : -0.1), 0.05 * std::cos(a), a);
        t.vehicles[i].weight = control::Vec4(0.5, 10.0, 1.0, 1.0);
    }
    return t;
}

// The stacked diagonal of W for control::computeAllocation.
inline control::InputVector ringWeights(const control::TeamDescription& t) {
    control::InputVector w = control::InputVector::Ones();
    for (int i = 0; i < t.vehicle_count; ++i) w.segment<4>(4 * i) = t.vehicles[i].weight;
    return w;
}

}  // namespace rigidlift::bench
