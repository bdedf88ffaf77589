// The link protocol between the ground station, the leader and its followers
// (Section 4 of the paper: ground -> leader at 100 Hz, leader -> follower u_i
// at 1 kHz). Binary, little-endian, versioned; the byte layout of every message
// is the table in firmware/PROTOCOL.md, which the tests check byte by byte.
//
// Everything here runs on the 1 kHz path: no heap, no exceptions, no locks.
// Fields are written one by one in little-endian order (never a struct copied
// onto the wire), so the layout does not depend on the compiler's padding or
// the host's byte order. Each message's layout is one table (link_layout.hpp)
// that the encoder, the decoder and the PROTOCOL.md check all read.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <variant>

#include "control/math.hpp"
#include "firmware/link_auth.hpp"
#include "firmware/link_messages.hpp"
#include "firmware/modes.hpp"
#include "hal/clock.hpp"
#include "hal/motors.hpp"

namespace rigidlift::firmware::link {

// "RLNK" as bytes on the wire (0x52 0x4C 0x4E 0x4B), read as a little-endian u32.
inline constexpr std::uint32_t kMagic = 0x4B4E4C52u;
// kProtocolVersion, the ids and the message structs: link_messages.hpp.
inline constexpr std::size_t kHeaderSize = 32;
inline constexpr std::size_t kCrcSize = 4;
// The auth fields (AuthFields, 24 bytes) and the MAC (16) after the payload:
// the header's auth_tag_length is their sum in every datagram (since version 5).
inline constexpr std::size_t kAuthFieldsSize = 24;
inline constexpr std::size_t kAuthTagLength = kAuthFieldsSize + kMacBytes;
inline constexpr std::size_t kMinMessageSize = kHeaderSize + kAuthTagLength + kCrcSize;
// Receive buffers are this big. The largest message today is 448 bytes
// (Telemetry, its MAC included); a bigger datagram is dropped unread.
inline constexpr std::size_t kMaxDatagramSize = 512;

// Header flag bits (byte 6). Bit 0: the auth fields and MAC follow the
// payload; set in every datagram since version 5 (one without it is
// unauthenticated and dropped). Bits 1-7 are reserved and must be 0.
inline constexpr std::uint8_t kFlagAuthTagFollows = 0x01;

// Message type codes (byte 5). Codes are never reused for a different layout.
enum class MessageType : std::uint8_t {
    kGroundToLeader = 1,
    kGroundCommand = 2,
    kFollowerCommand = 3,
    kFollowerHealth = 4,
    kTelemetry = 5,
    kFollowerParams = 6,
    kParamChanged = 7,
    kFollowerInertial = 8,
};
// Type codes index per-type tables directly (slot 0 unused).
inline constexpr std::size_t kMessageTypeSlots = 9;

// Payload size in bytes of a message type, from its table (PROTOCOL.md; each
// type has exactly one); 0 for a code that names no message type.
std::size_t payloadSize(MessageType type) noexcept;
// Header + payload + auth fields + MAC + CRC of a message of that type (0 for an unknown type).
std::size_t messageSize(MessageType type) noexcept;

// What the sender puts in the header; type, length, flags and version follow
// from the message and this build.
struct SendHeader {
    std::uint16_t sender_id = 0;
    std::uint32_t sequence = 0;  // per sender and message type, +1 per send, wraps
    std::uint64_t team_hash = 0;
    hal::Nanoseconds timestamp = 0;  // sender's own monotonic clock at send
    // The MAC key of this direction (sender -> receiver) and the auth fields;
    // LinkReceiver::outgoing() gives both for its peer. Without a key, or
    // with session 0, nothing is encoded: no datagram leaves unauthenticated.
    const MacKey* key = nullptr;
    AuthFields auth{};
};

// One sender's stamp for every message it sends: its id, its team-file hash,
// its own clock, and a sequence number counted per message type.
// A sender keeps one per receiver: each receiver judges loss and order by the
// sequence numbers it sees (LinkCounters::lost), so a stamp shared by several
// links would show every other link's datagrams as lost.
class SenderStamp {
  public:
    SenderStamp() noexcept = default;  // sender 0 and hash 0 until assigned
    SenderStamp(std::uint16_t sender_id, std::uint64_t team_hash) noexcept
        : sender_id_(sender_id), team_hash_(team_hash) {}

    SendHeader next(MessageType type, hal::Nanoseconds now) noexcept {
        SendHeader h;
        h.sender_id = sender_id_;
        h.sequence = sequence_[static_cast<std::size_t>(type)]++;
        h.team_hash = team_hash_;
        h.timestamp = now;
        return h;
    }

  private:
    std::uint16_t sender_id_ = 0;
    std::uint64_t team_hash_ = 0;
    std::array<std::uint32_t, kMessageTypeSlots> sequence_{};
};

// Each writes one complete message into the front of `out` and returns its
// size, or 0 when there is no key or session (SendHeader), it does not fit, or
// a field cannot be represented on the wire
// (non-finite number, |u_k| > FLT_MAX, a value outside its row's range such
// as an enum, a negative age or more than 8 followers, a name that is not
// printable ASCII): a peer never receives a message it would have to reject.
// After a 0 the contents of `out` are unspecified. The layout is the
// message's table in link_layout.hpp.
std::size_t encode(const GroundToLeader& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept;
std::size_t encode(const GroundCommand& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept;
std::size_t encode(const FollowerCommand& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept;
std::size_t encode(const FollowerHealth& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept;
std::size_t encode(const Telemetry& m, const SendHeader& h, std::span<std::uint8_t> out) noexcept;
std::size_t encode(const FollowerParams& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept;
std::size_t encode(const ParamChanged& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept;
std::size_t encode(const FollowerInertial& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept;

// Why a datagram was rejected, in the order decode() checks (PROTOCOL.md,
// acceptance rules).
enum class DecodeStatus : std::uint8_t {
    kOk = 0,
    kTooLong,   // more than kMaxDatagramSize bytes (or did not fit the buffer)
    kTooShort,  // fewer than header + CRC
    kBadMagic,
    kUnsupportedVersion,  // another protocol version (or its byte corrupted)
    kBadCrc,
    kUnauthenticated,   // no auth fields and MAC (flags bit 0, tag length 40), or session 0
    kUnsupportedFlags,  // a reserved flag bit set
    kUnknownType,
    kLengthMismatch,   // length field vs datagram size vs the type's payload size
    kForeignTeamHash,  // another team file than the expected one
    kBadMac,           // the MAC does not verify: forged, corrupted or wrongly keyed
    kNonFiniteField,   // NaN or infinity in a number field
    kFieldOutOfRange,  // enum, boolean, flag bits, count, age, number or text out of its range
    kCount,
};

const char* toString(DecodeStatus status) noexcept;

// The header as decoded; trustworthy (CRC-checked) from kUnsupportedFlags on.
struct Header {
    std::uint32_t magic = 0;  // kMagic in every accepted datagram
    std::uint8_t version = 0;
    MessageType type{};
    std::uint8_t flags = 0;
    std::uint8_t auth_tag_length = 0;
    std::uint16_t sender_id = 0;
    std::uint16_t payload_length = 0;
    std::uint32_t sequence = 0;
    std::uint64_t team_hash = 0;
    hal::Nanoseconds timestamp = 0;
};

// The alternatives in type-code order, as layout::Messages lists them.
using Message =
    std::variant<std::monostate, GroundToLeader, GroundCommand, FollowerCommand, FollowerHealth,
                 Telemetry, FollowerParams, ParamChanged, FollowerInertial>;

struct DecodeResult {
    DecodeStatus status = DecodeStatus::kTooShort;
    Header header{};
    AuthFields auth{};  // from kBadMac on: the auth fields (MAC-checked when ok())
    Message message{};  // the decoded payload when ok(), else monostate
    // For kNonFiniteField and kFieldOutOfRange: payload offset of the bad field.
    std::uint16_t field_offset = 0;

    bool ok() const noexcept { return status == DecodeStatus::kOk; }
    template <class T>
    const T* get() const noexcept {
        return std::get_if<T>(&message);
    }
};

// Decodes one datagram and checks it as PROTOCOL.md's acceptance rules say,
// and rejects a message whose team hash is not `expected_team_hash` or whose
// MAC does not verify under `key` (the key of the direction sender -> us).
// What every receiver runs (LinkReceiver::receive).
DecodeResult decode(std::span<const std::uint8_t> datagram, std::uint64_t expected_team_hash,
                    const MacKey& key) noexcept;
// The same WITHOUT the MAC check (the auth fields must still be present) and,
// in the first form, without the team hash check: for tests and tools that
// inspect traffic they hold no key for. Never a receiver's decision.
DecodeResult decodeUnverified(std::span<const std::uint8_t> datagram) noexcept;
DecodeResult decodeUnverified(std::span<const std::uint8_t> datagram,
                              std::uint64_t expected_team_hash) noexcept;

// FNV-1a 64 (offset basis 0xcbf29ce484222325, prime 0x100000001b3) over the
// team file's raw bytes: every vehicle hashes the file it booted from, so a
// changed byte (a retuned gain, but also a comment or a line ending) shows up
// as a foreign hash. It guards against deployment mistakes, not against an
// adversary (FNV is not a cryptographic hash; the MAC authenticates).
std::uint64_t teamFileHash(std::span<const std::uint8_t> file_bytes) noexcept;
// The same over a team file's text as loaded (BoardConfig::text).
inline std::uint64_t teamFileHash(std::string_view text) noexcept {
    return teamFileHash(std::span<const std::uint8_t>(
        reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

}  // namespace rigidlift::firmware::link
