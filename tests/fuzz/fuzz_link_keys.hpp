// The link fuzz target's team and its receiver: the seeds (make_seeds.cpp)
// are signed with these, so that the fuzzer starts from datagrams the MAC
// check accepts and explores everything behind it.
#pragma once

#include <cstdint>

#include "firmware/link_auth.hpp"
#include "firmware/link_credentials.hpp"

namespace rigidlift::fuzz {

inline constexpr std::uint64_t kLinkTeamHash = 0x0123456789ABCDEFull;
inline constexpr std::uint16_t kLinkPeer = 1;      // the receiver's peer
inline constexpr std::uint16_t kLinkReceiver = 2;  // every seed is signed for vehicle 2
inline constexpr std::uint64_t kReceiverSession = 0x00F0220000000002ull;
inline constexpr std::uint64_t kSenderSession = 0x5EED000000000001ull;
inline constexpr std::int64_t kReceiveTime = 1'000'000'000;  // the receiver's clock

inline firmware::link::TeamKey linkTeamKey() {
    firmware::link::TeamKey k{};
    for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(0xA0 ^ (3 * i));
    return k;
}

// The key of the direction `sender` -> kLinkReceiver.
inline firmware::link::MacKey linkKeyFrom(std::uint16_t sender) {
    return firmware::link::deriveMacKey(linkTeamKey(), sender, kLinkReceiver);
}

}  // namespace rigidlift::fuzz
