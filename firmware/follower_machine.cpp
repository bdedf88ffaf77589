#include "firmware/follower_machine.hpp"

#include <algorithm>

#include "base/time.hpp"

namespace rigidlift::firmware {

const char* followerStateName(FollowerState s) noexcept {
    switch (s) {
        case FollowerState::kIdle:
            return "idle";
        case FollowerState::kFollowing:
            return "following";
        case FollowerState::kCommandLoss:
            return "command_loss";
        case FollowerState::kStopped:
            return "stopped";
        case FollowerState::kKilled:
            return "killed";
        case FollowerState::kAwaitingDisarm:
            return "awaiting_disarm";
    }
    return "unknown";
}

const FollowerMachineOutput& FollowerMachine::step(const FollowerMachineParams& params,
                                                   hal::Nanoseconds now,
                                                   const link::FollowerCommand* command,
                                                   hal::Nanoseconds command_age,
                                                   bool local_stop) noexcept {
    const bool fresh = command != nullptr && command_age <= params.command_timeout;
    FollowerState& state = out_.state;
    control::Vec4 u = control::Vec4::Zero();
    bool enabled = false;

    if (fresh && command->kill) {
        state = FollowerState::kKilled;
    } else if (state == FollowerState::kKilled || state == FollowerState::kAwaitingDisarm) {
        // Latched until the leader says disarmed with its motors off.
        if (fresh && !command->motors_enabled && command->leader_mode == link::Mode::kDisarmed)
            state = FollowerState::kIdle;
    } else if (fresh) {
        state = command->motors_enabled ? FollowerState::kFollowing : FollowerState::kIdle;
        for (int j = 0; j < 4; ++j) u(j) = command->u[j];
        enabled = command->motors_enabled;
    } else if (state == FollowerState::kFollowing) {
        state = FollowerState::kCommandLoss;
        loss_started_ = now;
        loss_start_u_ = out_.u;
    }

    if (local_stop) {
        state = FollowerState::kStopped;
        enabled = false;
        u.setZero();
    }

    if (state == FollowerState::kCommandLoss) {
        const double elapsed = base::toSeconds(now - loss_started_);
        const double fraction = std::clamp(1.0 - elapsed / params.command_hold, 0.0, 1.0);
        u = control::Vec4(fraction * loss_start_u_(0), 0.0, 0.0, 0.0);
        enabled = fraction > 0.0;
        if (!enabled) state = FollowerState::kStopped;
    }
    out_.u = u;
    out_.motors_enabled = enabled;
    return out_;
}

}  // namespace rigidlift::firmware
