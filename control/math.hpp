// Fixed-size linear-algebra vocabulary shared by every control module.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rigidlift::control {

// Compile-time capacity of a team. Everything is sized for it, so no loop ever
// allocates; a team file with more vehicles is rejected at load.
inline constexpr int kMaxVehicles = 8;
// Each quadrotor takes u_i = [f_i, tau_i^T]^T (Section 2, after eq. 6).
inline constexpr int kInputsPerVehicle = 4;
inline constexpr int kMaxInputs = kMaxVehicles * kInputsPerVehicle;

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
// [f; tau] in the system body frame xyz (eq. 5).
using Wrench = Vec6;
// The stacked inputs u = [u_1; ...; u_n] of eq. 5; entries past 4n stay zero.
using InputVector = Eigen::Matrix<double, kMaxInputs, 1>;
// A of eq. 5-6 (6 x 4n used) and the allocation matrix of eq. 27 (4n x 6 used).
using EffectivenessMatrix = Eigen::Matrix<double, 6, kMaxInputs>;
using AllocationMatrix = Eigen::Matrix<double, kMaxInputs, 6>;

// z^x of Section 2: skew(a) * b == a.cross(b).
inline Mat3 skew(const Vec3& z) {
    Mat3 m;
    m << 0.0, -z.z(), z.y(), z.z(), 0.0, -z.x(), -z.y(), z.x(), 0.0;
    return m;
}

// The inverse of skew(): the vee map used by e_R in eq. 19.
inline Vec3 vee(const Mat3& m) {
    return Vec3(m(2, 1), m(0, 2), m(1, 0));
}

// R = Rz(yaw) Ry(pitch) Rx(roll), written out as eq. 21 (and eqs. 7 and 15).
inline Mat3 rotationFromRollPitchYaw(double roll, double pitch, double yaw) {
    return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
            Eigen::AngleAxisd(roll, Vec3::UnitX()))
        .toRotationMatrix();
}

inline Mat3 rotationFromRollPitchYaw(const Vec3& rpy) {
    return rotationFromRollPitchYaw(rpy.x(), rpy.y(), rpy.z());
}

// Roll, pitch, yaw of a rotation in the convention of eq. 21 (pitch in [-pi/2, pi/2]).
inline Vec3 rollPitchYawFromRotation(const Mat3& r) {
    const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
    const double roll = std::atan2(r(2, 1), r(2, 2));
    const double yaw = std::atan2(r(1, 0), r(0, 0));
    return Vec3(roll, pitch, yaw);
}

}  // namespace rigidlift::control
