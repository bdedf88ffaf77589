// A follower (Section 4): applies the u_i the leader sends it through its own
// mixer and reports its health. It computes no control law of its own.
//
// Task table (every 1 kHz tick, in order; slow tasks on tick % 10 == offset):
//   1 kHz            receiveCommands   drain the leader link
//   1 kHz            checkImu          the IMU's health (reported to the leader)
//   1 kHz            actuate           mixer -> motors, or the command-loss behaviour
//   100 Hz, slot 0   sendHealth        FollowerHealth to the leader
//
// When commands stop arriving (judged on the follower's own clock):
//   - up to timeouts.command after the last one: keep applying it (link jitter);
//   - then, if the rotors were running: "command-loss descent": thrust ramps
//     linearly from the last f_i to zero over timeouts.command_hold, with zero
//     torques, then the motors stop. The leader, which no longer hears this
//     follower, has gone to failsafe; a team cannot hold attitude with a
//     vehicle missing, so the follower's part is to stop pushing gradually
//     rather than to hold a stale command forever or to cut at once;
//   - commands that arrive again are followed again at once.
// A kill command stops the motors at once and latches until the leader
// reports disarmed with the motors off.
#pragma once

#include <array>
#include <cstdint>

#include "control/mixer.hpp"
#include "firmware/board_config.hpp"
#include "firmware/link_protocol.hpp"
#include "firmware/link_receiver.hpp"
#include "firmware/vehicle_io.hpp"

namespace rigidlift::firmware {

enum class FollowerState : std::uint8_t { kIdle, kFollowing, kCommandLoss, kStopped, kKilled };

const char* followerStateName(FollowerState s) noexcept;

struct FollowerStatus {
    FollowerState state = FollowerState::kIdle;
    control::Vec4 u = control::Vec4::Zero();  // the u_i applied this tick
    bool motors_enabled = false;
    bool saturated = false;
    bool imu_healthy = false;
    std::uint32_t commands_received = 0;
    hal::Nanoseconds command_age = link::kNoCommandYet;
    std::uint64_t ticks = 0;
};

class FollowerCore {
  public:
    FollowerCore(const BoardConfig& config, int vehicle_id, const VehicleIo& io);

    void tick() noexcept;
    // The process is stopping (a second signal, or the shutdown timeout): the
    // motors stop now and stay stopped whatever the leader sends.
    void stopMotors() noexcept { local_stop_ = true; }

    const FollowerStatus& status() const noexcept { return status_; }
    const control::MixerOutput& mixer() const noexcept { return mix_; }
    const link::LinkReceiver& receiver() const noexcept { return rx_; }

  private:
    void receiveCommands(hal::Nanoseconds now) noexcept;
    void checkImu() noexcept;
    void actuate(hal::Nanoseconds now) noexcept;
    void sendHealth(hal::Nanoseconds now) noexcept;

    const BoardConfig& config_;
    VehicleIo io_;
    int id_;
    std::uint64_t team_hash_;
    link::SenderStamp stamp_;
    control::Mixer mixer_;
    link::LinkReceiver rx_;

    link::FollowerCommand command_{};
    std::uint32_t command_sequence_ = 0;
    hal::Nanoseconds command_time_ = 0;
    bool command_ever_ = false;
    control::Vec4 loss_start_u_ = control::Vec4::Zero();
    hal::Nanoseconds loss_started_ = 0;
    std::int64_t ticks_without_imu_ = 0;  // see imuTickLimit
    bool imu_ever_ = false;
    bool local_stop_ = false;

    control::MixerOutput mix_{};
    std::array<std::uint8_t, link::kMaxDatagramSize> buffer_{};
    FollowerStatus status_{};
};

}  // namespace rigidlift::firmware
