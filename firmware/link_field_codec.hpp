// The field-level codec of the link messages: writes and reads one table's
// members at their rows' offsets (link_tables.hpp), with every range rule of
// PROTOCOL.md. link_protocol.cpp frames them (header, auth fields, MAC, CRC);
// this is its private part, included there only. No heap, no exceptions.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <type_traits>

#include "base/little_endian.hpp"
#include "firmware/link_layout.hpp"
#include "firmware/link_protocol.hpp"

namespace rigidlift::firmware::link::codec {

using layout::FieldSpec;
using layout::Layout;
using layout::WireType;

// float32 carries any finite double up to FLT_MAX in magnitude (rounded to
// nearest); beyond that the conversion is undefined behaviour, so refuse.
inline bool fitsFloat(double v) noexcept {
    return std::isfinite(v) &&
           std::fabs(v) <= static_cast<double>(std::numeric_limits<float>::max());
}

inline bool inRange(const FieldSpec& f, std::int64_t v) noexcept {
    return !f.ranged || (v >= f.min && v <= f.max);
}

// A finite number against its row's range (PROTOCOL.md: "> a" or "a..b").
inline bool inRealRange(const FieldSpec& f, double v) noexcept {
    if (!f.real_ranged) return true;
    const bool above_min = f.real.min_open ? v > f.real.min : v >= f.real.min;
    return above_min && v <= f.real.max;
}

inline bool printable(char c) noexcept {
    return c >= 0x20 && c <= 0x7E;
}

// PROTOCOL.md, chars: printable ASCII, then NULs to the end. The index of the
// first byte that breaks the rule, or n when none does.
template <class ByteAt>
inline std::size_t firstBadChar(std::size_t n, ByteAt at) noexcept {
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
inline std::int64_t asInteger(T v) noexcept {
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

}  // namespace rigidlift::firmware::link::codec
