// One vehicle's firmware: the leader's or the follower's task table, chosen
// at boot from the team file (firmware/config/role_params.hpp builds the
// VehicleParams), run each 1 kHz tick. The board runtime and the simulator
// both drive exactly this class.
#pragma once

#include <cstdint>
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

    // The role behind one interface (the shutdown sequence, the runtime).
    std::uint64_t ticks() const noexcept;
    // The leader's mode or the follower's state.
    const char* stateName() const noexcept;
    // Leader: airborne (flying, landing, failsafe); flying; armed on the ground.
    bool airborne() const noexcept;
    bool flying() const noexcept;
    bool armedOnGround() const noexcept;
    // Follower: following the leader's commands with its motors running.
    bool followingLeader() const noexcept;
    // Leader: the mode is disarmed. Follower: its motors are off.
    bool safeToExit() const noexcept;
    // Leader: a command as the ground station's; a follower has none.
    void requestCommand(GroundCommandKind command) noexcept;
    // Leader: kill (the followers get it with the next command). Follower:
    // motors off now and whatever the leader sends.
    void stopMotorsNow() noexcept;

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
