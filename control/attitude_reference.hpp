// Desired attitude of Section 3.2: R_d of eq. 15 from the inertial force
// command f_d and the commanded yaw psi_d, its body rate Omega_d and rate
// derivative Omega_d', and the body force f = R^T f_d for the allocation.
//
// Angles (eq. 15 and the text after it, with the misprint fix of issue 3's
// "Known misprints" list: the conditions lost their brackets):
//     sin(phi_d) = (f_d1 sin(psi_d) - f_d2 cos(psi_d)) / ||f_d||,
//     tan(theta_d) = (f_d1 cos(psi_d) + f_d2 sin(psi_d)) / f_d3,
// R_d = Rz(psi_d) Ry(theta_d) Rx(phi_d). With these, R_d's third column is
// exactly f_d / ||f_d|| (for f_d3 > 0): the thrust axis points along f_d.
//
// Tilt limit: when the angle between f_d and the world z axis exceeds
// max_tilt, the attitude uses the direction with the same horizontal heading
// as f_d at exactly max_tilt from z (the force itself is not changed; the
// allocation receives R^T f_d and the team produces what it can, Section 3.2).
// This also covers f_d pointing below the horizon with a usable horizontal part,
// so R_d is continuous as f_d3 crosses zero.
//
// Degenerate cases (`degenerate` set): ||f_d|| < min_force (near zero), or
// f_d outside the tilt cone with a horizontal part below min_force (pointing
// down, or nearly zero): there is no usable thrust direction, so R_d holds
// level at the commanded yaw, R_d = Rz(psi_d), with Omega_d = [0, 0, psi_d']
// and Omega_d' = [0, 0, psi_d''].
//
// Omega_d and Omega_d': analytic, not a finite difference of R_d. Every
// quantity above is a smooth function of f_d(t) and psi_d(t) in each branch;
// the implementation carries value, first and second time derivative through
// each arithmetic operation (second-order forward-mode differentiation, i.e.
// the chain rule applied mechanically), so it obtains R_d, R_d' and R_d''
// exactly (to round-off) from f_d, f_d', f_d'', psi_d, psi_d', psi_d''. Then
//     Omega_d = vee(R_d^T R_d'),   Omega_d' = vee(skew part of R_d^T R_d''),
// since R'' = R (Omega^x Omega^x + Omega'^x) and Omega^x Omega^x is symmetric.
// f_d' and f_d'' come from the position loop's analytic estimates (eq. 13
// differentiated; q3-hat's derivatives neglected, reference snap used if given).
// Omega_d is expressed in the desired body frame; the attitude loop compares
// it as R^T R_d Omega_d (Lee, Leok, McClamroch).
//
// Non-finite input: a pure function has no last output to hold, so it returns
// the level setpoint Rz(psi_d) (identity when psi_d itself is non-finite) with
// zero rates and `fault` set; the caller decides (the position loop already
// holds its own last valid f_d, so this only triggers on a bad yaw reference).
#pragma once

#include "control/math.hpp"

namespace rigidlift::control {

// Fastest tilt trim, 1/s: an integral around the attitude loop, kept below
// the slowest attitude root of the boards (Table 2's pitch, -6.6 1/s).
inline constexpr double kMaxTiltTrimRate = 5.0;

struct AttitudeReferenceParams {
    double max_tilt = 0.0;   // rad, in (0, pi/2): bound on the angle between R_d z and world z
    double min_force = 0.0;  // N, > 0: below this f_d has no usable direction
    // Tilt trim (not in the paper; TeamController, docs/robustness.md cause
    // 7): the rate, 1/s, in [0, 5], at which the body-lateral force the team
    // could not make is turned into a tilt of R_d. 0: no trim grows (the
    // paper's R_d from take-off on; set in flight, the trim there is held).
    double tilt_trim_rate = 0.0;
};

bool attitudeReferenceParamsValid(const AttitudeReferenceParams& params) noexcept;

struct AttitudeReferenceInput {
    Vec3 force = Vec3::Zero();               // f_d, inertial, N
    Vec3 force_rate = Vec3::Zero();          // f_d', N/s
    Vec3 force_acceleration = Vec3::Zero();  // f_d'', N/s^2 (zero if unknown)
    double yaw = 0.0;                        // psi_d, rad
    double yaw_rate = 0.0;                   // psi_d', rad/s
    double yaw_acceleration = 0.0;           // psi_d'', rad/s^2
};

struct AttitudeSetpoint {
    Mat3 rotation = Mat3::Identity();           // R_d (eq. 15)
    Vec3 angular_velocity = Vec3::Zero();       // Omega_d, desired body frame, rad/s
    Vec3 angular_acceleration = Vec3::Zero();   // Omega_d', desired body frame, rad/s^2
    double roll = 0.0, pitch = 0.0, yaw = 0.0;  // phi_d, theta_d, psi_d (eq. 15), rad
    bool tilt_limited = false;
    bool degenerate = false;
    bool fault = false;
};

AttitudeSetpoint attitudeSetpoint(const AttitudeReferenceParams& params,
                                  const AttitudeReferenceInput& input) noexcept;

// Section 3.2: the body-frame force for the allocation, f = R^T f_d, with R
// the current (measured) attitude.
inline Vec3 bodyForce(const Mat3& rotation, const Vec3& force) noexcept {
    return rotation.transpose() * force;
}

}  // namespace rigidlift::control
