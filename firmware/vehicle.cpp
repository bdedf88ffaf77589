#include "firmware/vehicle.hpp"

#include "firmware/config_error.hpp"

namespace rigidlift::firmware {

Vehicle::Vehicle(const BoardConfig& config, int vehicle_id, const VehicleIo& io) : id_(vehicle_id) {
    const VehicleEntry* me = config.findVehicle(vehicle_id);
    if (me == nullptr) {
        throw ConfigError(config.file, "vehicle",
                          "no vehicle with id " + std::to_string(vehicle_id) + " in the team file");
    }
    role_ = me->role;
    if (role_ == Role::kLeader) {
        leader_.emplace(config, io);
    } else {
        follower_.emplace(config, vehicle_id, io);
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
