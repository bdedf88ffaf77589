// Teams taken from the paper, built in code so control tests need no files.
#pragma once

#include "control/team_model.hpp"

namespace rigidlift::test {

using control::TeamDescription;
using control::Vec3;
using control::Vec4;

inline void addVehicle(TeamDescription& t, const Vec3& position, const Vec3& rpy,
                       const Vec4& weight) {
    control::VehicleMount& v = t.vehicles[t.vehicle_count++];
    v.position_design = position;
    v.rotation = control::rotationFromRollPitchYaw(rpy);
    v.weight = weight;
}

// Section 4, Tables 1 and 2: two QDrones rolled -0.102 and 0.107 rad about x.
inline TeamDescription qdronePair() {
    TeamDescription t;
    t.gravity = 9.81;
    t.payload_mass = 0.453;
    t.payload_inertia = Vec3(0.0561, 0.00006, 0.0561).asDiagonal();
    t.airframe_mass = 1.121;
    t.airframe_inertia = Vec3(0.01, 0.0082, 0.0148).asDiagonal();
    t.max_thrust = 26.0;
    const Vec4 w(0.5, 10.0, 1.0, 1.0);
    addVehicle(t, Vec3(0.022, 0.56, -0.001), Vec3(-0.102, 0.0, 0.0), w);
    addVehicle(t, Vec3(-0.022, -0.56, 0.001), Vec3(0.107, 0.0, 0.0), w);
    return t;
}

// Section 3.3, Case 1: four vehicles at x1 = -x2 = 1, y3 = -y4 = 1, with
// phi1 = 0.1, phi2 = -0.05, theta3 = theta3_value, theta4 = theta4_value, w = 1.
inline TeamDescription paperFour(double theta3 = 0.1, double theta4 = -0.05) {
    TeamDescription t;
    t.payload_mass = 1.0;
    t.payload_inertia = Vec3(0.2, 0.2, 0.3).asDiagonal();
    t.airframe_mass = 1.121;
    t.airframe_inertia = Vec3(0.01, 0.0082, 0.0148).asDiagonal();
    t.max_thrust = 26.0;
    const Vec4 w = Vec4::Ones();
    addVehicle(t, Vec3(1, 0, 0), Vec3(0.1, 0, 0), w);
    addVehicle(t, Vec3(-1, 0, 0), Vec3(-0.05, 0, 0), w);
    addVehicle(t, Vec3(0, 1, 0), Vec3(0, theta3, 0), w);
    addVehicle(t, Vec3(0, -1, 0), Vec3(0, theta4, 0), w);
    return t;
}

inline control::InputVector stackedWeights(const TeamDescription& t) {
    control::InputVector w = control::InputVector::Ones();
    for (int i = 0; i < t.vehicle_count; ++i) w.segment<4>(4 * i) = t.vehicles[i].weight;
    return w;
}

}  // namespace rigidlift::test
