// The byte layout of every link message, written once: one table per message
// (field name, payload offset, wire type, range rule), each row bound to the
// struct member it carries. The encoder and decoder (link_protocol.cpp) walk
// these tables, and tests/firmware/test_link_protocol.cpp checks them row by
// row against the tables of firmware/PROTOCOL.md, so code and document cannot
// drift apart.
//
// A table is Layout<T>::fields(v, m): it calls the visitor `v` once per row,
// in wire order, with the row's FieldSpec and a reference to m's member (a
// zeros row has no member; the slots row also gets the count of used slots).
// The same table thus encodes (const m), decodes (mutable m), and lists its
// rows at compile time (specs<T>()), where checkTable<T>() proves that the
// rows tile the payload exactly and that every member's C++ type fits its
// wire type. Everything is constexpr or noexcept, with no heap.
#pragma once

#include <algorithm>
#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string_view>
#include <type_traits>

#include "firmware/link_protocol.hpp"
#include "firmware/modes.hpp"

namespace rigidlift::firmware::link::layout {

// Wire types (PROTOCOL.md, "Wire types").
enum class WireType : std::uint8_t {
    kU8,
    kU16,
    kU32,
    kU64,
    kI64,
    kF32,
    kF64,
    kVec3,   // 3 x f64
    kVec4,   // 4 x f64
    kChars,  // a fixed char array: printable ASCII (0x20..0x7E), then NULs to the end
    kFlags,  // one bit of a flag byte; bits no row names must be 0
    kBool,   // u8, 0 or 1
    kMode,   // u8, a firmware::Mode
    kZeros,  // reserved bytes, all 0
    kSlots,  // a fixed array of sub-records (Layout<slot type>), used ones first, the rest 0
};

// The spelling in PROTOCOL.md's Type column.
constexpr std::string_view wireTypeName(WireType t) noexcept {
    constexpr std::array<std::string_view, 15> kNames = {"u8",    "u16",  "u32",  "u64",   "i64",
                                                         "f32",   "f64",  "vec3", "vec4",  "chars",
                                                         "flags", "bool", "mode", "zeros", "slots"};
    return kNames[static_cast<std::size_t>(t)];
}

// Bytes of one field of a fixed-size type; chars, zeros and slots give their size per row.
constexpr std::size_t fixedSize(WireType t) noexcept {
    switch (t) {
        case WireType::kU8:
        case WireType::kFlags:
        case WireType::kBool:
        case WireType::kMode:
            return 1;
        case WireType::kU16:
            return 2;
        case WireType::kU32:
        case WireType::kF32:
            return 4;
        case WireType::kU64:
        case WireType::kI64:
        case WireType::kF64:
            return 8;
        case WireType::kVec3:
            return 24;
        case WireType::kVec4:
            return 32;
        case WireType::kChars:
        case WireType::kZeros:
        case WireType::kSlots:
            break;
    }
    return 0;
}

// The values an integer wire type can hold (u64 has no range rule, so its
// upper end needs no representation).
constexpr std::int64_t typeMin(WireType t) noexcept {
    return t == WireType::kI64 ? std::numeric_limits<std::int64_t>::min() : 0;
}
constexpr std::int64_t typeMax(WireType t) noexcept {
    switch (t) {
        case WireType::kU16:
            return 0xFFFF;
        case WireType::kU32:
            return 0xFFFFFFFF;
        case WireType::kI64:
        case WireType::kU64:
            return std::numeric_limits<std::int64_t>::max();
        default:
            return 0xFF;
    }
}

// Inclusive range of an integer field, clamped to its wire type.
struct Range {
    std::int64_t min = std::numeric_limits<std::int64_t>::min();
    std::int64_t max = std::numeric_limits<std::int64_t>::max();
};
inline constexpr Range kAnyValue{};
constexpr Range atLeast(std::int64_t min) noexcept {
    return {min, std::numeric_limits<std::int64_t>::max()};
}
constexpr Range between(std::int64_t min, std::int64_t max) noexcept {
    return {min, max};
}
// An enum's valid codes: from its first to its last enumerator, named where
// the enum is defined (modes.hpp), not copied here.
template <class E>
constexpr Range enumCodes(E first, E last) noexcept {
    static_assert(std::is_enum_v<E>);
    return {static_cast<std::int64_t>(first), static_cast<std::int64_t>(last)};
}

// Range of a number field (f32, f64, vec3, vec4), beyond being finite: each
// value (each component) in [min, max], or (min, max] when `min_open`.
struct RealRange {
    double min = -std::numeric_limits<double>::infinity();
    double max = std::numeric_limits<double>::infinity();
    bool min_open = false;
};
// "> 0" in PROTOCOL.md's Range column.
constexpr RealRange positive() noexcept {
    return {0.0, std::numeric_limits<double>::infinity(), true};
}
// "a..b", inclusive.
constexpr RealRange realBetween(double min, double max) noexcept {
    return {min, max, false};
}

// One row of a table.
struct FieldSpec {
    std::string_view name;
    std::uint16_t offset = 0;  // bytes from the start of the payload (or slot)
    WireType type = WireType::kU8;
    std::uint16_t size = 0;  // bytes on the wire
    // Integer types: a decoded value outside [min, max] is kFieldOutOfRange and
    // the encoder refuses it. `ranged` is false when the range is the type's own.
    bool ranged = false;
    std::int64_t min = 0;
    std::int64_t max = 0;
    // Number types: a finite value outside `real` is kFieldOutOfRange and the
    // encoder refuses it; `real_ranged` is false for "finite" alone.
    bool real_ranged = false;
    RealRange real{};
    std::uint8_t bit = 0;  // kFlags: the one bit (mask) of the flag byte this row is
    // kSlots: `count` slots of `stride` bytes; the used ones are counted by
    // the earlier row named `count_field`.
    std::uint16_t count = 0;
    std::uint16_t stride = 0;
    std::string_view count_field;
};

// Row builders, so that a table reads like PROTOCOL.md's.
constexpr FieldSpec row(std::string_view name, std::uint16_t at, WireType t,
                        std::size_t size) noexcept {
    FieldSpec f;
    f.name = name;
    f.offset = at;
    f.type = t;
    f.size = static_cast<std::uint16_t>(size);
    return f;
}
constexpr FieldSpec integer(std::string_view name, std::uint16_t at, WireType t,
                            Range r = kAnyValue) noexcept {
    FieldSpec f = row(name, at, t, fixedSize(t));
    f.min = std::max(r.min, typeMin(t));
    f.max = std::min(r.max, typeMax(t));
    f.ranged = t != WireType::kU64 && (f.min > typeMin(t) || f.max < typeMax(t));
    return f;
}
constexpr FieldSpec u8(std::string_view name, std::uint16_t at, Range r = kAnyValue) noexcept {
    return integer(name, at, WireType::kU8, r);
}
constexpr FieldSpec u16(std::string_view name, std::uint16_t at, Range r = kAnyValue) noexcept {
    return integer(name, at, WireType::kU16, r);
}
constexpr FieldSpec u32(std::string_view name, std::uint16_t at, Range r = kAnyValue) noexcept {
    return integer(name, at, WireType::kU32, r);
}
constexpr FieldSpec u64(std::string_view name, std::uint16_t at) noexcept {
    return integer(name, at, WireType::kU64);
}
constexpr FieldSpec i64(std::string_view name, std::uint16_t at, Range r = kAnyValue) noexcept {
    return integer(name, at, WireType::kI64, r);
}
constexpr FieldSpec boolean(std::string_view name, std::uint16_t at) noexcept {
    return integer(name, at, WireType::kBool, between(0, 1));
}
constexpr FieldSpec mode(std::string_view name, std::uint16_t at) noexcept {
    return integer(name, at, WireType::kMode, enumCodes(Mode::kDisarmed, kLastMode));
}
constexpr FieldSpec f32(std::string_view name, std::uint16_t at) noexcept {
    return row(name, at, WireType::kF32, 4);
}
constexpr FieldSpec f64(std::string_view name, std::uint16_t at) noexcept {
    return row(name, at, WireType::kF64, 8);
}
constexpr FieldSpec f64(std::string_view name, std::uint16_t at, RealRange r) noexcept {
    FieldSpec f = row(name, at, WireType::kF64, 8);
    f.real_ranged = true;
    f.real = r;
    return f;
}
constexpr FieldSpec vec3(std::string_view name, std::uint16_t at) noexcept {
    return row(name, at, WireType::kVec3, 24);
}
constexpr FieldSpec vec4(std::string_view name, std::uint16_t at) noexcept {
    return row(name, at, WireType::kVec4, 32);
}
constexpr FieldSpec chars(std::string_view name, std::uint16_t at, std::uint16_t size) noexcept {
    return row(name, at, WireType::kChars, size);
}
constexpr FieldSpec flag(std::string_view name, std::uint16_t at, int bit) noexcept {
    FieldSpec f = row(name, at, WireType::kFlags, 1);
    f.bit = static_cast<std::uint8_t>(1u << bit);
    return f;
}
constexpr FieldSpec zeros(std::string_view name, std::uint16_t at, std::uint16_t size) noexcept {
    return row(name, at, WireType::kZeros, size);
}
constexpr FieldSpec slots(std::string_view name, std::uint16_t at, std::uint16_t count,
                          std::uint16_t stride, std::string_view count_field) noexcept {
    FieldSpec f = row(name, at, WireType::kSlots, std::size_t{count} * stride);
    f.count = count;
    f.stride = stride;
    f.count_field = count_field;
    return f;
}

template <class T>
struct Layout;

// PROTOCOL.md, "Header". No range rules: the acceptance rules check magic,
// version, flags, type and length, each with its own DecodeStatus.
template <>
struct Layout<Header> {
    static constexpr std::string_view kName = "Header";
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(u32("magic", 0), m.magic);
        v(u8("version", 4), m.version);
        v(u8("type", 5), m.type);
        v(u8("flags", 6), m.flags);
        v(u8("auth_tag_length", 7), m.auth_tag_length);
        v(u16("sender_id", 8), m.sender_id);
        v(u16("payload_length", 10), m.payload_length);
        v(u32("sequence", 12), m.sequence);
        v(u64("team_hash", 16), m.team_hash);
        v(i64("timestamp", 24), m.timestamp);
    }
};

// PROTOCOL.md, "Auth fields": after the payload, before the MAC. No range
// rules: session 0 is judged by the acceptance rules (unauthenticated), and
// the echo is judged by the receiver (link_receiver.hpp, freshness).
template <>
struct Layout<AuthFields> {
    static constexpr std::string_view kName = "AuthFields";
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(u64("session", 0), m.session);
        v(u64("echo_session", 8), m.echo_session);
        v(i64("echo_timestamp", 16), m.echo_timestamp);
    }
};

// PROTOCOL.md, "GroundToLeader (type 1)".
template <>
struct Layout<GroundToLeader> {
    static constexpr std::string_view kName = "GroundToLeader";
    static constexpr MessageType kType = MessageType::kGroundToLeader;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(vec3("mocap_position", 0), m.mocap_position);
        v(f64("mocap_yaw", 24), m.mocap_yaw);
        v(i64("mocap_age", 32, between(0, kMaxMocapAge)), m.mocap_age);
        v(vec3("ref_position", 40), m.ref_position);
        v(vec3("ref_velocity", 64), m.ref_velocity);
        v(vec3("ref_acceleration", 88), m.ref_acceleration);
        v(vec3("ref_jerk", 112), m.ref_jerk);
        v(f64("ref_yaw", 136), m.ref_yaw);
        v(f64("ref_yaw_rate", 144), m.ref_yaw_rate);
        v(boolean("mocap_valid", 152), m.mocap_valid);
    }
};

// PROTOCOL.md, "GroundCommand (type 2)": kNone is never sent.
template <>
struct Layout<GroundCommand> {
    static constexpr std::string_view kName = "GroundCommand";
    static constexpr MessageType kType = MessageType::kGroundCommand;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(u32("command_sequence", 0), m.command_sequence);
        v(u8("command", 4, enumCodes(kFirstWireCommand, kLastWireCommand)), m.command);
    }
};

// PROTOCOL.md, "FollowerCommand (type 3)": u_i = [f, tau_x, tau_y, tau_z] (eq. 27).
template <>
struct Layout<FollowerCommand> {
    static constexpr std::string_view kName = "FollowerCommand";
    static constexpr MessageType kType = MessageType::kFollowerCommand;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(u16("target_id", 0, atLeast(1)), m.target_id);  // 0 is the ground station
        v(mode("leader_mode", 2), m.leader_mode);
        v(flag("motors_enabled", 3, 0), m.motors_enabled);
        v(flag("kill", 3, 1), m.kill);
        v(f32("f", 4), m.u[0]);
        v(f32("tau_x", 8), m.u[1]);
        v(f32("tau_y", 12), m.u[2]);
        v(f32("tau_z", 16), m.u[3]);
    }
};

// PROTOCOL.md, "FollowerHealth (type 4)".
template <>
struct Layout<FollowerHealth> {
    static constexpr std::string_view kName = "FollowerHealth";
    static constexpr MessageType kType = MessageType::kFollowerHealth;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(mode("mode", 0), m.mode);
        v(u8("protocol_version", 1, atLeast(1)), m.protocol_version);
        v(flag("imu_healthy", 2, 0), m.imu_healthy);
        v(flag("mixer_saturated", 2, 1), m.mixer_saturated);
        v(u8("esc_fault", 3, enumCodes(hal::EscFault::kNone, hal::kLastEscFault)), m.esc_fault);
        v(u32("last_command_sequence", 4), m.last_command_sequence);
        v(u32("commands_received", 8), m.commands_received);
        v(i64("command_age", 12, between(kNoCommandYet, kMaxReportedAge)), m.command_age);
        v(u32("params_revision", 20), m.params_revision);
        v(u32("link_dropped", 24), m.link_dropped);
        v(u32("link_unauthenticated", 28), m.link_unauthenticated);
        v(u32("send_failures", 32), m.send_failures);
    }
};

// PROTOCOL.md, "FollowerLinkStatus": one slot of Telemetry's follower table.
template <>
struct Layout<FollowerLinkStatus> {
    static constexpr std::string_view kName = "FollowerLinkStatus";
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(u16("id", 0, atLeast(1)), m.id);
        v(flag("alive", 2, 0), m.alive);
        v(flag("params_confirmed", 2, 1), m.params_confirmed);
        v(u8("esc_fault", 3, enumCodes(hal::EscFault::kNone, hal::kLastEscFault)), m.esc_fault);
        v(u32("last_heard_age_ms", 4), m.last_heard_age_ms);
        v(u32("dropped", 8), m.dropped);
        v(u32("unauthenticated", 12), m.unauthenticated);
        v(u32("follower_dropped", 16), m.follower_dropped);
        v(u32("send_failures", 20), m.send_failures);
    }
};

// PROTOCOL.md, "Telemetry (type 5)".
template <>
struct Layout<Telemetry> {
    static constexpr std::string_view kName = "Telemetry";
    static constexpr MessageType kType = MessageType::kTelemetry;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(vec3("position", 0), m.position);
        v(vec3("velocity", 24), m.velocity);
        v(vec3("attitude", 48), m.attitude);
        v(vec3("position_error", 72), m.position_error);
        v(u64("tick_count", 96), m.timing.tick_count);
        v(i64("max_lateness", 104, between(0, kMaxReportedAge)), m.timing.max_lateness);
        v(u32("deadline_misses", 112), m.timing.deadline_misses);
        v(u32("accepted", 116), m.links.accepted);
        v(u32("duplicates", 120), m.links.duplicates);
        v(u32("out_of_order", 124), m.links.out_of_order);
        v(u32("foreign", 128), m.links.foreign);
        v(u32("malformed", 132), m.links.malformed);
        v(u32("lost", 136), m.links.lost);
        v(u32("send_failures", 140), m.links.send_failures);
        v(u32("drain_bound_ticks", 144), m.links.drain_bound_ticks);
        v(u32("kernel_drops", 148), m.links.kernel_drops);
        v(mode("mode", 152), m.mode);
        v(u8("follower_count", 153, between(0, kMaxFollowers)), m.follower_count);
        v(u8("failures", 154, between(0, kAllFailureBits)), m.failures);
        v(zeros("reserved", 155, 1));
        v(slots("followers", 156, kMaxFollowers, 24, "follower_count"), m.followers,
          m.follower_count);
        v(u32("param_revision", 348), m.param_revision);
        v(u32("stale", 352), m.links.stale);
        v(u32("replayed", 356), m.links.replayed);
        v(u32("unauthenticated", 360), m.links.unauthenticated);
        v(u32("bad_mac", 364), m.links.bad_mac);
        v(u32("strangers", 368), m.links.strangers);
    }
};

// PROTOCOL.md, "FollowerParams (type 6)": the parameters a follower runs on
// that may change at run time, pushed by the leader.
template <>
struct Layout<FollowerParams> {
    static constexpr std::string_view kName = "FollowerParams";
    static constexpr MessageType kType = MessageType::kFollowerParams;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(u16("target_id", 0, atLeast(1)), m.target_id);
        v(u32("revision", 2, atLeast(1)), m.revision);  // 0 is a follower's own boot values
        v(i64("command_timeout", 6, between(1, kMaxPushedTimeout)), m.command_timeout);
        v(f64("command_hold", 14, positive()), m.command_hold);
        v(f64("idle_command", 22, realBetween(0.0, kMaxIdleCommand)), m.idle_command);
    }
};

// PROTOCOL.md, "ParamChanged (type 7)": one accepted parameter change.
template <>
struct Layout<ParamChanged> {
    static constexpr std::string_view kName = "ParamChanged";
    static constexpr MessageType kType = MessageType::kParamChanged;
    template <class V, class M>
    static constexpr void fields(V& v, M& m) {
        v(u32("revision", 0, atLeast(1)), m.revision);
        v(u64("tick", 4), m.tick);
        v(u8("width", 12, between(1, kParamValues)), m.width);
        v(chars("name", 13, kParamNameBytes), m.name);
        v(vec4("old_value", 45), m.old_value);
        v(vec4("new_value", 77), m.new_value);
    }
};

// The messages in type-code order; Message (link_protocol.hpp) lists the same.
template <class... T>
struct TypeList {};
using Messages = TypeList<GroundToLeader, GroundCommand, FollowerCommand, FollowerHealth, Telemetry,
                          FollowerParams, ParamChanged>;

// ---- What the tables give at compile time ----

namespace detail {

// Calls f(spec) for every row, ignoring the members.
template <class F>
struct RowVisitor {
    F f;
    template <class... Member>
    constexpr void operator()(const FieldSpec& s, Member&...) {
        f(s);
    }
};

}  // namespace detail

template <class T, class F>
constexpr void forEachRow(F f) {
    T m{};
    detail::RowVisitor<F> v{f};
    Layout<T>::fields(v, m);
}

template <class T>
constexpr std::size_t rowCount() {
    std::size_t n = 0;
    forEachRow<T>([&](const FieldSpec&) { ++n; });
    return n;
}

// The table's rows, as PROTOCOL.md lists them.
template <class T>
constexpr std::array<FieldSpec, rowCount<T>()> specs() {
    std::array<FieldSpec, rowCount<T>()> out{};
    std::size_t n = 0;
    forEachRow<T>([&](const FieldSpec& s) { out[n++] = s; });
    return out;
}

// Bytes from the first to the last row: the payload (or slot, header) size.
template <class T>
constexpr std::size_t kSize = [] {
    std::size_t end = 0;
    for (const FieldSpec& s : specs<T>()) end = std::max<std::size_t>(end, s.offset + s.size);
    return end;
}();

template <class T>
constexpr MessageType kTypeOf = Layout<T>::kType;

// Header + payload + auth fields + MAC + CRC of a message type.
template <class T>
constexpr std::size_t kMessageSize = kHeaderSize + kSize<T> + kAuthTagLength + kCrcSize;

template <class... T>
constexpr std::size_t largestMessage(TypeList<T...>) {
    return std::max({kMessageSize<T>...});
}
// The largest message of this version (datagram buffers must hold it).
inline constexpr std::size_t kLargestMessage = largestMessage(Messages{});

// Per payload offset, the bits of that byte some flag row names; the others
// are reserved and must be 0.
template <class T>
constexpr std::array<std::uint8_t, kSize<T>> kFlagBits = [] {
    std::array<std::uint8_t, kSize<T>> bits{};
    for (const FieldSpec& s : specs<T>())
        if (s.type == WireType::kFlags) bits[s.offset] |= s.bit;
    return bits;
}();

namespace detail {

// Which wire types a member of C++ type M may travel as.
template <class M>
constexpr bool fits(WireType t) {
    using std::same_as;
    if constexpr (same_as<M, Vec3Wire>) return t == WireType::kVec3;
    if constexpr (same_as<M, Vec4Wire>) return t == WireType::kVec4;
    if constexpr (same_as<M, double>) return t == WireType::kF64 || t == WireType::kF32;
    if constexpr (same_as<M, bool>) return t == WireType::kBool || t == WireType::kFlags;
    if constexpr (same_as<M, Mode>) return t == WireType::kMode;
    if constexpr (same_as<M, Command> || same_as<M, MessageType> || same_as<M, hal::EscFault> ||
                  same_as<M, std::uint8_t>)
        return t == WireType::kU8;
    if constexpr (same_as<M, std::uint16_t>) return t == WireType::kU16;
    if constexpr (same_as<M, std::uint32_t>) return t == WireType::kU32;
    if constexpr (same_as<M, std::uint64_t>) return t == WireType::kU64;
    if constexpr (same_as<M, std::int64_t>) return t == WireType::kI64;
    return false;
}

template <class T>
struct TypeChecker {
    bool ok = true;
    constexpr void operator()(const FieldSpec& s) { ok = ok && s.type == WireType::kZeros; }
    template <class M>
    constexpr void operator()(const FieldSpec& s, M&) {
        ok = ok && fits<std::remove_const_t<M>>(s.type);
    }
    template <std::size_t N>
    constexpr void operator()(const FieldSpec& s, std::array<char, N>&) {
        ok = ok && s.type == WireType::kChars && s.size == N;
    }
    template <class S, std::size_t N, class C>
    constexpr void operator()(const FieldSpec& s, std::array<S, N>&, C&) {
        ok = ok && s.type == WireType::kSlots && s.count == N && s.stride == kSize<S>;
    }
};

}  // namespace detail

// True when T's table is well formed: the rows tile [0, size) in order with
// no gap or overlap (flag rows of one byte share it, with distinct bits),
// each row's size is its type's, each member fits its wire type, and a slots
// row follows its count row, whose range ends at the slot count.
template <class T>
constexpr bool checkTable() {
    constexpr auto rows = specs<T>();
    std::size_t end = 0;
    for (std::size_t k = 0; k < rows.size(); ++k) {
        const FieldSpec& s = rows[k];
        const bool shares_flag_byte = k > 0 && s.type == WireType::kFlags &&
                                      rows[k - 1].type == WireType::kFlags &&
                                      rows[k - 1].offset == s.offset && rows[k - 1].bit < s.bit;
        if (shares_flag_byte) continue;
        if (s.offset != end || s.size == 0) return false;
        if (fixedSize(s.type) != 0 && s.size != fixedSize(s.type)) return false;
        if (s.type == WireType::kSlots) {
            bool counted = false;
            for (std::size_t j = 0; j < k; ++j)
                counted = counted || (rows[j].name == s.count_field && rows[j].ranged &&
                                      rows[j].min == 0 && rows[j].max == s.count);
            if (!counted) return false;
        }
        end = s.offset + s.size;
    }
    T m{};
    detail::TypeChecker<T> checker;
    Layout<T>::fields(checker, m);
    return checker.ok;
}

}  // namespace rigidlift::firmware::link::layout
