// One vehicle's firmware: the leader's or the follower's task table, chosen
// at boot from the team file (firmware/config/role_params.hpp builds the
// VehicleParams), run each 1 kHz tick. The board runtime and the simulator
// both drive exactly this class.
#pragma once

#include <optional>

#include "firmware/flight_params.hpp"
#include "firmware/follower.hpp"
#include "firmware/leader.hpp"
#include "firmware/vehicle_io.hpp"

namespace rigidlift::firmware {

class Vehicle {
  public:
    Vehicle(const VehicleParams& params, const VehicleIo& io);

    Role role() const noexcept { return role_; }
    int id() const noexcept { return id_; }
    void tick() noexcept;

    const LeaderCore* leader() const noexcept { return leader_ ? &*leader_ : nullptr; }
    const FollowerCore* follower() const noexcept { return follower_ ? &*follower_ : nullptr; }
    // For the runtime's local commands (shutdown); null for the other role.
    LeaderCore* leaderMutable() noexcept { return leader_ ? &*leader_ : nullptr; }
    FollowerCore* followerMutable() noexcept { return follower_ ? &*follower_ : nullptr; }

  private:
    int id_;
    Role role_;
    std::optional<LeaderCore> leader_;
    std::optional<FollowerCore> follower_;
};

}  // namespace rigidlift::firmware
