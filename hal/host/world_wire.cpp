#include "hal/host/world_wire.hpp"

#include <cmath>

#include "base/little_endian.hpp"

namespace rigidlift::hal::host::wire {
namespace {

// Header: magic u32, version u8, type u8, then the payload.
constexpr std::size_t kHeader = 6;
constexpr std::size_t kImuSize = kHeader + 1 + 8 + 6 * 8 + 1 + 3 * 8 + 8;
constexpr std::size_t kMotorSize = kHeader + 1 + 1 + 4 * 8;
constexpr std::size_t kMocapSize = kHeader + 8 + 3 * 8 + 8 + 9 * 8 + 1;
constexpr std::size_t kStartSize = kHeader + 1;

std::size_t sizeOf(Type t) {
    switch (t) {
        case Type::kImu:
            return kImuSize;
        case Type::kMotors:
            return kMotorSize;
        case Type::kMocap:
            return kMocapSize;
        case Type::kStart:
            return kStartSize;
    }
    return 0;
}

// The base codec plus the world wire's rule: every double must be finite.
class Writer {
  public:
    explicit Writer(std::span<std::uint8_t> out) : le_(out) {}
    void u8(std::uint8_t v) { le_.u8(v); }
    void u64(std::uint64_t v) { le_.u64(v); }
    void f64(double v) {
        if (!std::isfinite(v)) finite_ = false;
        le_.f64(v);
    }
    void header(Type t) {
        le_.u32(kMagic);
        le_.u8(kVersion);
        le_.u8(static_cast<std::uint8_t>(t));
    }
    std::size_t done() const { return le_.ok() && finite_ ? le_.position() : 0; }

  private:
    base::LittleEndianWriter le_;
    bool finite_ = true;
};

// Reads the payload of a datagram whose size peek() has checked.
class Reader {
  public:
    explicit Reader(std::span<const std::uint8_t> in) : le_(in, kHeader) {}
    std::uint8_t u8() { return le_.u8(); }
    std::uint64_t u64() { return le_.u64(); }
    double f64() {
        const double v = le_.f64();
        if (!std::isfinite(v)) finite_ = false;
        return v;
    }
    bool finite() const { return finite_ && le_.ok(); }

  private:
    base::LittleEndianReader le_;
    bool finite_ = true;
};

Status expect(std::span<const std::uint8_t> d, Type want) {
    Type t{};
    const Status s = peek(d, t);
    if (s != Status::kOk) return s;
    return t == want ? Status::kOk : Status::kBadType;
}

}  // namespace

const char* toString(Status s) noexcept {
    switch (s) {
        case Status::kOk:
            return "ok";
        case Status::kTooShort:
            return "shorter than a header";
        case Status::kBadMagic:
            return "not a world datagram (magic)";
        case Status::kBadVersion:
            return "another world-wire version";
        case Status::kBadType:
            return "unknown or unexpected type";
        case Status::kBadSize:
            return "size does not match its type";
        case Status::kBadField:
            return "a field out of range or not finite";
    }
    return "?";
}

std::size_t encode(const ImuFrame& m, std::span<std::uint8_t> out) noexcept {
    Writer w(out);
    w.header(Type::kImu);
    w.u8(m.slot);
    w.u64(static_cast<std::uint64_t>(m.world_time));
    for (double v : m.gyro) w.f64(v);
    for (double v : m.accel) w.f64(v);
    w.u8(m.failed ? 1 : 0);
    w.f64(m.gyro_bias);
    w.f64(m.gyro_noise_density);
    w.f64(m.accel_noise_density);
    w.u64(m.noise_seed);
    return w.done();
}

std::size_t encode(const MotorFrame& m, std::span<std::uint8_t> out) noexcept {
    Writer w(out);
    w.header(Type::kMotors);
    w.u8(m.slot);
    w.u8(m.armed ? 1 : 0);
    for (double v : m.commands) w.f64(v);
    return w.done();
}

std::size_t encode(const MocapFrame& m, std::span<std::uint8_t> out) noexcept {
    Writer w(out);
    w.header(Type::kMocap);
    w.u64(static_cast<std::uint64_t>(m.world_time));
    for (double v : m.position) w.f64(v);
    w.f64(m.yaw);
    for (double v : m.true_position) w.f64(v);
    for (double v : m.true_velocity) w.f64(v);
    for (double v : m.true_attitude) w.f64(v);
    w.u8(m.crashed ? 1 : 0);
    return w.done();
}

std::size_t encode(const StartFrame& m, std::span<std::uint8_t> out) noexcept {
    Writer w(out);
    w.header(Type::kStart);
    w.u8(m.slot);
    return w.done();
}

Status peek(std::span<const std::uint8_t> d, Type& type) noexcept {
    if (d.size() < kHeader) return Status::kTooShort;
    const auto magic = static_cast<std::uint32_t>(base::loadLittleEndian(d.data(), 4));
    if (magic != kMagic) return Status::kBadMagic;
    if (d[4] != kVersion) return Status::kBadVersion;
    type = static_cast<Type>(d[5]);
    const std::size_t size = sizeOf(type);
    if (size == 0) return Status::kBadType;
    if (d.size() != size) return Status::kBadSize;
    return Status::kOk;
}

Status decode(std::span<const std::uint8_t> d, ImuFrame& m) noexcept {
    if (const Status s = expect(d, Type::kImu); s != Status::kOk) return s;
    Reader r(d);
    ImuFrame out;
    out.slot = r.u8();
    out.world_time = static_cast<Nanoseconds>(r.u64());
    for (double& v : out.gyro) v = r.f64();
    for (double& v : out.accel) v = r.f64();
    const std::uint8_t failed = r.u8();
    out.gyro_bias = r.f64();
    out.gyro_noise_density = r.f64();
    out.accel_noise_density = r.f64();
    out.noise_seed = r.u64();
    if (!r.finite() || out.slot == 0 || out.world_time < 0 || failed > 1 || out.gyro_bias < 0.0 ||
        out.gyro_noise_density < 0.0 || out.accel_noise_density < 0.0)
        return Status::kBadField;
    out.failed = failed == 1;
    m = out;
    return Status::kOk;
}

Status decode(std::span<const std::uint8_t> d, MotorFrame& m) noexcept {
    if (const Status s = expect(d, Type::kMotors); s != Status::kOk) return s;
    Reader r(d);
    MotorFrame out;
    out.slot = r.u8();
    const std::uint8_t armed = r.u8();
    for (double& v : out.commands) v = r.f64();
    if (!r.finite() || out.slot == 0 || armed > 1) return Status::kBadField;
    for (double v : out.commands) {
        if (v < 0.0 || v > 1.0) return Status::kBadField;
    }
    out.armed = armed == 1;
    m = out;
    return Status::kOk;
}

Status decode(std::span<const std::uint8_t> d, MocapFrame& m) noexcept {
    if (const Status s = expect(d, Type::kMocap); s != Status::kOk) return s;
    Reader r(d);
    MocapFrame out;
    out.world_time = static_cast<Nanoseconds>(r.u64());
    for (double& v : out.position) v = r.f64();
    out.yaw = r.f64();
    for (double& v : out.true_position) v = r.f64();
    for (double& v : out.true_velocity) v = r.f64();
    for (double& v : out.true_attitude) v = r.f64();
    const std::uint8_t crashed = r.u8();
    if (!r.finite() || crashed > 1 || out.world_time < 0) return Status::kBadField;
    out.crashed = crashed == 1;
    m = out;
    return Status::kOk;
}

Status decode(std::span<const std::uint8_t> d, StartFrame& m) noexcept {
    if (const Status s = expect(d, Type::kStart); s != Status::kOk) return s;
    Reader r(d);
    StartFrame out;
    out.slot = r.u8();
    if (out.slot != 0) return Status::kBadField;
    m = out;
    return Status::kOk;
}

}  // namespace rigidlift::hal::host::wire
