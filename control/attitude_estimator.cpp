#include "control/attitude_estimator.hpp"

#include <numbers>

namespace rigidlift::control {

namespace {

// Exp of a rotation vector as a unit quaternion; exact (cos/sin of the half
// angle) so the estimate stays on SO(3), with the small-angle series below 1e-8.
Eigen::Quaterniond expQuaternion(const Vec3& w) {
    const double angle = w.norm();
    if (angle < 1e-8) {
        const Vec3 v = 0.5 * w;
        return Eigen::Quaterniond(1.0 - v.squaredNorm() / 2, v.x(), v.y(), v.z()).normalized();
    }
    const double s = std::sin(0.5 * angle) / angle;
    return Eigen::Quaterniond(std::cos(0.5 * angle), s * w.x(), s * w.y(), s * w.z());
}

double wrapAngle(double a) {
    return std::remainder(a, 2.0 * std::numbers::pi);
}

double yawOf(const Mat3& r) {
    return std::atan2(r(1, 0), r(0, 0));
}

}  // namespace

AttitudeEstimator::AttitudeEstimator(const AttitudeEstimatorParams& params) : params_(params) {
    reset(Mat3::Identity());
}

void AttitudeEstimator::reset(const Mat3& system_rotation, const Vec3& gyro_bias) noexcept {
    const Mat3 r = system_rotation.allFinite() ? system_rotation : Mat3::Identity();
    // R_leader = R R_1 (R = R_leader R_1^T).
    leader_ = Eigen::Quaterniond(Mat3(r * params_.leader_mounting)).normalized();
    bias_ = gyro_bias.allFinite() ? gyro_bias : Vec3::Zero();
    mocap_age_ = 0.0;
    mocap_seen_ = false;
    yaw_innovation_ = 0.0;
    tilt_error_ = std::numbers::pi;  // unknown until an accelerometer sample is accepted
    yaw_error_ = 0.0;
    last_ = AttitudeEstimatorOutput{};
    last_.rotation = leader_.toRotationMatrix() * params_.leader_mounting.transpose();
    last_.leader_rotation = leader_.toRotationMatrix();
    last_.gyro_bias = bias_;
}

AttitudeEstimatorOutput AttitudeEstimator::step(const AttitudeEstimatorInput& in) noexcept {
    const bool finite = in.gyro.allFinite() && in.specific_force.allFinite() &&
                        in.inertial_acceleration.allFinite() && std::isfinite(in.dt) &&
                        (!in.mocap_valid || std::isfinite(in.mocap_yaw));
    if (!finite || !(in.dt > 0.0) || in.dt > params_.max_dt) {
        AttitudeEstimatorOutput held = last_;
        held.fault = true;
        return held;
    }
    const double dt = in.dt;
    const Mat3& r1 = params_.leader_mounting;
    // Predict with the bias-corrected gyro over the step, then correct: the
    // accelerometer and mocap samples are taken at the END of the step, so
    // their innovations are formed against the predicted attitude (with the
    // pre-step attitude instead, a turning body would show a one-step yaw lag
    // that the bias integrator would learn as a false bias). Exact for a rate
    // held over the step; renormalised against round-off.
    const Vec3 rate = in.gyro - bias_;
    const Eigen::Quaterniond predicted = (leader_ * expQuaternion(rate * dt)).normalized();
    const Mat3 r_leader = predicted.toRotationMatrix();
    const Vec3 up_in_leader =
        r_leader.transpose() * Vec3::UnitZ();  // v-hat: estimated gravity direction
    // What the accelerometer should read: a + g z_I, in the leader frame.
    const Vec3 expected_force_world = in.inertial_acceleration + params_.gravity * Vec3::UnitZ();
    const Vec3 expected_in_leader = r_leader.transpose() * expected_force_world.normalized();

    AttitudeEstimatorOutput out;

    // Accelerometer: only a sample whose magnitude is close to g measures the
    // gravity direction; under strong acceleration it measures thrust and
    // would drag roll/pitch away. Mahony's innovation is v x v-hat: for a small
    // error dtheta it is -dtheta (its horizontal part), so R-hat-dot =
    // R-hat (omega + k_acc v x v-hat)^x turns the estimate back, and
    // b-hat-dot = -k_acc_bias v x v-hat integrates the rest into the bias.
    Vec3 acc_innovation = Vec3::Zero();
    const double magnitude = in.specific_force.norm();
    out.accel_rejected =
        !(std::abs(magnitude - expected_force_world.norm()) <= params_.accel_reject_threshold) ||
        !(magnitude > 0.0);
    if (!out.accel_rejected) {
        const Vec3 measured_up = in.specific_force / magnitude;
        acc_innovation = measured_up.cross(expected_in_leader);
        tilt_error_ = std::atan2(acc_innovation.norm(), measured_up.dot(expected_in_leader));
    }

    // Mocap yaw (of the system). The innovation is taken when a sample arrives
    // and then worked off over the following steps at a rate k_yaw * innovation,
    // capped at max_yaw_correction_rate: a 100 Hz sample acts like a continuous
    // correction, and the estimate never jumps, even when mocap returns after
    // a dropout with a large error. The correction turns the estimate about the
    // inertial vertical (up_in_leader in the leader frame), which leaves roll
    // and pitch (R^T e3) untouched and changes eq. 21's yaw by exactly the angle.
    mocap_age_ += dt;
    if (in.mocap_valid) {
        const Mat3 r_system = r_leader * r1.transpose();
        yaw_error_ = wrapAngle(in.mocap_yaw - yawOf(r_system));
        yaw_innovation_ = yaw_error_;
        mocap_age_ = 0.0;
        mocap_seen_ = true;
    }
    out.yaw_stale = !mocap_seen_ || mocap_age_ > params_.yaw_timeout;
    double yaw_rate = 0.0;
    if (!out.yaw_stale) {
        yaw_rate = std::clamp(params_.k_yaw * yaw_innovation_, -params_.max_yaw_correction_rate,
                              params_.max_yaw_correction_rate);
        yaw_innovation_ -= yaw_rate * dt;
    }
    // The bias sees the innovation behind the capped rate, so a large error
    // after a dropout cannot slam the bias either.
    const double yaw_for_bias = params_.k_yaw > 0.0 ? yaw_rate / params_.k_yaw : 0.0;

    // Correction: q <- q exp((k_acc v x v-hat + yaw rate about up) dt).
    const Vec3 correction = params_.k_acc * acc_innovation + yaw_rate * up_in_leader;
    leader_ = (predicted * expQuaternion(correction * dt)).normalized();
    bias_ -=
        (params_.k_acc_bias * acc_innovation + params_.k_yaw_bias * yaw_for_bias * up_in_leader) *
        dt;
    bias_ = bias_.cwiseMax(-params_.bias_limit).cwiseMin(params_.bias_limit);

    out.leader_rotation = leader_.toRotationMatrix();
    out.rotation = out.leader_rotation * r1.transpose();  // R = R_leader R_1^T
    out.angular_velocity = r1 * (in.gyro - bias_);        // Omega = R_1 omega_leader
    out.gyro_bias = bias_;
    out.tilt_error = tilt_error_;
    out.yaw_error = yaw_error_;
    out.converged = !out.yaw_stale && tilt_error_ < params_.converged_tilt &&
                    std::abs(yaw_error_) < params_.converged_yaw;
    out.fault = false;
    last_ = out;
    return out;
}

}  // namespace rigidlift::control
