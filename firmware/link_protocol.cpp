#include "firmware/link_protocol.hpp"

#include <bit>
#include <cmath>
#include <limits>

#include "base/little_endian.hpp"
#include "firmware/crc32c.hpp"

namespace rigidlift::firmware::link {

namespace {

// Header offsets (PROTOCOL.md, header table).
constexpr std::size_t kOffMagic = 0;
constexpr std::size_t kOffVersion = 4;
constexpr std::size_t kOffType = 5;
constexpr std::size_t kOffFlags = 6;
constexpr std::size_t kOffAuthTagLength = 7;
constexpr std::size_t kOffSender = 8;
constexpr std::size_t kOffPayloadLength = 10;
constexpr std::size_t kOffSequence = 12;
constexpr std::size_t kOffTeamHash = 16;
constexpr std::size_t kOffTimestamp = 24;
static_assert(kOffTimestamp + 8 == kHeaderSize);
static_assert(kHeaderSize + kTelemetryPayload + kCrcSize <= kMaxDatagramSize);

// Flag bits inside payload flag bytes.
constexpr std::uint8_t kCmdMotorsEnabled = 0x01;
constexpr std::uint8_t kCmdKill = 0x02;
constexpr std::uint8_t kHealthImuHealthy = 0x01;
constexpr std::uint8_t kHealthMixerSaturated = 0x02;
constexpr std::uint8_t kLinkAlive = 0x01;

constexpr std::uint8_t kModeCount = 5;
constexpr std::uint8_t kFirstCommand = 1;
constexpr std::uint8_t kLastCommand = 5;

// Writes little-endian fields at increasing offsets (the base codec, which
// checks bounds; frame() has checked that the whole message fits).
class Writer {
  public:
    explicit Writer(std::span<std::uint8_t> out) noexcept : le_(out) {}
    void u8(std::uint8_t v) noexcept { le_.u8(v); }
    void u16(std::uint16_t v) noexcept { le_.u16(v); }
    void u32(std::uint32_t v) noexcept { le_.u32(v); }
    void u64(std::uint64_t v) noexcept { le_.u64(v); }
    void i64(std::int64_t v) noexcept { le_.i64(v); }
    void f64(double v) noexcept { le_.f64(v); }
    void f32(float v) noexcept { le_.f32(v); }
    void vec3(const Vec3Wire& v) noexcept {
        for (const double x : v) f64(x);
    }
    void zeros(std::size_t n) noexcept { le_.zeros(n); }

  private:
    base::LittleEndianWriter le_;
};

// Reads payload fields in order and remembers the first bad one: decoding
// continues to the end (no early exits to get wrong), the status says why.
class Reader {
  public:
    explicit Reader(const std::uint8_t* payload) noexcept : base_(payload) {}

    std::uint8_t u8() noexcept { return static_cast<std::uint8_t>(take(1)); }
    std::uint16_t u16() noexcept { return static_cast<std::uint16_t>(take(2)); }
    std::uint32_t u32() noexcept { return static_cast<std::uint32_t>(take(4)); }
    std::uint64_t u64() noexcept { return take(8); }
    std::int64_t i64() noexcept { return static_cast<std::int64_t>(take(8)); }
    double f64() noexcept {
        const std::size_t at = pos_;
        const double v = std::bit_cast<double>(take(8));
        if (!std::isfinite(v)) fail(DecodeStatus::kNonFiniteField, at);
        return v;
    }
    double f32() noexcept {
        const std::size_t at = pos_;
        const float v = std::bit_cast<float>(static_cast<std::uint32_t>(take(4)));
        if (!std::isfinite(v)) fail(DecodeStatus::kNonFiniteField, at);
        return static_cast<double>(v);
    }
    Vec3Wire vec3() noexcept {
        Vec3Wire v;
        for (double& x : v) x = f64();
        return v;
    }
    Mode mode() noexcept {
        const std::size_t at = pos_;
        const std::uint8_t v = u8();
        if (v >= kModeCount) fail(DecodeStatus::kFieldOutOfRange, at);
        return static_cast<Mode>(v);
    }
    bool boolean() noexcept {
        const std::size_t at = pos_;
        const std::uint8_t v = u8();
        if (v > 1) fail(DecodeStatus::kFieldOutOfRange, at);
        return v == 1;
    }
    // A flag byte: bits outside `known` must be zero (kept for later versions).
    std::uint8_t flags(std::uint8_t known) noexcept {
        const std::size_t at = pos_;
        const std::uint8_t v = u8();
        if ((v & ~known) != 0) fail(DecodeStatus::kFieldOutOfRange, at);
        return v;
    }
    void zeros(std::size_t n) noexcept {
        for (std::size_t k = 0; k < n; ++k) {
            const std::size_t at = pos_;
            if (u8() != 0) fail(DecodeStatus::kFieldOutOfRange, at);
        }
    }
    // For a range rule checked after reading the field at payload offset `at`.
    void require(bool condition, std::size_t at) noexcept {
        if (!condition) fail(DecodeStatus::kFieldOutOfRange, at);
    }
    std::size_t position() const noexcept { return pos_; }
    DecodeStatus status() const noexcept { return status_; }
    std::size_t badOffset() const noexcept { return bad_; }

  private:
    std::uint64_t take(int bytes) noexcept {
        const std::uint64_t v = base::loadLittleEndian(base_ + pos_, bytes);
        pos_ += static_cast<std::size_t>(bytes);
        return v;
    }
    void fail(DecodeStatus s, std::size_t at) noexcept {
        if (status_ == DecodeStatus::kOk) {
            status_ = s;
            bad_ = at;
        }
    }
    const std::uint8_t* base_;
    std::size_t pos_ = 0;
    DecodeStatus status_ = DecodeStatus::kOk;
    std::size_t bad_ = 0;
};

bool finite(const Vec3Wire& v) noexcept {
    return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

bool validMode(Mode m) noexcept {
    return static_cast<std::uint8_t>(m) < kModeCount;
}

// float32 carries any finite double up to FLT_MAX in magnitude (rounded to
// nearest); beyond that the conversion is undefined behaviour, so refuse.
bool fitsFloat(double v) noexcept {
    return std::isfinite(v) &&
           std::fabs(v) <= static_cast<double>(std::numeric_limits<float>::max());
}

// Writes the header, lets `body` write the payload, then appends the CRC over
// everything before it. Returns the message size, 0 when `out` is too small.
template <class Body>
std::size_t frame(MessageType type, std::size_t payload, const SendHeader& h,
                  std::span<std::uint8_t> out, Body&& body) noexcept {
    const std::size_t size = kHeaderSize + payload + kCrcSize;
    if (out.size() < size) return 0;
    Writer w(out.first(size - kCrcSize));
    w.u32(kMagic);
    w.u8(kProtocolVersion);
    w.u8(static_cast<std::uint8_t>(type));
    w.u8(0);  // flags: no authentication tag in this version
    w.u8(0);  // authentication tag length
    w.u16(h.sender_id);
    w.u16(static_cast<std::uint16_t>(payload));
    w.u32(h.sequence);
    w.u64(h.team_hash);
    w.i64(h.timestamp);
    body(w);
    Writer crc(out.subspan(size - kCrcSize, kCrcSize));
    crc.u32(crc32c(out.first(size - kCrcSize)));
    return size;
}

GroundToLeader readGroundToLeader(Reader& r) noexcept {
    GroundToLeader m;
    m.mocap_position = r.vec3();
    m.mocap_yaw = r.f64();
    m.mocap_age = r.i64();
    r.require(m.mocap_age >= 0, 32);
    m.ref_position = r.vec3();
    m.ref_velocity = r.vec3();
    m.ref_acceleration = r.vec3();
    m.ref_jerk = r.vec3();
    m.ref_yaw = r.f64();
    m.ref_yaw_rate = r.f64();
    m.mocap_valid = r.boolean();
    return m;
}

GroundCommand readGroundCommand(Reader& r) noexcept {
    GroundCommand m;
    m.command_sequence = r.u32();
    const std::uint8_t c = r.u8();
    r.require(c >= kFirstCommand && c <= kLastCommand, 4);
    m.command = static_cast<Command>(c);
    return m;
}

FollowerCommand readFollowerCommand(Reader& r) noexcept {
    FollowerCommand m;
    m.target_id = r.u16();
    r.require(m.target_id != kGroundStationId, 0);
    m.leader_mode = r.mode();
    const std::uint8_t f = r.flags(kCmdMotorsEnabled | kCmdKill);
    m.motors_enabled = (f & kCmdMotorsEnabled) != 0;
    m.kill = (f & kCmdKill) != 0;
    for (double& x : m.u) x = r.f32();
    return m;
}

FollowerHealth readFollowerHealth(Reader& r) noexcept {
    FollowerHealth m;
    m.mode = r.mode();
    m.protocol_version = r.u8();
    r.require(m.protocol_version != 0, 1);
    const std::uint8_t f = r.flags(kHealthImuHealthy | kHealthMixerSaturated);
    m.imu_healthy = (f & kHealthImuHealthy) != 0;
    m.mixer_saturated = (f & kHealthMixerSaturated) != 0;
    r.zeros(1);
    m.last_command_sequence = r.u32();
    m.commands_received = r.u32();
    m.command_age = r.i64();
    r.require(m.command_age >= kNoCommandYet, 12);
    return m;
}

Telemetry readTelemetry(Reader& r) noexcept {
    Telemetry m;
    m.position = r.vec3();
    m.velocity = r.vec3();
    m.attitude = r.vec3();
    m.position_error = r.vec3();
    m.timing.tick_count = r.u64();
    m.timing.max_lateness = r.i64();
    r.require(m.timing.max_lateness >= 0, 104);
    m.timing.deadline_misses = r.u32();
    m.links.accepted = r.u32();
    m.links.duplicates = r.u32();
    m.links.out_of_order = r.u32();
    m.links.foreign = r.u32();
    m.links.malformed = r.u32();
    m.links.lost = r.u32();
    m.links.send_failures = r.u32();
    m.mode = r.mode();
    m.follower_count = r.u8();
    r.require(m.follower_count <= kMaxFollowers, 145);
    r.zeros(2);
    for (int k = 0; k < kMaxFollowers; ++k) {
        if (k < m.follower_count) {
            FollowerLinkStatus& s = m.followers[static_cast<std::size_t>(k)];
            const std::size_t at = r.position();
            s.id = r.u16();
            r.require(s.id != kGroundStationId, at);
            s.alive = (r.flags(kLinkAlive) & kLinkAlive) != 0;
            r.zeros(1);
            s.last_heard_age_ms = r.u32();
        } else {
            r.zeros(8);  // unused slots are all zero, so each message has one encoding
        }
    }
    return m;
}

DecodeResult decodeImpl(std::span<const std::uint8_t> d,
                        const std::uint64_t* expected_hash) noexcept {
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
    const std::uint8_t* p = d.data();
    if (base::loadLittleEndian(p + kOffMagic, 4) != kMagic) {
        res.status = DecodeStatus::kBadMagic;
        return res;
    }
    // Magic and version stay at offsets 0-4 in every version; all else, the
    // CRC's place included, may change with the version, so it is checked first.
    Header& h = res.header;
    h.version = p[kOffVersion];
    if (h.version != kProtocolVersion) {
        res.status = DecodeStatus::kUnsupportedVersion;
        return res;
    }
    if (crc32c(d.first(n - kCrcSize)) !=
        static_cast<std::uint32_t>(base::loadLittleEndian(p + n - kCrcSize, 4))) {
        res.status = DecodeStatus::kBadCrc;
        return res;
    }
    h.type = static_cast<MessageType>(p[kOffType]);
    h.flags = p[kOffFlags];
    h.auth_tag_length = p[kOffAuthTagLength];
    h.sender_id = static_cast<std::uint16_t>(base::loadLittleEndian(p + kOffSender, 2));
    h.payload_length = static_cast<std::uint16_t>(base::loadLittleEndian(p + kOffPayloadLength, 2));
    h.sequence = static_cast<std::uint32_t>(base::loadLittleEndian(p + kOffSequence, 4));
    h.team_hash = base::loadLittleEndian(p + kOffTeamHash, 8);
    h.timestamp = static_cast<std::int64_t>(base::loadLittleEndian(p + kOffTimestamp, 8));
    if (h.flags != 0 || h.auth_tag_length != 0) {
        res.status = DecodeStatus::kUnsupportedFlags;
        return res;
    }
    const std::size_t expected_payload = payloadSize(h.type);
    if (expected_payload == 0) {
        res.status = DecodeStatus::kUnknownType;
        return res;
    }
    if (kHeaderSize + h.payload_length + kCrcSize != n || h.payload_length != expected_payload) {
        res.status = DecodeStatus::kLengthMismatch;
        return res;
    }
    if (expected_hash != nullptr && h.team_hash != *expected_hash) {
        res.status = DecodeStatus::kForeignTeamHash;
        return res;
    }
    Reader r(p + kHeaderSize);
    switch (h.type) {
        case MessageType::kGroundToLeader:
            res.message = readGroundToLeader(r);
            break;
        case MessageType::kGroundCommand:
            res.message = readGroundCommand(r);
            break;
        case MessageType::kFollowerCommand:
            res.message = readFollowerCommand(r);
            break;
        case MessageType::kFollowerHealth:
            res.message = readFollowerHealth(r);
            break;
        case MessageType::kTelemetry:
            res.message = readTelemetry(r);
            break;
    }
    if (r.status() != DecodeStatus::kOk) {
        res.status = r.status();
        res.field_offset = static_cast<std::uint16_t>(r.badOffset());
        res.message = std::monostate{};
        return res;
    }
    res.status = DecodeStatus::kOk;
    return res;
}

}  // namespace

std::size_t payloadSize(MessageType type) noexcept {
    switch (type) {
        case MessageType::kGroundToLeader:
            return kGroundToLeaderPayload;
        case MessageType::kGroundCommand:
            return kGroundCommandPayload;
        case MessageType::kFollowerCommand:
            return kFollowerCommandPayload;
        case MessageType::kFollowerHealth:
            return kFollowerHealthPayload;
        case MessageType::kTelemetry:
            return kTelemetryPayload;
    }
    return 0;
}

std::size_t messageSize(MessageType type) noexcept {
    const std::size_t payload = payloadSize(type);
    return payload == 0 ? 0 : kHeaderSize + payload + kCrcSize;
}

std::size_t encode(const GroundToLeader& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept {
    const bool representable =
        finite(m.mocap_position) && std::isfinite(m.mocap_yaw) && m.mocap_age >= 0 &&
        finite(m.ref_position) && finite(m.ref_velocity) && finite(m.ref_acceleration) &&
        finite(m.ref_jerk) && std::isfinite(m.ref_yaw) && std::isfinite(m.ref_yaw_rate);
    if (!representable) return 0;
    return frame(MessageType::kGroundToLeader, kGroundToLeaderPayload, h, out, [&](Writer& w) {
        w.vec3(m.mocap_position);
        w.f64(m.mocap_yaw);
        w.i64(m.mocap_age);
        w.vec3(m.ref_position);
        w.vec3(m.ref_velocity);
        w.vec3(m.ref_acceleration);
        w.vec3(m.ref_jerk);
        w.f64(m.ref_yaw);
        w.f64(m.ref_yaw_rate);
        w.u8(m.mocap_valid ? 1 : 0);
    });
}

std::size_t encode(const GroundCommand& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept {
    const auto c = static_cast<std::uint8_t>(m.command);
    if (c < kFirstCommand || c > kLastCommand) return 0;
    return frame(MessageType::kGroundCommand, kGroundCommandPayload, h, out, [&](Writer& w) {
        w.u32(m.command_sequence);
        w.u8(c);
    });
}

std::size_t encode(const FollowerCommand& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept {
    bool representable = m.target_id != kGroundStationId && validMode(m.leader_mode);
    for (const double x : m.u) representable = representable && fitsFloat(x);
    if (!representable) return 0;
    return frame(MessageType::kFollowerCommand, kFollowerCommandPayload, h, out, [&](Writer& w) {
        w.u16(m.target_id);
        w.u8(static_cast<std::uint8_t>(m.leader_mode));
        w.u8(static_cast<std::uint8_t>((m.motors_enabled ? kCmdMotorsEnabled : 0) |
                                       (m.kill ? kCmdKill : 0)));
        for (const double x : m.u) w.f32(static_cast<float>(x));
    });
}

std::size_t encode(const FollowerHealth& m, const SendHeader& h,
                   std::span<std::uint8_t> out) noexcept {
    if (!validMode(m.mode) || m.protocol_version == 0 || m.command_age < kNoCommandYet) return 0;
    return frame(MessageType::kFollowerHealth, kFollowerHealthPayload, h, out, [&](Writer& w) {
        w.u8(static_cast<std::uint8_t>(m.mode));
        w.u8(m.protocol_version);
        w.u8(static_cast<std::uint8_t>((m.imu_healthy ? kHealthImuHealthy : 0) |
                                       (m.mixer_saturated ? kHealthMixerSaturated : 0)));
        w.u8(0);
        w.u32(m.last_command_sequence);
        w.u32(m.commands_received);
        w.i64(m.command_age);
    });
}

std::size_t encode(const Telemetry& m, const SendHeader& h, std::span<std::uint8_t> out) noexcept {
    bool representable = validMode(m.mode) && finite(m.position) && finite(m.velocity) &&
                         finite(m.attitude) && finite(m.position_error) &&
                         m.timing.max_lateness >= 0 && m.follower_count <= kMaxFollowers;
    for (int k = 0; representable && k < m.follower_count; ++k)
        representable = m.followers[static_cast<std::size_t>(k)].id != kGroundStationId;
    if (!representable) return 0;
    return frame(MessageType::kTelemetry, kTelemetryPayload, h, out, [&](Writer& w) {
        w.vec3(m.position);
        w.vec3(m.velocity);
        w.vec3(m.attitude);
        w.vec3(m.position_error);
        w.u64(m.timing.tick_count);
        w.i64(m.timing.max_lateness);
        w.u32(m.timing.deadline_misses);
        w.u32(m.links.accepted);
        w.u32(m.links.duplicates);
        w.u32(m.links.out_of_order);
        w.u32(m.links.foreign);
        w.u32(m.links.malformed);
        w.u32(m.links.lost);
        w.u32(m.links.send_failures);
        w.u8(static_cast<std::uint8_t>(m.mode));
        w.u8(m.follower_count);
        w.u16(0);
        for (int k = 0; k < kMaxFollowers; ++k) {
            if (k < m.follower_count) {
                const FollowerLinkStatus& s = m.followers[static_cast<std::size_t>(k)];
                w.u16(s.id);
                w.u8(s.alive ? kLinkAlive : 0);
                w.u8(0);
                w.u32(s.last_heard_age_ms);
            } else {
                w.zeros(8);
            }
        }
    });
}

DecodeResult decode(std::span<const std::uint8_t> datagram) noexcept {
    return decodeImpl(datagram, nullptr);
}

DecodeResult decode(std::span<const std::uint8_t> datagram,
                    std::uint64_t expected_team_hash) noexcept {
    return decodeImpl(datagram, &expected_team_hash);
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
        case DecodeStatus::kUnsupportedFlags:
            return "unsupported flags";
        case DecodeStatus::kUnknownType:
            return "unknown message type";
        case DecodeStatus::kLengthMismatch:
            return "length mismatch";
        case DecodeStatus::kForeignTeamHash:
            return "foreign team hash";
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
