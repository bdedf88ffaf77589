// The whole team (payload + n rigidly mounted quadrotors) as one rigid body:
// Section 2 (eqs. 5-6) and Appendix A (eqs. A.1-A.3).
#pragma once

#include <array>

#include "control/math.hpp"

namespace rigidlift::control {

// How one quadrotor is fixed to the payload, as measured in the design frame.
struct VehicleMount {
    Vec3 position_design = Vec3::Zero();  // vehicle CoM in the design frame, m
    Mat3 rotation = Mat3::Identity();     // R_i: vehicle body -> system body (eq. 21)
    Vec4 weight = Vec4::Ones();           // diagonal of w_i (eq. 22): thrust, roll, pitch, yaw
};

// The nominal physical description of a team: what a board file says.
struct TeamDescription {
    double gravity = 9.81;                 // m/s^2
    double payload_mass = 0.0;             // m_p, kg
    Mat3 payload_inertia = Mat3::Zero();   // J_p about the payload CoM, design axes
    Vec3 payload_center = Vec3::Zero();    // payload CoM C_1 in the design frame, m
    double airframe_mass = 0.0;            // m_q, kg (identical quadrotors, Section 2)
    Mat3 airframe_inertia = Mat3::Zero();  // J_i about the vehicle CoM, its body axes
    double max_thrust = 0.0;               // N, total of one vehicle's four rotors
    int vehicle_count = 0;                 // n, 1..kMaxVehicles
    std::array<VehicleMount, kMaxVehicles> vehicles{};
};

// Derived, constant properties of the team, all about the total CoM C and in
// the system body axes xyz, as the paper's equations require.
struct TeamModel {
    int vehicle_count = 0;
    double mass = 0.0;                                                // m = m_p + n m_q
    Vec3 com_design = Vec3::Zero();                                   // C in the design frame
    Mat3 inertia = Mat3::Zero();                                      // J (eq. A.3)
    Vec3 payload_offset = Vec3::Zero();                               // r_p: C -> C_1 (eq. A.2)
    std::array<Vec3, kMaxVehicles> offsets{};                         // r_i: C -> vehicle i CoM
    std::array<Mat3, kMaxVehicles> rotations{};                       // R_i
    EffectivenessMatrix effectiveness = EffectivenessMatrix::Zero();  // A (eq. 5), zero past 4n
};

// A_i of eq. 6: maps u_i = [f_i, tau_i] (vehicle frame) to [f; tau] (system frame).
Eigen::Matrix<double, 6, 4> vehicleEffectiveness(const Mat3& rotation, const Vec3& offset);

// Mass, CoM, J and A of a team. The description must already be valid (the
// board loader guarantees positive masses and SPD inertias).
TeamModel buildTeamModel(const TeamDescription& team);

// Section 2's take-off check: sum_i cos(roll_i) cos(pitch_i) f_max = sum_i R_i[2][2] f_max
// (the system starts level, R = I), divided by m g. Above 1 the team can lift off.
double liftMargin(const TeamDescription& team, const TeamModel& model);

}  // namespace rigidlift::control
