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

}  // namespace rigidlift::firmware
