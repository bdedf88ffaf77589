// The leader (Section 4): takes motion capture and the reference from the
// ground station at 100 Hz, runs the position loop at 100 Hz and estimation,
// the attitude loop and the allocation at 1 kHz on its own IMU, applies its own
// u_1 and sends every follower its u_i each 1 kHz tick.
//
// Task table (run by tick(), in this order every 1 kHz tick; "slow" tasks on
// the tick numbers with tick % 10 == offset):
//   1 kHz            receiveLinks        drain ground and follower links
//   1 kHz            estimateAttitude    IMU -> attitude estimator (mocap yaw when new)
//   100 Hz, slot 0   updateModeAndPosition  mode machine, position loop, R_d / Omega_d
//   1 kHz            attitudeAndAllocation  eq. 19, f = R^T f_d, u = K [f; tau]
//   1 kHz            actuate             own mixer -> motors, FollowerCommand to each follower
//   100 Hz, slot 5   sendTelemetry       to the ground station
#pragma once

#include <array>
#include <cstdint>

#include "control/reference_shaper.hpp"
#include "control/trajectory.hpp"
#include "firmware/control_setup.hpp"
#include "firmware/link_protocol.hpp"
#include "firmware/link_receiver.hpp"
#include "firmware/modes.hpp"
#include "firmware/vehicle_io.hpp"

namespace rigidlift::firmware {

struct FollowerLink {
    int id = 0;
    int team_index = 0;  // index in the team file (column block of A)
    link::FollowerHealth health{};
    bool heard = false;
};

// What the leader did this tick, for logs and telemetry (read-only).
struct LeaderStatus {
    Mode mode = Mode::kDisarmed;
    std::uint8_t failures = 0;                              // FailureBits of the last mode update
    control::Vec3 position = control::Vec3::Zero();         // latest motion capture of C, world
    control::Vec3 velocity = control::Vec3::Zero();         // ESO estimate
    control::Mat3 rotation = control::Mat3::Identity();     // estimated R
    control::ReferenceSample reference{};                   // what the position loop tracked
    control::Vec3 force = control::Vec3::Zero();            // f_d
    control::Wrench wrench = control::Wrench::Zero();       // [f; tau] allocated
    control::InputVector u = control::InputVector::Zero();  // allocated u, file order
    bool own_saturated = false;
    bool any_saturated = false;
    bool allocation_saturated = false;  // bounded: the rotor bounds changed the answer
    bool estimator_converged = false;
    bool mocap_fresh = false;
    bool imu_healthy = false;
    bool followers_ok = false;
    bool landed = false;
    std::uint64_t ticks = 0;
};

class LeaderCore {
  public:
    LeaderCore(const BoardConfig& config, const VehicleIo& io);

    // One 1 kHz tick: runs the task table above. No heap, no blocking, no lock.
    void tick() noexcept;

    // A command from the vehicle itself rather than the ground station (the
    // runtime's SIGTERM: land, a second one: kill). Runs at the next 100 Hz
    // slot exactly as the ground station's would.
    void requestCommand(GroundCommandKind command) noexcept;
    // The runtime's loop timing, reported in the telemetry.
    void setLoopTiming(const link::LoopTiming& timing) noexcept { loop_timing_ = timing; }

    const LeaderStatus& status() const noexcept { return status_; }
    const control::MixerOutput& ownMixer() const noexcept { return own_mix_; }
    const control::PositionLoopOutput& positionLoop() const noexcept { return position_; }
    const control::AttitudeLoopOutput& attitudeLoop() const noexcept { return attitude_; }
    const control::AttitudeEstimatorOutput& estimate() const noexcept { return estimate_; }
    const control::AttitudeSetpoint& attitudeSetpoint() const noexcept { return setpoint_; }
    // The latest motion capture and reference from the ground station.
    const link::GroundToLeader& groundData() const noexcept { return ground_; }
    const link::LinkReceiver& groundReceiver() const noexcept { return ground_rx_; }
    const link::LinkReceiver& followerReceiver(int k) const noexcept { return follower_rx_[k]; }
    int followerCount() const noexcept { return follower_count_; }
    const FollowerLink& follower(int k) const noexcept { return followers_[k]; }

  private:
    void receiveLinks(hal::Nanoseconds now) noexcept;
    void estimateAttitude() noexcept;
    void updateModeAndPosition(hal::Nanoseconds now) noexcept;
    void attitudeAndAllocation() noexcept;
    void actuate(hal::Nanoseconds now) noexcept;
    void sendTelemetry(hal::Nanoseconds now) noexcept;

    void enterMode(Mode next, hal::Nanoseconds now) noexcept;
    // control.accel_match: the accelerometer through kinematic_'s lag, per slot.
    void updateMatchedForce(bool started, bool airborne) noexcept;
    control::ReferenceSample descentReference(hal::Nanoseconds now) const noexcept;
    control::Vec4 idleInput() const noexcept;

    const BoardConfig& config_;
    VehicleIo io_;
    ControlSetup setup_;
    std::uint64_t team_hash_;
    int own_id_;
    int own_index_;
    link::SenderStamp stamp_;

    control::PositionLoop position_loop_;
    // Motion capture differentiated twice by an input-free ESO (its q3 is the
    // acceleration): the estimator's reference for the accelerometer.
    control::ExtendedStateObserver kinematic_;
    bool kinematic_started_ = false;
    control::Vec3 inertial_acceleration_ = control::Vec3::Zero();
    // The accelerometer through kinematic_'s own lag (control.accel_match).
    bool accel_match_ = false;
    control::ExtendedStateObserver matched_;
    control::Vec3 accel_world_sum_ = control::Vec3::Zero();
    int accel_world_count_ = 0;
    control::Vec3 matched_force_world_ = control::Vec3::Zero();
    bool matched_valid_ = false;
    control::AttitudeEstimator estimator_;
    control::AttitudeLoop attitude_loop_;
    control::Mixer own_mixer_;
    control::ReferenceShaper shaper_;
    bool shaper_reset_ = false;
    control::BoundedAllocator bounded_;

    link::LinkReceiver ground_rx_;
    std::array<link::LinkReceiver, control::kMaxVehicles> follower_rx_;
    std::array<FollowerLink, control::kMaxVehicles> followers_{};
    int follower_count_ = 0;

    // Latest ground data.
    link::GroundToLeader ground_{};
    bool new_mocap_ = false;
    hal::Nanoseconds mocap_received_ = 0;
    bool mocap_ever_ = false;
    std::uint32_t last_command_sequence_ = 0;
    bool command_seen_ = false;
    GroundCommandKind pending_command_ = GroundCommandKind::kNone;
    link::LoopTiming loop_timing_{};

    // IMU and estimate.
    hal::ImuSample imu_{};
    std::int64_t ticks_without_imu_ = 0;  // see imuTickLimit
    bool imu_ever_ = false;
    static constexpr int kInitialAccelSamples = 100;  // 0.1 s at 1 kHz
    control::Vec3 initial_accel_sum_ = control::Vec3::Zero();
    int initial_accel_count_ = 0;
    control::AttitudeEstimatorOutput estimate_{};

    // Loops.
    control::PositionLoopOutput position_{};
    control::AttitudeSetpoint setpoint_{};
    control::AttitudeLoopOutput attitude_{};
    control::Vec3 applied_torque_ = control::Vec3::Zero();
    control::Vec3 applied_force_world_ = control::Vec3::Zero();
    control::MixerOutput own_mix_{};
    control::Vec3 descent_start_ = control::Vec3::Zero();
    hal::Nanoseconds descent_started_ = 0;
    double ground_height_ = 0.0;  // z of C resting on the ground, from mocap at arming
    hal::Nanoseconds low_since_ = -1;
    bool kill_latched_ = false;

    std::array<std::uint8_t, link::kMaxDatagramSize> buffer_{};
    LeaderStatus status_{};
};

}  // namespace rigidlift::firmware
