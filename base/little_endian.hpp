// Little-endian fields in a byte buffer: the one codec under the link protocol
// (firmware/link_protocol) and the live SIL's world wire (hal/host/world_wire).
// Both cursors check bounds on every field: past the end a write is dropped
// and a read gives 0, and ok() turns false for good, so a caller checks once
// at the end instead of before every field.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>

namespace rigidlift::base {

inline void storeLittleEndian(std::uint8_t* out, std::uint64_t value, int bytes) noexcept {
    for (int k = 0; k < bytes; ++k) out[k] = static_cast<std::uint8_t>(value >> (8 * k));
}

inline std::uint64_t loadLittleEndian(const std::uint8_t* in, int bytes) noexcept {
    std::uint64_t value = 0;
    for (int k = 0; k < bytes; ++k) value |= static_cast<std::uint64_t>(in[k]) << (8 * k);
    return value;
}

class LittleEndianWriter {
  public:
    explicit LittleEndianWriter(std::span<std::uint8_t> out, std::size_t at = 0) noexcept
        : out_(out), at_(at), ok_(at <= out.size()) {}

    void u8(std::uint8_t v) noexcept { put(v, 1); }
    void u16(std::uint16_t v) noexcept { put(v, 2); }
    void u32(std::uint32_t v) noexcept { put(v, 4); }
    void u64(std::uint64_t v) noexcept { put(v, 8); }
    void i64(std::int64_t v) noexcept { put(static_cast<std::uint64_t>(v), 8); }
    void f32(float v) noexcept { put(std::bit_cast<std::uint32_t>(v), 4); }
    void f64(double v) noexcept { put(std::bit_cast<std::uint64_t>(v), 8); }
    void zeros(std::size_t n) noexcept {
        for (std::size_t k = 0; k < n; ++k) put(0, 1);
    }

    std::size_t position() const noexcept { return at_; }
    bool ok() const noexcept { return ok_; }

  private:
    void put(std::uint64_t v, int bytes) noexcept {
        if (!ok_ || out_.size() - at_ < static_cast<std::size_t>(bytes)) {
            ok_ = false;
            return;
        }
        storeLittleEndian(out_.data() + at_, v, bytes);
        at_ += static_cast<std::size_t>(bytes);
    }
    std::span<std::uint8_t> out_;
    std::size_t at_;
    bool ok_;
};

class LittleEndianReader {
  public:
    explicit LittleEndianReader(std::span<const std::uint8_t> in, std::size_t at = 0) noexcept
        : in_(in), at_(at), ok_(at <= in.size()) {}

    std::uint8_t u8() noexcept { return static_cast<std::uint8_t>(take(1)); }
    std::uint16_t u16() noexcept { return static_cast<std::uint16_t>(take(2)); }
    std::uint32_t u32() noexcept { return static_cast<std::uint32_t>(take(4)); }
    std::uint64_t u64() noexcept { return take(8); }
    std::int64_t i64() noexcept { return static_cast<std::int64_t>(take(8)); }
    float f32() noexcept { return std::bit_cast<float>(static_cast<std::uint32_t>(take(4))); }
    double f64() noexcept { return std::bit_cast<double>(take(8)); }

    std::size_t position() const noexcept { return at_; }
    bool ok() const noexcept { return ok_; }

  private:
    std::uint64_t take(int bytes) noexcept {
        if (!ok_ || in_.size() - at_ < static_cast<std::size_t>(bytes)) {
            ok_ = false;
            return 0;
        }
        const std::uint64_t v = loadLittleEndian(in_.data() + at_, bytes);
        at_ += static_cast<std::size_t>(bytes);
        return v;
    }
    std::span<const std::uint8_t> in_;
    std::size_t at_;
    bool ok_;
};

}  // namespace rigidlift::base
