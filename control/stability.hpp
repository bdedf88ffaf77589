// What Theorems 4 and 8 still promise for a given set of gains: the poles of
// the position error dynamics (eq. 14) and the linearised attitude loop, and
// the slowest time constants of both. Configuration-time only.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>

#include "control/math.hpp"

namespace rigidlift::control {

// Per axis x, y, z: the three eigenvalues of eq. 14's matrix,
// [[0, 1, 0], [0, 0, 1], [-Ki/m, -(Kp+Ki)/m, -Kd/m]] (the gains are diagonal,
// so eq. 14 splits into three 3x3 blocks). Sorted by real part, slowest last.
using AxisPoles = std::array<std::complex<double>, 3>;
std::array<AxisPoles, 3> positionPoles(const Vec3& kp, const Vec3& ki, const Vec3& kd, double mass);

// The same loop as the 100 Hz position loop runs it: eq. 14's states
// [int(e), e, e'] are a triple integrator of the acceleration error, which the
// loop holds for one period T (zero-order hold), so per axis
//     x[k+1] = (F - G K) x[k],  F = [1 T T^2/2; 0 1 T; 0 0 1],  G = [T^3/6; T^2/2; T],
//     K = [Ki, Kp + Ki, Kd] / m.
// Its eigenvalues (z-plane; stable when every |z| < 1). Continuous stability
// (Theorem 4) is necessary, not sufficient: gains far above the sampling
// rate's reach (Kd T / m of order 1) pass eq. 14 and oscillate at 100 Hz.
std::array<AxisPoles, 3> sampledPositionPoles(const Vec3& kp, const Vec3& ki, const Vec3& kd,
                                              double mass, double dt);

// 1 / (smallest |Re| of all poles): the slowest time constant of a set of
// modes (position axes of eq. 14, or attitude principal axes).
template <std::size_t Groups, std::size_t Roots>
double slowestTimeConstant(
    const std::array<std::array<std::complex<double>, Roots>, Groups>& poles) {
    double slowest = INFINITY;
    for (const auto& group : poles) {
        for (const auto& p : group) slowest = std::min(slowest, std::abs(p.real()));
    }
    return 1.0 / slowest;
}

// Linearised attitude loop of eq. C.2 about e_R = 0: for a small rotation
// error theta, e_R = (R_d^T R - R^T R_d)^vee ~ 2 theta (the paper's e_R has no
// 1/2), so along each principal axis of J with moment lambda:
//   lambda s^2 + k_Omega s + 2 k_R = 0.
// Returns, per principal axis (ascending lambda), the two roots.
std::array<std::array<std::complex<double>, 2>, 3> attitudeLinearPoles(double k_r, double k_omega,
                                                                       const Mat3& inertia);
// The same with eq. 19's feedback scaled per body axis by S = diag(axis_scale)
// (AttitudeLoopParams::axis_scale): J s^2 + S (k_Omega s + 2 k_R) = 0. With
// S^(1/2) factored out of both sides, det(.) = det(S) det(J' s^2 + k_Omega s +
// 2 k_R), J' = S^(-1/2) J S^(-1/2): the scalar case with inertia J', exactly.
// Returned per principal axis of J' (ascending moment).
std::array<std::array<std::complex<double>, 2>, 3> attitudeLinearPoles(double k_r, double k_omega,
                                                                       const Mat3& inertia,
                                                                       const Vec3& axis_scale);

// The same loop as the 1 kHz attitude loop runs it: along each principal axis
// of J' (moment lambda), theta'' = tau / lambda with the torque
// tau = -(k_Omega theta' + 2 k_R theta) computed every dt and held (zero-order
// hold), so x[k+1] = (F - G K) x[k] with x = [theta, theta'],
// F = [1 dt; 0 1], G = [dt^2 / (2 lambda); dt / lambda], K = [2 k_R, k_Omega].
// Its eigenvalues (z-plane; stable when every |z| < 1), per principal axis of
// J' as above. The continuous poles are always stable for positive gains; a
// rate pole k_Omega s / lambda of order 2 / dt is not, at 1 kHz.
std::array<std::array<std::complex<double>, 2>, 3> sampledAttitudePoles(double k_r, double k_omega,
                                                                        const Mat3& inertia,
                                                                        const Vec3& axis_scale,
                                                                        double dt);

}  // namespace rigidlift::control
