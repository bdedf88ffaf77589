#include "firmware/link_protocol.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <type_traits>

#include "base/little_endian.hpp"
#include "firmware/crc32c.hpp"
#include "firmware/link_layout.hpp"

namespace rigidlift::firmware::link {

namespace {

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
static_assert(std::variant_size_v<Message> == 1 + 7, "one alternative per message type");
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

// float32 carries any finite double up to FLT_MAX in magnitude (rounded to
// nearest); beyond that the conversion is undefined behaviour, so refuse.
bool fitsFloat(double v) noexcept {
    return std::isfinite(v) &&
           std::fabs(v) <= static_cast<double>(std::numeric_limits<float>::max());
}

bool inRange(const FieldSpec& f, std::int64_t v) noexcept {
    return !f.ranged || (v >= f.min && v <= f.max);
}

// A finite number against its row's range (PROTOCOL.md: "> a" or "a..b").
bool inRealRange(const FieldSpec& f, double v) noexcept {
    if (!f.real_ranged) return true;
    const bool above_min = f.real.min_open ? v > f.real.min : v >= f.real.min;
    return above_min && v <= f.real.max;
}

bool printable(char c) noexcept {
    return c >= 0x20 && c <= 0x7E;
}

// PROTOCOL.md, chars: printable ASCII, then NULs to the end. The index of the
// first byte that breaks the rule, or n when none does.
template <class ByteAt>
std::size_t firstBadChar(std::size_t n, ByteAt at) noexcept {
    std::size_t k = 0;
    while (k < n && printable(static_cast<char>(at(k)))) ++k;
    while (k < n && at(k) == 0) ++k;
    return k;
}

// Members carried as integers: counters, ids and enums. The visitors' exact
// overloads take bool, double and Vec3Wire; their template takes the rest.
template <class T>
constexpr bool kWireInteger = std::is_integral_v<T> || std::is_enum_v<T>;

template <class T>
std::int64_t asInteger(T v) noexcept {
    if constexpr (std::is_enum_v<T>)
        return static_cast<std::int64_t>(static_cast<std::underlying_type_t<T>>(v));
    else
        return static_cast<std::int64_t>(v);
}

// Writes one table's members at their rows' offsets into `out`, which the
// caller has zeroed (so reserved bytes, unused slots and clear flag bits need
// no write), and notes any value the wire cannot carry: the encoder then
// refuses the message, because the peer would reject it.
class Encoder {
  public:
    explicit Encoder(std::span<std::uint8_t> out, std::size_t base = 0) noexcept
        : out_(out), base_(base) {}

    bool ok() const noexcept { return ok_; }

    void operator()(const FieldSpec&) noexcept {}  // zeros: already 0
    // vec3, vec4: N f64 at +0, +8, ...
    template <std::size_t N>
    void operator()(const FieldSpec& f, const std::array<double, N>& v) noexcept {
        for (std::size_t k = 0; k < N; ++k) {
            ok_ = ok_ && std::isfinite(v[k]) && inRealRange(f, v[k]);
            store(f, 8 * k, std::bit_cast<std::uint64_t>(v[k]), 8);
        }
    }
    void operator()(const FieldSpec& f, const double& v) noexcept {
        if (f.type == WireType::kF32) {
            const bool fits = fitsFloat(v);
            ok_ = ok_ && fits && inRealRange(f, v);
            store(f, 0, std::bit_cast<std::uint32_t>(fits ? static_cast<float>(v) : 0.0f), 4);
        } else {
            ok_ = ok_ && std::isfinite(v) && inRealRange(f, v);
            store(f, 0, std::bit_cast<std::uint64_t>(v), 8);
        }
    }
    template <std::size_t N>
    void operator()(const FieldSpec& f, const std::array<char, N>& text) noexcept {
        ok_ = ok_ && firstBadChar(
                         N, [&](std::size_t k) { return static_cast<std::uint8_t>(text[k]); }) == N;
        for (std::size_t k = 0; k < N; ++k) store(f, k, static_cast<std::uint8_t>(text[k]), 1);
    }
    void operator()(const FieldSpec& f, const bool& v) noexcept {
        // A flag row sets its bit of a byte it may share with other flag rows.
        if (f.type == WireType::kFlags)
            store(f, 0, load(f) | (v ? f.bit : 0u), 1);
        else
            store(f, 0, v ? 1 : 0, 1);
    }
    template <class T>
    void operator()(const FieldSpec& f, const T& v) noexcept {
        static_assert(kWireInteger<T>, "a member of no wire type");
        ok_ = ok_ && inRange(f, asInteger(v));
        store(f, 0, static_cast<std::uint64_t>(asInteger(v)), f.size);
    }
    // Used slots only: the rest stay zero, so each message has one encoding.
    template <class S, std::size_t N>
    void operator()(const FieldSpec& f, const std::array<S, N>& slots,
                    const std::uint8_t& used) noexcept {
        for (std::size_t k = 0; k < N && k < used; ++k) {
            Encoder slot(out_, base_ + f.offset + k * f.stride);
            Layout<S>::fields(slot, slots[k]);
            ok_ = ok_ && slot.ok();
        }
    }

  private:
    // The tables are checked to fit their spans, so the bound never fails;
    // it keeps a wrong table from writing past the buffer all the same.
    bool fits(const FieldSpec& f, std::size_t at, std::size_t bytes) const noexcept {
        return base_ + f.offset + at + bytes <= out_.size();
    }
    void store(const FieldSpec& f, std::size_t at, std::uint64_t v, std::size_t bytes) noexcept {
        if (!fits(f, at, bytes)) {
            ok_ = false;
            return;
        }
        base::storeLittleEndian(out_.data() + base_ + f.offset + at, v, static_cast<int>(bytes));
    }
    std::uint8_t load(const FieldSpec& f) const noexcept {
        return fits(f, 0, 1) ? out_[base_ + f.offset] : 0;
    }

    std::span<std::uint8_t> out_;
    std::size_t base_;
    bool ok_ = true;
};

// Reads one table's members from their rows' offsets and remembers the first
// bad row in wire order: decoding continues to the end (no early exits to get
// wrong), the status says why and the offset where (PROTOCOL.md, acceptance
// rule 9). T is the table's own type, for the named bits of its flag bytes.
template <class T>
class Decoder {
  public:
    explicit Decoder(std::span<const std::uint8_t> in, std::size_t base = 0) noexcept
        : in_(in), base_(base) {}

    DecodeStatus status() const noexcept { return status_; }
    std::size_t badOffset() const noexcept { return bad_; }

    void operator()(const FieldSpec& f) noexcept { requireZeros(f.offset, f.size); }
    template <std::size_t N>
    void operator()(const FieldSpec& f, std::array<double, N>& v) noexcept {
        for (std::size_t k = 0; k < N; ++k) {
            v[k] = std::bit_cast<double>(load(f, 8 * k, 8));
            checkNumber(f, v[k], f.offset + 8 * k);
        }
    }
    void operator()(const FieldSpec& f, double& v) noexcept {
        v = f.type == WireType::kF32 ? static_cast<double>(std::bit_cast<float>(
                                           static_cast<std::uint32_t>(load(f, 0, 4))))
                                     : std::bit_cast<double>(load(f, 0, 8));
        checkNumber(f, v, f.offset);
    }
    template <std::size_t N>
    void operator()(const FieldSpec& f, std::array<char, N>& text) noexcept {
        for (std::size_t k = 0; k < N; ++k) text[k] = static_cast<char>(load(f, k, 1));
        const std::size_t bad =
            firstBadChar(N, [&](std::size_t k) { return static_cast<std::uint8_t>(text[k]); });
        if (bad != N) fail(DecodeStatus::kFieldOutOfRange, f.offset + bad);
    }
    void operator()(const FieldSpec& f, bool& v) noexcept {
        const auto byte = static_cast<std::uint8_t>(load(f, 0, 1));
        if (f.type == WireType::kFlags) {
            // Bits no row names are reserved: 0 now, so a later version may use them.
            if ((byte & ~layout::kFlagBits<T>[f.offset]) != 0)
                fail(DecodeStatus::kFieldOutOfRange, f.offset);
            v = (byte & f.bit) != 0;
        } else {
            if (byte > 1) fail(DecodeStatus::kFieldOutOfRange, f.offset);
            v = byte == 1;
        }
    }
    template <class M>
    void operator()(const FieldSpec& f, M& v) noexcept {
        static_assert(kWireInteger<M>, "a member of no wire type");
        const std::uint64_t raw = load(f, 0, f.size);
        // Ranged rows are at most 32 bits wide or i64, so raw fits an int64_t as is.
        if (!inRange(f, static_cast<std::int64_t>(raw)))
            fail(DecodeStatus::kFieldOutOfRange, f.offset);
        v = static_cast<M>(raw);
    }
    // The count row comes first (checkTable), so `used` is already decoded.
    template <class S, std::size_t N>
    void operator()(const FieldSpec& f, std::array<S, N>& slots,
                    const std::uint8_t& used) noexcept {
        for (std::size_t k = 0; k < N; ++k) {
            const std::size_t at = f.offset + k * f.stride;
            if (k < used) {
                Decoder<S> slot(in_, base_ + at);
                Layout<S>::fields(slot, slots[k]);
                if (slot.status() != DecodeStatus::kOk) fail(slot.status(), at + slot.badOffset());
            } else {
                requireZeros(at, f.stride);  // unused slots are all zero: one encoding per message
            }
        }
    }

  private:
    void checkNumber(const FieldSpec& f, double v, std::size_t at) noexcept {
        if (!std::isfinite(v))
            fail(DecodeStatus::kNonFiniteField, at);
        else if (!inRealRange(f, v))
            fail(DecodeStatus::kFieldOutOfRange, at);
    }
    std::uint64_t load(const FieldSpec& f, std::size_t at, std::size_t bytes) noexcept {
        const std::size_t from = base_ + f.offset + at;
        if (from + bytes > in_.size()) {  // a wrong table; checkTable rules it out
            fail(DecodeStatus::kLengthMismatch, f.offset + at);
            return 0;
        }
        return base::loadLittleEndian(in_.data() + from, static_cast<int>(bytes));
    }
    void requireZeros(std::size_t offset, std::size_t size) noexcept {
        for (std::size_t k = 0; k < size; ++k) {
            const std::size_t at = base_ + offset + k;
            if (at >= in_.size() || in_[at] != 0) fail(DecodeStatus::kFieldOutOfRange, offset + k);
        }
    }
    void fail(DecodeStatus s, std::size_t at) noexcept {
        if (status_ == DecodeStatus::kOk) {
            status_ = s;
            bad_ = at;
        }
    }

    std::span<const std::uint8_t> in_;
    std::size_t base_;
    DecodeStatus status_ = DecodeStatus::kOk;
    std::size_t bad_ = 0;
};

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
