// The link's message authentication code (PROTOCOL.md, "Authentication").
//
// Every datagram carries a 16-byte tag: keyed BLAKE2b (libsodium's
// crypto_generichash) with a 16-byte output, over the header, the payload and
// the auth fields. Each direction of each link has its own 32-byte key,
// derived from the team key with libsodium's crypto_kdf (itself BLAKE2b) for
// the pair (sender id, receiver id): a datagram the leader signed for
// follower 2 does not verify at follower 3, at the ground station or back at
// the leader. Why BLAKE2b rather than HMAC-SHA-256: one keyed pass instead of
// HMAC's two hash invocations (a datagram of 100 to 350 bytes is one to three
// 128-byte blocks), a native output length (a 16-byte BLAKE2b is its own
// function, not a truncation, so shorter tags are domain-separated), and no
// dependence on SHA instructions, which neither the Aero's Atom (Airmont) nor
// every Cortex-A core has. scripts/bench measures both.
//
// Runs on the 1 kHz path: no heap, no exceptions, no system calls
// (crypto_generichash and crypto_verify_16 only compute). deriveMacKey() calls
// sodium_init(), so the first one must run at boot.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "firmware/link_credentials.hpp"

namespace rigidlift::firmware::link {

inline constexpr std::size_t kMacKeyBytes = 32;
inline constexpr std::size_t kMacBytes = 16;  // 128 bits; MAVLink 2 signing uses 48

struct MacKey {
    std::array<std::uint8_t, kMacKeyBytes> bytes{};
};
using MacTag = std::array<std::uint8_t, kMacBytes>;

// The key of the direction sender -> receiver (vehicle ids; 0 = ground station).
MacKey deriveMacKey(const TeamKey& team_key, std::uint16_t sender, std::uint16_t receiver) noexcept;

// The tag of `covered` under `key`.
MacTag computeMac(const MacKey& key, std::span<const std::uint8_t> covered) noexcept;

// Constant-time comparison of `tag` with the tag of `covered`.
bool verifyMac(const MacKey& key, std::span<const std::uint8_t> covered,
               std::span<const std::uint8_t, kMacBytes> tag) noexcept;

}  // namespace rigidlift::firmware::link
