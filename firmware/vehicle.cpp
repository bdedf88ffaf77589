#include "firmware/vehicle.hpp"

namespace rigidlift::firmware {

Vehicle::Vehicle(const VehicleParams& params, const VehicleIo& io)
    : id_(params.id), role_(params.role) {
    if (role_ == Role::kLeader) {
        leader_.emplace(params.leader, io);
    } else {
        follower_.emplace(params.follower, io);
    }
}

void Vehicle::tick() noexcept {
    if (leader_) {
        leader_->tick();
    } else {
        follower_->tick();
    }
}

std::uint64_t Vehicle::ticks() const noexcept {
    return leader_ ? leader_->status().ticks : follower_->status().ticks;
}

const char* Vehicle::stateName() const noexcept {
    return leader_ ? modeName(leader_->status().mode)
                   : followerStateName(follower_->status().state);
}

bool Vehicle::airborne() const noexcept {
    return leader_ && airborneMode(leader_->status().mode);
}

bool Vehicle::flying() const noexcept {
    return leader_ && leader_->status().mode == Mode::kFlying;
}

bool Vehicle::armedOnGround() const noexcept {
    return leader_ && leader_->status().mode == Mode::kArmed;
}

bool Vehicle::followingLeader() const noexcept {
    return follower_ && follower_->status().state == FollowerState::kFollowing;
}

bool Vehicle::safeToExit() const noexcept {
    return leader_ ? leader_->status().mode == Mode::kDisarmed
                   : !follower_->status().motors_enabled;
}

void Vehicle::requestCommand(GroundCommandKind command) noexcept {
    if (leader_) leader_->requestCommand(command);
}

void Vehicle::stopMotorsNow() noexcept {
    if (leader_) {
        leader_->requestCommand(GroundCommandKind::kKill);
    } else {
        follower_->stopMotors();
    }
}

}  // namespace rigidlift::firmware
