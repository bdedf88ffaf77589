// The leader (Section 4): takes motion capture and the reference from the
// ground station at 100 Hz, runs the position loop at 100 Hz and estimation,
// the attitude loop and the allocation at 1 kHz on its own IMU, applies its own
// u_1 and sends every follower its u_i each 1 kHz tick.
//
// This class is the shell: it moves data between the links and the parts
// that do the work, each with its own unit tests:
//   LeaderEstimation   (leader_estimation.hpp)  alignment, attitude, mocap acceleration
//   FlightSupervisor   (flight_supervisor.hpp)  modes, landed, descent, kill latch
//   TeamController     (control/team_controller.hpp)  f_d -> R_d -> tau -> u
//
// Task table (run by tick(), in this order every 1 kHz tick; "slow" tasks on
// the ticks with base::inSlowSlot(tick, slot)):
//   1 kHz            receiveLinks        poll the follower links' batch (if any), drain
//                                        ground and follower links
//   1 kHz            estimateAttitude    IMU -> LeaderEstimation; the first follower's
//                                        FollowerInertial (drained above) -> StandbyLane;
//                                        the attitude lane in use
//   100 Hz, slot 0   superviseAndPosition  FlightSupervisor, then TeamController::positionStep
//   1 kHz            attitudeAndAllocation  TeamController::attitudeStep (or groundStep)
//   1 kHz            actuate             own mixer -> motors, FollowerCommand to each follower
//   100 Hz, slot 2   pushFollowerParams  FollowerParams: 10 Hz (every 10th slot) to each
//                                        follower that has not confirmed the current revision,
//                                        1 Hz (every 100th) to those that have
//   1 kHz            flush of the follower links' batch (if any): what actuate and
//                                        pushFollowerParams queued goes out in one system call
//   100 Hz, slot 5   sendTelemetry (leader_reports.cpp)       to the ground station, then one
//   ParamChanged while
//                                        a new revision's changes are being reported
//
// Parameter push (PROTOCOL.md): the followers run on FollowerTunables the
// leader pushes. The revision pushed is LeaderTunables::followers.revision of
// the last applied set that changed a follower's value (a set that changes
// only the leader's gains keeps the one the followers confirmed, so it never
// needs a push). A follower confirms by reporting that revision in its
// FollowerHealth; the team arms only when every follower is alive and has
// confirmed (ModeConditions::followers_configured, kFailParams).
//
// Attitude lanes (issue 15): the attitude loop flies on the leader's own lane
// (its IMU) or on the standby lane (standby_lane.hpp, the first follower's
// IMU stream). It switches to the standby lane when, airborne, the own IMU is
// unhealthy (LeaderStatus::imu_healthy false: stuck, missing, faulted) and the
// standby lane is ready (fresh samples, the follower's IMU healthy, aligned,
// converged), and stays on it while it is usable until the team is on the
// ground again: the own estimator, held or fed a stuck sensor meanwhile, is
// not trusted again in that flight. The IMU fault still latches the failsafe
// (a failure bit as before); the descent is flown on the follower's IMU. With
// no usable standby lane the loop flies on the own lane, as before.
#pragma once

#include <array>
#include <cstdint>

#include "base/double_buffer.hpp"
#include "control/mixer.hpp"
#include "control/team_controller.hpp"
#include "firmware/flight_params.hpp"
#include "firmware/flight_supervisor.hpp"
#include "firmware/leader_estimation.hpp"
#include "firmware/link_protocol.hpp"
#include "firmware/link_receiver.hpp"
#include "firmware/modes.hpp"
#include "firmware/standby_lane.hpp"
#include "firmware/vehicle_io.hpp"

namespace rigidlift::firmware {

// Which estimate the attitude loop flies on.
enum class AttitudeLane : std::uint8_t {
    kOwn = 0,      // the leader's IMU (LeaderEstimation)
    kStandby = 1,  // the first follower's IMU stream (StandbyLane)
};

struct FollowerLink {
    int id = 0;
    int team_index = 0;  // index in the team file (column block of A)
    link::FollowerHealth health{};
    bool heard = false;
    bool params_confirmed = false;  // alive and reports the pushed revision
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
    AttitudeLane lane = AttitudeLane::kOwn;  // the estimate the attitude loop flies on
    bool standby_ready = false;              // StandbyLane::ready() this tick
    bool followers_ok = false;
    bool escs_ok = false;  // no ESC fault on any vehicle
    // Every follower alive and confirmed params_revision; else the id of the
    // first that did not (0 when all did).
    bool params_confirmed = false;
    int unconfirmed_follower = 0;
    std::uint32_t params_revision = 0;  // of the FollowerTunables pushed to the followers
    hal::ImuFault imu_fault = hal::ImuFault::kStarting;  // the own IMU driver's diagnosis
    hal::EscHealth own_esc{};                            // the own ESC driver's diagnosis
    int esc_fault_vehicle = 0;  // id of a vehicle with an ESC fault (the first), 0 for none
    // Rotors the bounded allocator holds at 0, per vehicle in team-file order
    // (control::RotorsOut), latched from the fault until disarmed.
    control::RotorsOut rotors_out{};
    bool landed = false;
    std::uint64_t ticks = 0;
};

class LeaderCore {
  public:
    LeaderCore(const LeaderParams& params, const VehicleIo& io);

    // One 1 kHz tick: runs the task table above. No heap, no blocking, no lock.
    void tick() noexcept;

    // A command from the vehicle itself rather than the ground station (the
    // runtime's SIGTERM: land, a second one: kill). Runs at the next 100 Hz
    // slot exactly as the ground station's would.
    void requestCommand(GroundCommandKind command) noexcept { supervisor_.request(command); }
    // The runtime's loop timing, reported in the telemetry.
    void setLoopTiming(const link::LoopTiming& timing) noexcept { loop_timing_ = timing; }
    // Another thread: new tunables, in force from the next tick boundary
    // (false while the previous proposal is still pending).
    bool proposeTunables(const LeaderTunables& t) noexcept { return tunables_.propose(t); }
    // Another thread: proposals dropped because they need the team disarmed and it was not.
    unsigned tunablesRejected() const noexcept { return tunables_.rejected(); }
    bool tunablesPending() const noexcept { return tunables_.pending(); }
    // Another thread: takes back a proposal the 1 kHz thread has not claimed
    // (true); false once it has (see base::DoubleBuffer::withdraw).
    bool withdrawTunables() noexcept { return tunables_.withdraw(); }
    const LeaderTunables& tunables() const noexcept { return tunables_.current(); }
    // The tick whose task table first ran on tunables() (0: the boot set).
    std::uint64_t tunablesTick() const noexcept { return tunables_tick_; }
    // What the followers are pushed and must confirm (see the header comment).
    const FollowerTunables& pushedFollowerTunables() const noexcept { return pushed_; }

    const LeaderStatus& status() const noexcept { return status_; }
    const control::MixerOutput& ownMixer() const noexcept { return own_mix_; }
    const control::PositionLoopOutput& positionLoop() const noexcept {
        return controller_.position();
    }
    const control::AttitudeLoopOutput& attitudeLoop() const noexcept {
        return controller_.attitude();
    }
    // The estimate in use (status().lane): the own lane's or the standby's.
    const control::AttitudeEstimatorOutput& estimate() const noexcept {
        return status_.lane == AttitudeLane::kStandby ? standby_.estimate()
                                                      : estimation_.estimate();
    }
    const StandbyLane& standbyLane() const noexcept { return standby_; }
    // R_d as the attitude loop tracks it: eq. 15's with the tilt trim.
    control::Mat3 trackedAttitude() const noexcept { return controller_.trackedRotation(); }
    const control::Vec3& tiltTrim() const noexcept { return controller_.tiltTrim(); }
    // The latest motion capture and reference from the ground station.
    const link::GroundToLeader& groundData() const noexcept { return ground_; }
    const link::LinkReceiver& groundReceiver() const noexcept { return ground_rx_; }
    const link::LinkReceiver& followerReceiver(int k) const noexcept { return follower_rx_[k]; }
    int followerCount() const noexcept { return follower_count_; }
    std::uint32_t groundSendFailures() const noexcept { return ground_send_failures_; }
    // Refused sends, and those a batched link accepted and then failed to send.
    std::uint32_t followerSendFailures(int k) const noexcept;
    const FollowerLink& follower(int k) const noexcept { return followers_[k]; }
    const LeaderParams& params() const noexcept { return params_; }

  private:
    // The current tunables into the parts (a tick boundary: nothing runs).
    void applyTunables() noexcept;
    void receiveLinks(hal::Nanoseconds now) noexcept;
    void estimateAttitude() noexcept;
    void selectLane() noexcept;
    void superviseAndPosition(hal::Nanoseconds now) noexcept;
    void attitudeAndAllocation() noexcept;
    void actuate(hal::Nanoseconds now) noexcept;
    void pushFollowerParams(hal::Nanoseconds now) noexcept;
    void sendTelemetry(hal::Nanoseconds now) noexcept;
    void sendParamChanged(hal::Nanoseconds now) noexcept;

    LeaderParams params_;
    base::DoubleBuffer<LeaderTunables> tunables_;
    std::uint64_t tunables_tick_ = 0;
    FollowerTunables pushed_{};  // revision 0 until the constructor's applyTunables
    // ParamChanged messages still to send of the current revision's changes
    // (kParamChangedRounds rounds over LeaderTunables::changes).
    int param_changes_left_ = 0;
    VehicleIo io_;
    int own_index_;
    link::SenderStamp stamp_;  // the ground link's
    // One per follower link, so that each follower sees its own gapless
    // sequence of FollowerCommands and FollowerParams.
    std::array<link::SenderStamp, control::kMaxVehicles> follower_stamps_{};

    LeaderEstimation estimation_;
    StandbyLane standby_;  // on followers_[0]'s FollowerInertial
    FlightSupervisor supervisor_;
    control::Mixer own_mixer_;  // before controller_, which takes its matrix
    control::TeamController controller_;

    link::LinkReceiver ground_rx_;
    std::array<link::LinkReceiver, control::kMaxVehicles> follower_rx_;
    std::array<FollowerLink, control::kMaxVehicles> followers_{};
    // FollowerParams header sequence per follower: each follower's stream has
    // no gaps although most sends go to only some of them.
    std::array<std::uint32_t, control::kMaxVehicles> params_sequence_{};
    int follower_count_ = 0;
    std::uint32_t drain_bound_ticks_ = 0;  // ticks a receive loop stopped at its bound
    // Datagrams not sent (the link refused, or the encoder did), per link.
    std::uint32_t ground_send_failures_ = 0;
    std::array<std::uint32_t, control::kMaxVehicles> follower_send_failures_{};

    // Latest ground data.
    link::GroundToLeader ground_{};
    hal::Nanoseconds mocap_received_ = 0;
    bool mocap_ever_ = false;
    std::uint32_t last_command_sequence_ = 0;
    bool command_seen_ = false;
    link::LoopTiming loop_timing_{};

    control::MixerOutput own_mix_{};
    std::array<std::uint8_t, link::kMaxDatagramSize> buffer_{};
    LeaderStatus status_{};
};

}  // namespace rigidlift::firmware
