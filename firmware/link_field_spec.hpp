// The vocabulary of the link's layout tables (link_tables.hpp): the wire
// types of PROTOCOL.md, the range rules of its Range column, and FieldSpec,
// one row of a table, with the row builders that make a table read like the
// document. Everything is constexpr, with no heap.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string_view>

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
constexpr FieldSpec f32(std::string_view name, std::uint16_t at, RealRange r) noexcept {
    FieldSpec f = row(name, at, WireType::kF32, 4);
    f.real_ranged = true;
    f.real = r;
    return f;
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

}  // namespace rigidlift::firmware::link::layout
