// A follower (Section 4): applies the u_i the leader sends it through its own
// mixer and reports its health. It computes no control law of its own.
//
// Task table (every 1 kHz tick, in order; slow tasks on tick % 10 == offset):
//   1 kHz            receiveCommands   drain the leader link (FollowerCommand, FollowerParams)
//   1 kHz            checkImu          the IMU's health (reported to the leader)
//   1 kHz            sendInertial      FollowerInertial to the leader: the tick's fresh IMU
//                                      sample, if any (the leader's standby attitude lane)
//   1 kHz            actuate           mixer -> motors, or the command-loss behaviour
//   100 Hz, slot 0   sendHealth        FollowerHealth to the leader
//
// The command-loss and kill machine is follower_machine.hpp. When commands
// stop arriving (judged on the follower's own clock):
//   - up to timeouts.command after the last one: keep applying it (link jitter);
//   - then, if the rotors were running: "command-loss descent": thrust ramps
//     linearly from the last f_i to zero over timeouts.command_hold, with zero
//     torques, then the motors stop. The leader, which no longer hears this
//     follower, has gone to failsafe; a team cannot hold attitude with a
//     vehicle missing, so the follower's part is to stop pushing gradually
//     rather than to hold a stale command forever or to cut at once;
//   - commands that arrive again are followed again at once.
// A kill command stops the motors at once and latches until the leader
// reports disarmed with the motors off. A follower boots latched the same way
// (awaiting_disarm): a process restarted while its team flies must not spin
// up mid-air on the share the leader was asking of a dead vehicle.
//
// Parameter push (PROTOCOL.md, FollowerParams): a FollowerParams for this
// follower with another revision than the one it runs is proposed to its
// tunables' DoubleBuffer (in force from the next tick boundary) only while its
// motors are off: not running last tick, and the latest fresh command does not
// enable them. Otherwise it is dropped and counted (params_refused); the leader
// sends it again. Its FollowerHealth reports the revision it runs.
#pragma once

#include <array>
#include <cstdint>

#include "base/double_buffer.hpp"
#include "control/mixer.hpp"
#include "firmware/flight_params.hpp"
#include "firmware/follower_machine.hpp"
#include "firmware/link_protocol.hpp"
#include "firmware/link_receiver.hpp"
#include "firmware/vehicle_io.hpp"

namespace rigidlift::firmware {

struct FollowerStatus {
    FollowerState state = FollowerState::kIdle;
    control::Vec4 u = control::Vec4::Zero();  // the u_i applied this tick
    bool motors_enabled = false;
    bool saturated = false;
    bool imu_healthy = false;
    hal::ImuFault imu_fault = hal::ImuFault::kStarting;  // the IMU driver's diagnosis
    hal::EscHealth esc{};                                // the ESC driver's diagnosis
    std::uint32_t commands_received = 0;
    hal::Nanoseconds command_age = link::kNoCommandYet;
    // FollowerParams pushes taken (proposed to the tunables) and refused
    // because the motors ran; a push of the revision in force counts as neither.
    std::uint32_t params_applied = 0;
    std::uint32_t params_refused = 0;
    std::uint64_t ticks = 0;
};

class FollowerCore {
  public:
    FollowerCore(const FollowerParams& params, const VehicleIo& io);

    void tick() noexcept;
    // The process is stopping (a second signal, or the shutdown timeout): the
    // motors stop now and stay stopped whatever the leader sends.
    void stopMotors() noexcept { local_stop_ = true; }
    // Another thread: new tunables, in force from the next tick boundary
    // (false while the previous proposal is still pending).
    bool proposeTunables(const FollowerTunables& t) noexcept { return tunables_.propose(t); }
    const FollowerTunables& tunables() const noexcept { return tunables_.current(); }

    const FollowerStatus& status() const noexcept { return status_; }
    const control::MixerOutput& mixer() const noexcept { return mix_; }
    const link::LinkReceiver& receiver() const noexcept { return rx_; }
    // FollowerHealth datagrams not sent (the link or the encoder refused).
    std::uint32_t sendFailures() const noexcept { return send_failures_; }
    // FollowerInertial datagrams not sent (the link or the encoder refused,
    // or the sample was older than link::kMaxInertialAge at send).
    std::uint32_t inertialSendFailures() const noexcept { return inertial_send_failures_; }
    // The leader's latest command (fresh or not; all zero before the first):
    // the runtime's status file tells from its leader_mode whether the team flies.
    const link::FollowerCommand& lastCommand() const noexcept { return command_; }

  private:
    void receiveCommands(hal::Nanoseconds now) noexcept;
    void takeParams(const link::FollowerParams& p, hal::Nanoseconds now) noexcept;
    bool motorsOff(hal::Nanoseconds now) const noexcept;
    void checkImu() noexcept;
    void sendInertial(hal::Nanoseconds now) noexcept;
    void actuate(hal::Nanoseconds now) noexcept;
    void sendHealth(hal::Nanoseconds now) noexcept;

    FollowerParams params_;
    base::DoubleBuffer<FollowerTunables> tunables_;
    VehicleIo io_;
    link::SenderStamp stamp_;
    control::Mixer mixer_;
    link::LinkReceiver rx_;
    std::uint32_t send_failures_ = 0;
    std::uint32_t inertial_send_failures_ = 0;
    FollowerMachine machine_;

    link::FollowerCommand command_{};
    std::uint32_t command_sequence_ = 0;
    hal::Nanoseconds command_time_ = 0;
    bool command_ever_ = false;
    std::int64_t ticks_without_imu_ = 0;  // see FollowerParams::imu_tick_limit
    bool imu_ever_ = false;
    // This tick's fresh sample (checkImu), streamed by sendInertial.
    hal::ImuSample sample_{};
    bool sample_fresh_ = false;
    std::uint32_t sample_sequence_ = 0;  // fresh samples since boot
    bool local_stop_ = false;

    control::MixerOutput mix_{};
    std::array<std::uint8_t, link::kMaxDatagramSize> buffer_{};
    FollowerStatus status_{};
};

}  // namespace rigidlift::firmware
