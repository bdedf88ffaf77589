// The simulators' team key and session nonces (issue 15): a throw-away key
// per run, held in memory only, shared by every role and the ground station
// of the run, each with its own session nonce (link_credentials.hpp).
//
// The lockstep simulator derives them from the run's seed, so that a run is
// the same byte for byte for a seed (scripts/lockstep-digest), the bytes on
// its simulated links included; the key never leaves the process, so being
// predictable from the seed costs nothing. The UDP team (timing benchmarks)
// draws them at random.
#pragma once

#include <array>
#include <cstdint>

#include "control/math.hpp"
#include "firmware/link_credentials.hpp"

namespace rigidlift::firmware::sil {

struct SimCredentials {
    link::TeamKey key{};
    // Vehicle i (team-file order) and the ground station: distinct, never 0.
    std::array<std::uint64_t, control::kMaxVehicles> vehicle_session{};
    std::uint64_t ground_session = 0;

    link::Credentials vehicle(int team_index) const {
        return {key, vehicle_session[static_cast<std::size_t>(team_index)]};
    }
    link::Credentials ground() const { return {key, ground_session}; }
};

// key = BLAKE2b-256("rigidlift lockstep SIL team key" || seed, little-endian);
// sessions base + 1 + i for vehicle i and base + 1 + kMaxVehicles for the
// ground station, with base the first 8 bytes of
// BLAKE2b-128("rigidlift lockstep SIL sessions" || seed) below 2^63, so that
// none wraps to 0 and no two are equal.
SimCredentials seededCredentials(std::uint64_t seed);

// A random key and random, distinct, non-zero sessions (libsodium).
SimCredentials randomCredentials();

}  // namespace rigidlift::firmware::sil
