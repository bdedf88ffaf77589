// Attitude estimation on the leader (issue 3, item 6). The paper (Section 4)
// takes roll and pitch from the leader's IMU and yaw from motion capture. This
// is a Mahony explicit complementary filter on SO(3) with gyro-bias
// estimation: the accelerometer's gravity direction corrects roll/pitch, the
// mocap yaw of the system corrects yaw, and both feed the bias integrator.
// The leader is fixed to the payload with R_1 (leader body -> system body), so
//   R = R_leader R_1^T   and   Omega = R_1 omega_leader.
// Inertial frame: West-South-Up (z up, Section 2), so at rest the specific
// force is R_leader^T [0, 0, g].
#pragma once

#include "control/math.hpp"

namespace rigidlift::control {

struct AttitudeEstimatorParams {
    Mat3 leader_mounting = Mat3::Identity();  // R_1 (team model rotations[0])
    double gravity = 9.81;                    // m/s^2
    // Roll/pitch: linearised, tilt error and bias error obey s^2 + k_acc s + k_acc_bias = 0;
    // k_acc_bias = k_acc^2 / 4 puts both poles at -k_acc / 2 (critically damped).
    double k_acc = 1.0;        // 1/s
    double k_acc_bias = 0.25;  // 1/s^2
    // Yaw from mocap: the same structure, about the inertial vertical.
    double k_yaw = 1.0;                    // 1/s
    double k_yaw_bias = 0.25;              // 1/s^2
    double accel_reject_threshold = 1.0;   // m/s^2: | |a| - g | above this, the sample is ignored
    double yaw_timeout = 0.5;              // s without a mocap sample before yaw is stale
    double max_yaw_correction_rate = 0.5;  // rad/s: the most the mocap loop may turn the estimate
    double bias_limit = 0.1;               // rad/s per axis, clamp on the bias estimate
    double converged_tilt = 0.035;         // rad (2 deg), gravity direction error
    double converged_yaw = 0.035;          // rad, mocap yaw innovation
    double max_dt = 0.1;                   // s, a larger (or non-positive) dt is a fault
};

struct AttitudeEstimatorInput {
    Vec3 gyro = Vec3::Zero();            // leader body frame, rad/s
    Vec3 specific_force = Vec3::Zero();  // accelerometer, leader body frame, m/s^2
    double dt = 0.001;                   // s since the previous step
    // A NEW mocap sample of the SYSTEM's yaw (eq. 21 convention) this step.
    // Set valid only on the step a sample arrives (100 Hz in the paper).
    bool mocap_valid = false;
    double mocap_yaw = 0.0;  // rad
    // The system's inertial acceleration (world frame, m/s^2), when known from
    // motion capture. A multirotor's accelerometer measures thrust, not
    // gravity: tilted to accelerate, it still reads "up" along its own z. The
    // reference direction is therefore R^T (a + g z_I), not R^T z_I; zero here
    // is the plain filter (the paper's IMU attitude), which drifts toward level
    // during sustained horizontal acceleration.
    Vec3 inertial_acceleration = Vec3::Zero();
};

struct AttitudeEstimatorOutput {
    Mat3 rotation = Mat3::Identity();         // R: system body -> inertial
    Vec3 angular_velocity = Vec3::Zero();     // Omega: system body frame, bias-corrected, rad/s
    Mat3 leader_rotation = Mat3::Identity();  // R_leader: leader body -> inertial
    Vec3 gyro_bias = Vec3::Zero();            // leader body frame, rad/s
    double tilt_error = 0.0;      // rad, last accepted accelerometer vs estimated gravity direction
    double yaw_error = 0.0;       // rad, last mocap innovation (mocap - estimate)
    bool converged = false;       // tilt and yaw errors below their thresholds, yaw not stale
    bool accel_rejected = false;  // this step's accelerometer sample was ignored
    bool yaw_stale = true;        // no mocap sample for longer than yaw_timeout
    bool fault = false;           // non-finite or out-of-range input: output held, state kept
};

class AttitudeEstimator {
  public:
    explicit AttitudeEstimator(const AttitudeEstimatorParams& params);

    // Initial guess of the SYSTEM attitude and of the gyro bias (leader frame).
    void reset(const Mat3& system_rotation, const Vec3& gyro_bias = Vec3::Zero()) noexcept;

    AttitudeEstimatorOutput step(const AttitudeEstimatorInput& in) noexcept;

    // New gains from the next step() (nothing is derived from them); the
    // attitude and bias estimates are kept.
    void setParams(const AttitudeEstimatorParams& params) noexcept { params_ = params; }

  private:
    AttitudeEstimatorParams params_;
    Eigen::Quaterniond leader_ = Eigen::Quaterniond::Identity();  // R_leader, unit
    Vec3 bias_ = Vec3::Zero();
    double mocap_age_ = 0.0;  // s since the last mocap sample
    bool mocap_seen_ = false;
    double yaw_innovation_ = 0.0;  // part of the last mocap innovation not yet applied
    double tilt_error_ = 0.0;
    double yaw_error_ = 0.0;
    AttitudeEstimatorOutput last_{};
};

}  // namespace rigidlift::control
