// What a vehicle or the ground station needs to authenticate its datagrams
// (PROTOCOL.md, "Authentication"): the team's secret key, read once at boot
// from the team key file (firmware/config/team_key.hpp), and a session nonce
// drawn at random at every boot. The flight core only receives these values;
// reading the file and drawing the nonce happen in the composers.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace rigidlift::firmware::link {

// A team key is 32 random bytes (256 bits), the master key from which every
// direction's MAC key is derived.
inline constexpr std::size_t kTeamKeyBytes = 32;
using TeamKey = std::array<std::uint8_t, kTeamKeyBytes>;

struct Credentials {
    TeamKey key{};
    // Random at every boot, never 0 (0 means "no session heard yet" on the wire).
    std::uint64_t session = 0;
};

}  // namespace rigidlift::firmware::link
