// Link datagrams (firmware/link_protocol, firmware/link_receiver): any bytes
// a peer or a stranger can put in a UDP datagram. Invariants:
// - decode never reads outside the datagram (ASan) and never accepts a
//   datagram of another protocol version (the older layouts are refused);
// - an accepted datagram is canonical: re-encoding its message with its
//   header gives back exactly its bytes (so no two wire forms mean the same,
//   and no field escapes the range the encoder enforces);
// - the receiver judges it as decode does (accepted only what decodes);
// - the MAC is checked with the key of the direction the header names, so
//   the fuzzer's mutations of the seeds' signed datagrams reach it, and an
//   accepted datagram's MAC verified.
// Version 5's datagrams are authenticated (PROTOCOL.md): the seeds carry a
// valid MAC under fuzz_link_keys.hpp's team key.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <variant>

#include "firmware/link_protocol.hpp"
#include "firmware/link_receiver.hpp"
#include "fuzz_check.hpp"
#include "fuzz_link_keys.hpp"

namespace lp = rigidlift::firmware::link;

namespace {

using namespace rigidlift::fuzz;

// The sender id the header claims (the MAC key's), 0 if too short to say.
std::uint16_t claimedSender(std::span<const std::uint8_t> d) {
    return d.size() >= 10 ? static_cast<std::uint16_t>(d[8] | (d[9] << 8)) : 0;
}

// The one place that calls the protocol's decoder.
lp::DecodeResult decodeDatagram(std::span<const std::uint8_t> datagram, lp::MacKey& key) {
    key = linkKeyFrom(claimedSender(datagram));
    return lp::decode(datagram, kLinkTeamHash, key);
}
lp::LinkReceiver::Reception receiveDatagram(lp::LinkReceiver& receiver,
                                            std::span<const std::uint8_t> datagram,
                                            rigidlift::hal::Nanoseconds now) {
    return receiver.receive(datagram, now);
}

std::size_t reencode(const lp::DecodeResult& r, const lp::MacKey& key,
                     std::span<std::uint8_t> out) {
    lp::SendHeader h;
    h.key = &key;
    h.auth = r.auth;
    h.sender_id = r.header.sender_id;
    h.sequence = r.header.sequence;
    h.team_hash = r.header.team_hash;
    h.timestamp = r.header.timestamp;
    return std::visit(
        [&](const auto& m) -> std::size_t {
            if constexpr (std::is_same_v<std::decay_t<decltype(m)>, std::monostate>) {
                return 0;
            } else {
                return lp::encode(m, h, out);
            }
        },
        r.message);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::span<const std::uint8_t> datagram(data, size);
    lp::MacKey key;
    const lp::DecodeResult r = decodeDatagram(datagram, key);
    if (r.ok()) {
        RIGIDLIFT_FUZZ_CHECK(r.header.version == lp::kProtocolVersion,
                             "a datagram of another protocol version was accepted");
        RIGIDLIFT_FUZZ_CHECK(r.header.magic == lp::kMagic, "accepted without the magic");
        RIGIDLIFT_FUZZ_CHECK(r.message.index() == static_cast<std::size_t>(r.header.type),
                             "the message is not of the header's type");
        RIGIDLIFT_FUZZ_CHECK(size == lp::messageSize(r.header.type),
                             "accepted with another size than its type's");
        std::array<std::uint8_t, lp::kMaxDatagramSize> again{};
        const std::size_t n = reencode(r, key, again);
        RIGIDLIFT_FUZZ_CHECK(n == size,
                             "an accepted message does not re-encode (a field out of "
                             "the encoder's range)");
        RIGIDLIFT_FUZZ_CHECK(std::memcmp(again.data(), data, size) == 0,
                             "an accepted message re-encodes to other bytes (not canonical)");
    }
    // The receiver over the same bytes twice: decode's verdict, then a duplicate.
    lp::ReceiverConfig config;
    config.peer_id = kLinkPeer;
    config.own_id = kLinkReceiver;
    config.team_hash = kLinkTeamHash;
    config.credentials = {linkTeamKey(), kReceiverSession};
    lp::LinkReceiver receiver(config);
    const auto first = receiveDatagram(receiver, datagram, kReceiveTime);
    if (first.verdict == lp::Verdict::kAccepted) {
        RIGIDLIFT_FUZZ_CHECK(r.ok(), "the receiver accepted what decode rejects");
        const auto second = receiveDatagram(receiver, datagram, kReceiveTime + 1'000'000);
        RIGIDLIFT_FUZZ_CHECK(second.verdict == lp::Verdict::kDuplicate,
                             "the same datagram twice was not a duplicate");
    }
    RIGIDLIFT_FUZZ_CHECK(receiver.counters().datagrams >= 1, "a datagram went uncounted");
    return 0;
}
