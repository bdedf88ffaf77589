// What the leader knows of the team's motion, on its own IMU and motion
// capture:
//   - initial alignment: the first 100 accelerometer samples (0.1 s) give
//     roll and pitch, the motion capture gives yaw, so the estimator starts
//     within a fraction of a degree instead of converging after take-off;
//   - the attitude estimator (control/attitude_estimator), 1 kHz;
//   - the motion-capture acceleration of C, by an input-free ESO on the
//     100 Hz positions (its q3 is the acceleration), which tells the
//     estimator what part of the specific force is acceleration rather than
//     gravity (accel_filter_w0 > 0);
//   - optionally (accel_match, per system body axis) the accelerometer
//     through the same lag, so the two are compared delay-matched on that
//     axis (docs/robustness.md, causes 2 and 9);
//   - IMU health: counted in the vehicle's own ticks (see imu_tick_limit).
#pragma once

#include <cstdint>

#include "control/attitude_estimator.hpp"
#include "control/math.hpp"
#include "control/position_loop.hpp"
#include "hal/imu.hpp"

namespace rigidlift::firmware {

struct LeaderEstimationParams {
    control::AttitudeEstimatorParams estimator;
    control::Mat3 mounting = control::Mat3::Identity();  // R_i of the leader (eq. 21)
    double gravity = 9.81;                               // m/s^2
    double accel_filter_w0 = 0.0;                        // 1/s; 0: no motion-capture acceleration
    // Per system body axis x y z, 0 or 1: which axes of the accelerometer are
    // compared delay-matched. The body-y axis's error turns the estimate in
    // roll, x's in pitch, so [0, 1, 1] removes the roll leak of cause 2 and
    // keeps the lagged pitch comparison, which damps the paper's pitch-only x
    // axis (cause 4).
    control::Vec3 accel_match = control::Vec3::Zero();
    // An IMU is unhealthy after this many consecutive 1 kHz ticks without a
    // sample. Ticks, not clock time: a stall of the whole board (its
    // real-time thread woken late) is not a dead IMU, since a tick that did
    // not run did not miss a sample.
    std::int64_t imu_tick_limit = 0;
};

// The parameters with what is derived from them (the motion-capture
// observers' correction gains), built off the real-time thread.
struct LeaderEstimationGains {
    LeaderEstimationParams params;
    control::Vec3 observer_gain = control::Vec3::Zero();  // kinematic_'s and matched_'s M

    LeaderEstimationGains() = default;
    explicit LeaderEstimationGains(const LeaderEstimationParams& p) noexcept;
};

class LeaderEstimation {
  public:
    explicit LeaderEstimation(const LeaderEstimationParams& params);

    // New gains from the next tick; every estimate is kept. The mounting and
    // gravity must be the boot ones.
    void setGains(const LeaderEstimationGains& gains) noexcept;

    // A new motion-capture sample arrived (its yaw goes to the next estimator step).
    void noteMocap() noexcept;
    // 1 kHz: `fresh` is the IMU's new sample or null; `mocap_yaw` the latest yaw.
    void imuTick(const hal::ImuSample* fresh, double mocap_yaw) noexcept;
    // 100 Hz: the newest motion capture of C, fresh or not; `airborne` before
    // this slot's mode update (on the ground the team cannot accelerate).
    void motionCaptureSlot(bool mocap_fresh, const control::Vec3& position, bool airborne) noexcept;

    const control::AttitudeEstimatorOutput& estimate() const noexcept { return estimate_; }
    bool imuHealthy() const noexcept {
        return aligned_ && ticks_without_imu_ <= params_.imu_tick_limit && !estimate_.fault;
    }
    bool converged() const noexcept { return aligned_ && estimate_.converged; }
    bool aligned() const noexcept { return aligned_; }
    // The motion-capture acceleration of C given to the estimator, world, m/s^2.
    const control::Vec3& inertialAcceleration() const noexcept { return inertial_acceleration_; }

  private:
    void align(const hal::ImuSample& sample, double mocap_yaw) noexcept;
    void updateMatchedForce(bool started, bool airborne) noexcept;
    bool anyAxisMatched() const noexcept { return (params_.accel_match.array() != 0.0).any(); }
    // The specific force the estimator compares, leader frame: the raw
    // sample on the unmatched axes, the delay-matched one on the others.
    control::Vec3 comparedSpecificForce(const control::Vec3& raw) const noexcept;

    static constexpr int kInitialAccelSamples = 100;  // 0.1 s at 1 kHz

    LeaderEstimationParams params_;
    control::AttitudeEstimator estimator_;
    control::AttitudeEstimatorOutput estimate_{};
    bool mocap_ever_ = false;
    bool new_mocap_ = false;
    bool aligned_ = false;
    hal::ImuSample last_{};
    std::int64_t ticks_without_imu_ = 0;
    control::Vec3 initial_accel_sum_ = control::Vec3::Zero();
    int initial_accel_count_ = 0;

    // Motion capture differentiated twice by an input-free ESO.
    control::ExtendedStateObserver kinematic_;
    bool kinematic_started_ = false;
    control::Vec3 inertial_acceleration_ = control::Vec3::Zero();
    // The accelerometer through kinematic_'s own lag (accel_match).
    control::ExtendedStateObserver matched_;
    control::Vec3 accel_world_sum_ = control::Vec3::Zero();
    int accel_world_count_ = 0;
    control::Vec3 matched_force_world_ = control::Vec3::Zero();
    bool matched_valid_ = false;
};

}  // namespace rigidlift::firmware
