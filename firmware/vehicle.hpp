// One vehicle's firmware: reads its role from the team file at boot and runs
// the leader's or the follower's task table each 1 kHz tick. The board runtime
// and the simulator both drive exactly this class.
#pragma once

#include <optional>

#include "firmware/board_config.hpp"
#include "firmware/follower.hpp"
#include "firmware/leader.hpp"
#include "firmware/vehicle_io.hpp"

namespace rigidlift::firmware {

class Vehicle {
  public:
    // Throws ConfigError when `vehicle_id` is not in the team file (boot time).
    Vehicle(const BoardConfig& config, int vehicle_id, const VehicleIo& io);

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
