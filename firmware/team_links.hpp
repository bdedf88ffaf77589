// The receive and authentication set-up of one of a role's links, from the
// team identity it booted with: the same for the leader's links, a
// follower's and the ground station's.
#pragma once

#include <cstdint>

#include "firmware/flight_params.hpp"
#include "firmware/link_receiver.hpp"

namespace rigidlift::firmware {

inline link::ReceiverConfig linkConfig(std::uint64_t team_hash,
                                       const link::Credentials& credentials, std::uint16_t own_id,
                                       std::uint16_t peer_id) noexcept {
    link::ReceiverConfig c;
    c.peer_id = peer_id;
    c.own_id = own_id;
    c.team_hash = team_hash;
    c.credentials = credentials;
    return c;
}

inline link::ReceiverConfig linkConfig(const TeamIdentity& team, std::uint16_t own_id,
                                       std::uint16_t peer_id) noexcept {
    return linkConfig(team.team_hash, team.credentials, own_id, peer_id);
}

}  // namespace rigidlift::firmware
