// The devices one vehicle's firmware talks to, passed in (no singletons): the
// board runtime hands in hal/linux backends, the simulator hal/host models.
#pragma once

#include <array>

#include "control/math.hpp"
#include "hal/clock.hpp"
#include "hal/datagram_link.hpp"
#include "hal/imu.hpp"
#include "hal/motors.hpp"

namespace rigidlift::firmware {

struct VehicleIo {
    const hal::Clock* clock = nullptr;
    hal::Imu* imu = nullptr;
    hal::Motors* motors = nullptr;
    // Leader: the ground station's link. Followers: unused.
    hal::DatagramLink* ground = nullptr;
    // Leader: one link per follower, in the team file's order (the leader's own
    // slot skipped). Follower: peers[0] is its link to the leader.
    std::array<hal::DatagramLink*, control::kMaxVehicles> peers{};
    // Leader: when the peers are views of one batched transport (the board's
    // team socket, hal/linux/udp_team_socket.hpp), that transport: polled at
    // the start of receiveLinks, flushed after the tick's last send to a
    // follower. Null when each peer sends and receives on its own (the
    // simulator's links, UdpLink).
    hal::DatagramBatch* peer_batch = nullptr;
};

}  // namespace rigidlift::firmware
