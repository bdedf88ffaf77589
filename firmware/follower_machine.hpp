// A follower's command-loss and kill machine, pure: the leader's latest
// command and how old it is in, the u_i to apply and whether the motors run
// out. No clock of its own, no I/O, so every path is tested (follower.hpp
// says what each state means for the team).
//
//   awaiting_disarm after boot: motors off until the leader has been heard
//                   disarmed with its motors off. A process restarted in
//                   flight (systemd's Restart=on-failure, docs/service.md)
//                   must not spin up mid-air on a command meant for a
//                   vehicle that was dead: the team's thrust would step
//                   without the leader deciding it
//   idle/following  the leader's command, while it is at most
//                   command_timeout old (link jitter is ridden through)
//   command_loss    commands stopped while following: thrust ramps linearly
//                   from the last f_i to zero over command_hold, zero torques,
//                   then stopped. Commands that come back are followed at once
//   stopped         motors off (the ramp ended, or the process stops them)
//   killed          a kill command: motors off at once, latched until the
//                   leader reports disarmed with its motors off
#pragma once

#include <array>
#include <cstdint>

#include "control/math.hpp"
#include "firmware/link_protocol.hpp"
#include "hal/clock.hpp"

namespace rigidlift::firmware {

enum class FollowerState : std::uint8_t {
    kIdle,
    kFollowing,
    kCommandLoss,
    kStopped,
    kKilled,
    kAwaitingDisarm,
};

const char* followerStateName(FollowerState s) noexcept;

struct FollowerMachineParams {
    hal::Nanoseconds command_timeout = 0;  // timeouts.command
    double command_hold = 0.0;             // s, > 0: timeouts.command_hold, the ramp's length
};

struct FollowerMachineOutput {
    FollowerState state = FollowerState::kIdle;
    control::Vec4 u = control::Vec4::Zero();  // u_i to apply
    bool motors_enabled = false;
};

class FollowerMachine {
  public:
    // `params` are the ones in force this tick (run-time tunable); `command` is the latest from the
    // leader (null: none yet) and `command_age` how old it is on this follower's clock;
    // `local_stop`: the process stops the motors whatever the leader says.
    const FollowerMachineOutput& step(const FollowerMachineParams& params, hal::Nanoseconds now,
                                      const link::FollowerCommand* command,
                                      hal::Nanoseconds command_age, bool local_stop) noexcept;

    const FollowerMachineOutput& output() const noexcept { return out_; }

  private:
    FollowerMachineOutput out_{FollowerState::kAwaitingDisarm};
    control::Vec4 loss_start_u_ = control::Vec4::Zero();
    hal::Nanoseconds loss_started_ = 0;
};

}  // namespace rigidlift::firmware
