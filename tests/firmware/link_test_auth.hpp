// Authentication for tests that build or read link datagrams by hand: a
// fixed team key, the MAC keys of its directions, and headers signed with
// them (PROTOCOL.md, "Authentication"). No heap: the keys live in a fixed
// static table, so CppUTest's leak check stays quiet.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "firmware/link_protocol.hpp"

namespace rigidlift::test {

// Any 32 bytes serve; these are distinct so a swapped byte shows.
inline const firmware::link::TeamKey& testTeamKey() {
    static const firmware::link::TeamKey key = [] {
        firmware::link::TeamKey k{};
        for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(0x40 + 7 * i);
        return k;
    }();
    return key;
}

inline firmware::link::Credentials testCredentials(std::uint64_t session) {
    return firmware::link::Credentials{testTeamKey(), session};
}

// The MAC key of the direction sender -> receiver under testTeamKey().
inline const firmware::link::MacKey& testMacKey(std::uint16_t sender, std::uint16_t receiver) {
    struct Entry {
        std::uint16_t sender;
        std::uint16_t receiver;
        bool used;
        firmware::link::MacKey key;
    };
    static std::array<Entry, 32> table{};
    for (Entry& e : table)
        if (e.used && e.sender == sender && e.receiver == receiver) return e.key;
    for (Entry& e : table) {
        if (e.used) continue;
        e = {sender, receiver, true, firmware::link::deriveMacKey(testTeamKey(), sender, receiver)};
        return e.key;
    }
    return table[0].key;  // more than 32 directions: no test needs that many
}

inline constexpr std::uint64_t kTestSession = 0x5E5510A5E5510A01ull;

// `h` signed for `receiver`, with the auth fields `auth` (by default a
// session of the sender and no echo).
inline firmware::link::SendHeader signedFor(firmware::link::SendHeader h, std::uint16_t receiver,
                                            firmware::link::AuthFields auth = {kTestSession, 0,
                                                                               0}) {
    h.key = &testMacKey(h.sender_id, receiver);
    h.auth = auth;
    return h;
}

}  // namespace rigidlift::test
