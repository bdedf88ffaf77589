// The leader's standby attitude lane (issue 15; the idea of ArduPilot's EKF
// lanes and PX4's multi-IMU selection): a second LeaderEstimation, with its
// own alignment, attitude estimator and gyro-bias estimate, run all the time
// on one follower's IMU stream (link::FollowerInertial, 1 kHz). That
// follower's gyro and accelerometer are in its own body frame; the lane's
// estimator turns them into system axes with its mounting R_i from the team
// file (eq. 21: R = R_i-body R_i^T, Omega = R_i omega_i), exactly as the
// leader's own lane uses R_1. Being converged already, it can take over the
// attitude loop the moment the leader's own IMU fails (LeaderCore's lane
// selection); the link's few ms of delay are within what eq. 19's rate loop
// tolerates (docs/robustness.md cause 5: 30 ms on Table 2).
//
// No heap, no locks: one fixed object, stepped from the 1 kHz tick.
#pragma once

#include <cstdint>

#include "control/attitude_estimator.hpp"
#include "control/math.hpp"
#include "firmware/leader_estimation.hpp"
#include "firmware/link_messages.hpp"
#include "hal/clock.hpp"

namespace rigidlift::firmware {

// The leader's estimation parameters with another vehicle's mounting R_i:
// everything else (gains, gravity, imu_tick_limit, the mocap acceleration)
// is the leader's own lane's.
LeaderEstimationParams laneParams(LeaderEstimationParams p, const control::Mat3& mounting) noexcept;
LeaderEstimationGains laneGains(const LeaderEstimationGains& g,
                                const control::Mat3& mounting) noexcept;

class StandbyLane {
  public:
    // `leader` is the leader's own estimation parameters, `mounting` R_i of
    // the follower whose stream feeds the lane.
    StandbyLane(const LeaderEstimationParams& leader, const control::Mat3& mounting);

    // New gains (the leader's lane's), with this lane's mounting.
    void setGains(const LeaderEstimationGains& leader) noexcept;

    // A motion-capture sample arrived (as LeaderEstimation::noteMocap).
    void noteMocap() noexcept { lane_.noteMocap(); }
    // One accepted FollowerInertial; `sender_timestamp` its header's
    // timestamp (the follower's clock: the sample was taken sample_age
    // before it, and only differences of these times are used). A sample
    // that is not newer than the last one (sample_sequence) is ignored.
    void sample(const link::FollowerInertial& m, hal::Nanoseconds sender_timestamp,
                double mocap_yaw) noexcept;
    // Once a tick, after the tick's samples: a tick without one counts
    // toward the lane's imu_tick_limit, as a missing own sample does.
    void endTick(double mocap_yaw) noexcept;
    // 100 Hz, as LeaderEstimation::motionCaptureSlot.
    void motionCaptureSlot(bool mocap_fresh, const control::Vec3& position,
                           bool airborne) noexcept {
        lane_.motionCaptureSlot(mocap_fresh, position, airborne);
    }

    // Fresh samples (within imu_tick_limit), the follower says its IMU is
    // healthy, aligned, and the estimator took the last input.
    bool usable() const noexcept { return lane_.imuHealthy() && follower_imu_healthy_; }
    // Usable and converged (tilt and yaw errors under their thresholds): fit
    // to take over.
    bool ready() const noexcept { return usable() && lane_.converged(); }
    const control::AttitudeEstimatorOutput& estimate() const noexcept { return lane_.estimate(); }
    const LeaderEstimation& estimation() const noexcept { return lane_; }
    std::uint32_t samples() const noexcept { return samples_; }  // taken since boot

  private:
    control::Mat3 mounting_;
    LeaderEstimation lane_;
    bool follower_imu_healthy_ = false;
    bool sequence_seen_ = false;
    std::uint32_t last_sequence_ = 0;
    bool sampled_this_tick_ = false;
    std::uint32_t samples_ = 0;
};

}  // namespace rigidlift::firmware
