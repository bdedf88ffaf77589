// The byte layout of every link message, written once: one table per message
// (link_tables.hpp, in the vocabulary of link_field_spec.hpp: field name,
// payload offset, wire type, range rule), each row bound to the struct member
// it carries. The encoder and decoder (link_protocol.cpp) walk these tables,
// and tests/firmware/test_link_layout.cpp checks them row by row against the
// tables of firmware/PROTOCOL.md, so code and document cannot drift apart.
//
// A table is Layout<T>::fields(v, m): it calls the visitor `v` once per row,
// in wire order, with the row's FieldSpec and a reference to m's member (a
// zeros row has no member; the slots row also gets the count of used slots).
// The same table thus encodes (const m), decodes (mutable m), and lists its
// rows at compile time. This header is what the tables give at compile time:
// specs<T>(), the sizes, the flag bits, and checkTable<T>(), which proves that
// the rows tile the payload exactly and that every member's C++ type fits its
// wire type. Everything is constexpr or noexcept, with no heap.
#pragma once

#include <algorithm>
#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "firmware/link_field_spec.hpp"
#include "firmware/link_protocol.hpp"
#include "firmware/link_tables.hpp"

namespace rigidlift::firmware::link::layout {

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
