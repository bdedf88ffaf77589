#include "firmware/link_protocol.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <type_traits>

#include "base/little_endian.hpp"
#include "firmware/crc32c.hpp"
#include "firmware/link_field_codec.hpp"
#include "firmware/link_layout.hpp"

namespace rigidlift::firmware::link {

namespace {

using codec::Decoder;
using codec::Encoder;
using layout::FieldSpec;
using layout::Layout;
using layout::WireType;

// Every table tiles its payload exactly and fits its members (link_layout.hpp).
template <class... T>
constexpr bool everyTableChecks(layout::TypeList<T...>) {
    return (layout::checkTable<T>() && ...);
}
static_assert(everyTableChecks(layout::Messages{}));
static_assert(layout::checkTable<Header>() && layout::checkTable<FollowerLinkStatus>());
static_assert(std::variant_size_v<Message> == 1 + 8, "one alternative per message type");
static_assert(layout::kSize<Header> == kHeaderSize);
static_assert(layout::checkTable<AuthFields>() && layout::kSize<AuthFields> == kAuthFieldsSize);
static_assert(kAuthTagLength <= 0xFF, "auth_tag_length is one byte");
static_assert(layout::kLargestMessage <= kMaxDatagramSize);

// Payload sizes indexed by type code (slot 0 and unknown codes: 0).
template <class... T>
constexpr std::array<std::size_t, kMessageTypeSlots> payloadSizes(layout::TypeList<T...>) {
    std::array<std::size_t, kMessageTypeSlots> sizes{};
    ((sizes[static_cast<std::size_t>(layout::kTypeOf<T>)] = layout::kSize<T>), ...);
    return sizes;
}
constexpr auto kPayloadSizes = payloadSizes(layout::Messages{});

// Header, payload from T's table, the auth fields, the MAC over everything
// before it, then the CRC over everything before that. Returns the message
// size; 0 without a key or session, when `out` is too small or a field cannot
// be represented (the contents of `out` are then unspecified).
template <class T>
std::size_t encodeMessage(const T& m, const SendHeader& sent,
                          std::span<std::uint8_t> out) noexcept {
    constexpr std::size_t kPayload = layout::kSize<T>;
    constexpr std::size_t kSize = layout::kMessageSize<T>;
    constexpr std::size_t kMacAt = kHeaderSize + kPayload + kAuthFieldsSize;
    if (out.size() < kSize || sent.key == nullptr || sent.auth.session == 0) return 0;
    const std::span<std::uint8_t> message = out.first(kSize);
    std::fill(message.begin(), message.end(), std::uint8_t{0});
    Header h;
    h.magic = kMagic;
    h.version = kProtocolVersion;
    h.type = layout::kTypeOf<T>;
    h.flags = kFlagAuthTagFollows;
    h.auth_tag_length = static_cast<std::uint8_t>(kAuthTagLength);
    h.sender_id = sent.sender_id;
    h.payload_length = static_cast<std::uint16_t>(kPayload);
    h.sequence = sent.sequence;
    h.team_hash = sent.team_hash;
    h.timestamp = sent.timestamp;
    Encoder header(message.first(kHeaderSize));
    Layout<Header>::fields(header, h);
    Encoder payload(message.subspan(kHeaderSize, kPayload));
    Layout<T>::fields(payload, m);
    Encoder auth(message.subspan(kHeaderSize + kPayload, kAuthFieldsSize));
    Layout<AuthFields>::fields(auth, sent.auth);
    if (!header.ok() || !payload.ok() || !auth.ok()) return 0;
    const MacTag tag = computeMac(*sent.key, message.first(kMacAt));
    std::copy(tag.begin(), tag.end(), message.begin() + kMacAt);
    base::LittleEndianWriter crc(message.last(kCrcSize));
    crc.u32(crc32c(message.first(kSize - kCrcSize)));
    return kSize;
}

// Decodes the payload as M; the message is kept only when every row passed.
template <class M>
void decodeAs(std::span<const std::uint8_t> payload, DecodeResult& res) noexcept {
    M m{};
    Decoder<M> d(payload);
    Layout<M>::fields(d, m);
    res.status = d.status();
    res.field_offset = static_cast<std::uint16_t>(d.badOffset());
    if (d.status() == DecodeStatus::kOk) res.message = m;
}

// Decodes the payload as the type whose code the header names (decodeImpl
// has checked that there is one and that the length is its payload's).
template <class... T>
void decodePayload(std::span<const std::uint8_t> payload, DecodeResult& res,
                   layout::TypeList<T...>) noexcept {
    (void)((res.header.type == layout::kTypeOf<T> && (decodeAs<T>(payload, res), true)) || ...);
}

DecodeResult decodeImpl(std::span<const std::uint8_t> d, const std::uint64_t* expected_hash,
                        const MacKey* key) noexcept {
    DecodeResult res;
    const std::size_t n = d.size();
    if (n > kMaxDatagramSize) {
        res.status = DecodeStatus::kTooLong;
        return res;
    }
    if (n < kMinMessageSize) {
        res.status = DecodeStatus::kTooShort;
        return res;
    }
    Header h;
    Decoder<Header> header(d.first(kHeaderSize));
    Layout<Header>::fields(header, h);  // no range rules: the checks below judge it
    if (h.magic != kMagic) {
        res.status = DecodeStatus::kBadMagic;
        return res;
    }
    // Magic and version stay at offsets 0-4 in every version; all else, the
    // CRC's place included, may change with the version, so it is checked first.
    res.header.version = h.version;
    if (h.version != kProtocolVersion) {
        res.status = DecodeStatus::kUnsupportedVersion;
        return res;
    }
    if (crc32c(d.first(n - kCrcSize)) !=
        static_cast<std::uint32_t>(base::loadLittleEndian(d.data() + n - kCrcSize, 4))) {
        res.status = DecodeStatus::kBadCrc;
        return res;
    }
    res.header = h;  // CRC-checked from here on
    if ((h.flags & kFlagAuthTagFollows) == 0 || h.auth_tag_length != kAuthTagLength) {
        res.status = DecodeStatus::kUnauthenticated;
        return res;
    }
    if ((h.flags & ~kFlagAuthTagFollows) != 0) {
        res.status = DecodeStatus::kUnsupportedFlags;
        return res;
    }
    const std::size_t expected_payload = payloadSize(h.type);
    if (expected_payload == 0) {
        res.status = DecodeStatus::kUnknownType;
        return res;
    }
    if (kHeaderSize + h.payload_length + kAuthTagLength + kCrcSize != n ||
        h.payload_length != expected_payload) {
        res.status = DecodeStatus::kLengthMismatch;
        return res;
    }
    if (expected_hash != nullptr && h.team_hash != *expected_hash) {
        res.status = DecodeStatus::kForeignTeamHash;
        return res;
    }
    const std::size_t mac_at = kHeaderSize + expected_payload + kAuthFieldsSize;
    Decoder<AuthFields> auth(d.subspan(kHeaderSize + expected_payload, kAuthFieldsSize));
    Layout<AuthFields>::fields(auth, res.auth);
    if (res.auth.session == 0) {  // no session: nobody signed this in earnest
        res.status = DecodeStatus::kUnauthenticated;
        return res;
    }
    // The MAC before any payload field is read: a forged datagram is judged
    // on its tag alone, not on whether its numbers look plausible.
    if (key != nullptr &&
        !verifyMac(*key, d.first(mac_at),
                   std::span<const std::uint8_t, kMacBytes>(d.data() + mac_at, kMacBytes))) {
        res.status = DecodeStatus::kBadMac;
        return res;
    }
    decodePayload(d.subspan(kHeaderSize, expected_payload), res, layout::Messages{});
    return res;
}

}  // namespace

std::size_t payloadSize(MessageType type) noexcept {
    const auto code = static_cast<std::size_t>(type);
    return code < kPayloadSizes.size() ? kPayloadSizes[code] : 0;
}

std::size_t messageSize(MessageType type) noexcept {
    const std::size_t payload = payloadSize(type);
    return payload == 0 ? 0 : kHeaderSize + payload + kAuthTagLength + kCrcSize;
}

std::size_t encode(const GroundToLeader& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept {
    return encodeMessage(m, h, out);
}

std::size_t encode(const GroundCommand& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept {
    return encodeMessage(m, h, out);
}

std::size_t encode(const FollowerCommand& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept {
    return encodeMessage(m, h, out);
}

std::size_t encode(const FollowerHealth& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept {
    return encodeMessage(m, h, out);
}

std::size_t encode(const Telemetry& m, const SendHeader& h, std::span<std::uint8_t> out) noexcept {
    return encodeMessage(m, h, out);
}

std::size_t encode(const FollowerParams& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept {
    return encodeMessage(m, h, out);
}

std::size_t encode(const ParamChanged& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept {
    return encodeMessage(m, h, out);
}

std::size_t encode(const FollowerInertial& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept {
    return encodeMessage(m, h, out);
}

DecodeResult decode(std::span<const std::uint8_t> datagram, std::uint64_t expected_team_hash,
                    const MacKey& key) noexcept {
    return decodeImpl(datagram, &expected_team_hash, &key);
}

DecodeResult decodeUnverified(std::span<const std::uint8_t> datagram) noexcept {
    return decodeImpl(datagram, nullptr, nullptr);
}

DecodeResult decodeUnverified(std::span<const std::uint8_t> datagram,
                              std::uint64_t expected_team_hash) noexcept {
    return decodeImpl(datagram, &expected_team_hash, nullptr);
}

const char* toString(DecodeStatus status) noexcept {
    switch (status) {
        case DecodeStatus::kOk:
            return "ok";
        case DecodeStatus::kTooLong:
            return "too long";
        case DecodeStatus::kTooShort:
            return "too short";
        case DecodeStatus::kBadMagic:
            return "bad magic";
        case DecodeStatus::kUnsupportedVersion:
            return "unsupported protocol version";
        case DecodeStatus::kBadCrc:
            return "bad CRC";
        case DecodeStatus::kUnauthenticated:
            return "unauthenticated";
        case DecodeStatus::kUnsupportedFlags:
            return "unsupported flags";
        case DecodeStatus::kUnknownType:
            return "unknown message type";
        case DecodeStatus::kLengthMismatch:
            return "length mismatch";
        case DecodeStatus::kForeignTeamHash:
            return "foreign team hash";
        case DecodeStatus::kBadMac:
            return "bad MAC";
        case DecodeStatus::kNonFiniteField:
            return "non-finite number field";
        case DecodeStatus::kFieldOutOfRange:
            return "field out of range";
        case DecodeStatus::kCount:
            break;
    }
    return "invalid status";
}

std::uint64_t teamFileHash(std::span<const std::uint8_t> file_bytes) noexcept {
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (const std::uint8_t b : file_bytes) {
        h ^= b;
        h *= 0x100000001b3ull;
    }
    return h;
}

}  // namespace rigidlift::firmware::link
