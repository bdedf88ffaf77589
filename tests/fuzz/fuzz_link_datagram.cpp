// Link datagrams (firmware/link_protocol, firmware/link_receiver): any bytes
// a peer or a stranger can put in a UDP datagram. Invariants:
// - decode never reads outside the datagram (ASan) and never accepts a
//   datagram of another protocol version (the older layouts are refused);
// - an accepted datagram is canonical: re-encoding its message with its
//   header gives back exactly its bytes (so no two wire forms mean the same,
//   and no field escapes the range the encoder enforces);
// - the receiver judges it as decode does (accepted only what decodes).
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <variant>

#include "firmware/link_protocol.hpp"
#include "firmware/link_receiver.hpp"
#include "fuzz_check.hpp"

namespace lp = rigidlift::firmware::link;

namespace {

// The seeds' team hash and peer (tests/fuzz/make_seeds.cpp).
constexpr std::uint64_t kTeamHash = 0x0123456789ABCDEFull;
constexpr std::uint16_t kPeer = 1;

// The one place that calls the protocol's decoder: the authenticated version
// (a MAC after the payload, issue 15) changes this call and nothing else.
lp::DecodeResult decodeDatagram(std::span<const std::uint8_t> datagram) {
    return lp::decode(datagram);
}
lp::LinkReceiver::Reception receiveDatagram(lp::LinkReceiver& receiver,
                                            std::span<const std::uint8_t> datagram,
                                            rigidlift::hal::Nanoseconds now) {
    return receiver.receive(datagram, now);
}

std::size_t reencode(const lp::DecodeResult& r, std::span<std::uint8_t> out) {
    lp::SendHeader h;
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
    const lp::DecodeResult r = decodeDatagram(datagram);
    if (r.ok()) {
        RIGIDLIFT_FUZZ_CHECK(r.header.version == lp::kProtocolVersion,
                             "a datagram of another protocol version was accepted");
        RIGIDLIFT_FUZZ_CHECK(r.header.magic == lp::kMagic, "accepted without the magic");
        RIGIDLIFT_FUZZ_CHECK(r.message.index() == static_cast<std::size_t>(r.header.type),
                             "the message is not of the header's type");
        RIGIDLIFT_FUZZ_CHECK(size == lp::messageSize(r.header.type),
                             "accepted with another size than its type's");
        std::array<std::uint8_t, lp::kMaxDatagramSize> again{};
        const std::size_t n = reencode(r, again);
        RIGIDLIFT_FUZZ_CHECK(n == size,
                             "an accepted message does not re-encode (a field out of "
                             "the encoder's range)");
        RIGIDLIFT_FUZZ_CHECK(std::memcmp(again.data(), data, size) == 0,
                             "an accepted message re-encodes to other bytes (not canonical)");
    }
    // The receiver over the same bytes twice: decode's verdict, then a duplicate.
    lp::ReceiverConfig config;
    config.peer_id = kPeer;
    config.team_hash = kTeamHash;
    lp::LinkReceiver receiver(config);
    const auto first = receiveDatagram(receiver, datagram, 1'000'000'000);
    if (first.verdict == lp::Verdict::kAccepted) {
        RIGIDLIFT_FUZZ_CHECK(r.ok(), "the receiver accepted what decode rejects");
        const auto second = receiveDatagram(receiver, datagram, 1'001'000'000);
        RIGIDLIFT_FUZZ_CHECK(second.verdict == lp::Verdict::kDuplicate,
                             "the same datagram twice was not a duplicate");
    }
    RIGIDLIFT_FUZZ_CHECK(receiver.counters().datagrams >= 1, "a datagram went uncounted");
    return 0;
}
