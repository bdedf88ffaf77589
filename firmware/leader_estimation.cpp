#include "firmware/leader_estimation.hpp"

#include <algorithm>
#include <cmath>

#include "base/rates.hpp"

namespace rigidlift::firmware {
namespace {

using control::Vec3;

// The observers' bandwidth (any positive value when accel_filter_w0 = 0
// turns them off: they are then never run).
double observerBandwidth(const LeaderEstimationParams& p) noexcept {
    return p.accel_filter_w0 > 0 ? p.accel_filter_w0 : 1.0;
}

}  // namespace

LeaderEstimationGains::LeaderEstimationGains(const LeaderEstimationParams& p) noexcept
    : params(p),
      observer_gain(control::esoCorrectionGains(observerBandwidth(p), 1.0 / base::kSlowRateHz)) {}

void LeaderEstimation::setGains(const LeaderEstimationGains& gains) noexcept {
    params_ = gains.params;
    estimator_.setParams(gains.params.estimator);
    kinematic_.setGains(gains.observer_gain);
    matched_.setGains(gains.observer_gain);
}

LeaderEstimation::LeaderEstimation(const LeaderEstimationParams& params)
    : params_(params),
      estimator_(params.estimator),
      kinematic_(observerBandwidth(params), 1.0 / base::kSlowRateHz),
      matched_(observerBandwidth(params), 1.0 / base::kSlowRateHz) {}

void LeaderEstimation::noteMocap() noexcept {
    new_mocap_ = true;
    mocap_ever_ = true;
}

void LeaderEstimation::align(const hal::ImuSample& sample, double mocap_yaw) noexcept {
    // Averaged: one sample's noise (about 6 mg, i.e. 6 mrad of tilt, for the
    // BMI160 at 1 kHz) would otherwise be the initial tilt error, which the
    // estimator then takes about 1/estimator_kp seconds to shed.
    initial_accel_sum_ += sample.accel;
    if (++initial_accel_count_ < kInitialAccelSamples) return;
    const Vec3 up = params_.mounting * (initial_accel_sum_ / initial_accel_count_);  // system axes
    const double roll = std::atan2(up.y(), up.z());
    const double pitch = std::atan2(-up.x(), std::hypot(up.y(), up.z()));
    estimator_.reset(control::rotationFromRollPitchYaw(roll, pitch, mocap_yaw));
    aligned_ = true;
}

void LeaderEstimation::imuTick(const hal::ImuSample* fresh, double mocap_yaw) noexcept {
    if (fresh == nullptr) {
        ++ticks_without_imu_;
        return;
    }
    const hal::ImuSample& sample = *fresh;
    double dt = 1.0 / base::kFastRateHz;
    if (aligned_) dt = std::clamp(base::toSeconds(sample.time - last_.time), 1e-5, 0.05);
    // The team rests level-ish before take-off; yaw needs motion capture.
    if (!aligned_ && mocap_ever_) align(sample, mocap_yaw);
    if (aligned_) {
        control::AttitudeEstimatorInput in;
        in.gyro = sample.gyro;
        in.specific_force = sample.accel;
        if (anyAxisMatched()) {
            // The accelerometer in the world frame, by the estimate before
            // this step, summed over the slot for the matched filter.
            accel_world_sum_ += estimate_.leader_rotation * sample.accel;
            ++accel_world_count_;
        }
        if (matched_valid_) in.specific_force = comparedSpecificForce(sample.accel);
        in.dt = dt;
        in.mocap_valid = new_mocap_;
        in.mocap_yaw = mocap_yaw;
        in.inertial_acceleration = inertial_acceleration_;
        estimate_ = estimator_.step(in);
        new_mocap_ = false;
    }
    last_ = sample;
    ticks_without_imu_ = 0;
}

void LeaderEstimation::motionCaptureSlot(bool mocap_fresh, const Vec3& position,
                                         bool airborne) noexcept {
    if (!(params_.accel_filter_w0 > 0 && mocap_fresh)) {
        inertial_acceleration_ = Vec3::Zero();
        matched_valid_ = false;
        return;
    }
    const bool started = kinematic_started_;
    if (!started) {
        kinematic_.reset(position);
        kinematic_started_ = true;
    } else {
        kinematic_.predict(Vec3::Zero());
    }
    kinematic_.correct(position);
    inertial_acceleration_ = airborne ? kinematic_.disturbance() : Vec3::Zero();
    if (anyAxisMatched()) updateMatchedForce(started, airborne);
}

Vec3 LeaderEstimation::comparedSpecificForce(const Vec3& raw) const noexcept {
    // Delay-matched: the accelerometer through the same filter as the
    // motion-capture acceleration it is compared with, turned back into the
    // leader frame by the current estimate.
    const Vec3 matched = estimate_.leader_rotation.transpose() * matched_force_world_;
    if ((params_.accel_match.array() != 0.0).all()) return matched;
    // Per axis of the system body frame (the leader is mounted at R_1): the
    // mounting turns both into it, the selection mixes them, and R_1^T turns
    // the mix back into the leader frame the estimator reads.
    const control::Mat3& mounting = params_.mounting;
    const Vec3 matched_system = mounting * matched;
    const Vec3 raw_system = mounting * raw;
    Vec3 mixed;
    for (int k = 0; k < 3; ++k)
        mixed[k] = params_.accel_match[k] != 0.0 ? matched_system[k] : raw_system[k];
    return mounting.transpose() * mixed;
}

void LeaderEstimation::updateMatchedForce(bool started, bool airborne) noexcept {
    // The slot's mean world-frame accelerometer reading less gravity: what the
    // accelerometer says the acceleration of C was.
    const Vec3 gravity(0.0, 0.0, params_.gravity);
    const Vec3 measured = accel_world_count_ > 0
                              ? Vec3(accel_world_sum_ / accel_world_count_ - gravity)
                              : Vec3::Zero();
    accel_world_sum_.setZero();
    accel_world_count_ = 0;
    if (!started) {
        matched_.reset(Vec3::Zero());
    } else {
        // The same observer as kinematic_, fed the accelerometer as its model
        // input and a position held at zero: its disturbance is then -H(s)
        // times that input, H(s) = w^3 / (s + w)^3 being exactly the lag the
        // motion-capture acceleration (kinematic_'s disturbance) carries.
        matched_.predict(measured);
    }
    matched_.correct(Vec3::Zero());
    matched_force_world_ = gravity - matched_.disturbance();
    // On the ground the raw accelerometer reads gravity alone: compared unfiltered.
    matched_valid_ = airborne;
}

}  // namespace rigidlift::firmware
