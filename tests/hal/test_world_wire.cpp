// The live SIL's world wire (hal/host/world_wire.hpp): sizes from the field
// layout, round trips, and every kind of bad datagram refused with its reason.
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>

#include "hal/host/world_wire.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::hal::host::wire;

namespace {

using Buffer = std::array<std::uint8_t, kMaxSize>;

// Header 4 (magic) + 1 (version) + 1 (type), then the payload field by field.
constexpr std::size_t kHeader = 6;
// ImuFrame: slot, time, gyro, accel, failed, gyro bias, two densities, seed.
constexpr std::size_t kImuBytes = kHeader + 1 + 8 + 3 * 8 + 3 * 8 + 1 + 8 + 8 + 8 + 8;
constexpr std::size_t kMotorBytes = kHeader + 1 + 1 + 4 * 8;
constexpr std::size_t kMocapBytes = kHeader + 8 + 3 * 8 + 8 + 3 * 8 + 3 * 8 + 3 * 8 + 1;
constexpr std::size_t kStartBytes = kHeader + 1;

MotorFrame motors() {
    MotorFrame m;
    m.slot = 2;
    m.armed = true;
    m.commands = {0.0, 0.25, 0.5, 1.0};
    return m;
}

std::span<const std::uint8_t> view(const Buffer& b, std::size_t n) {
    return {b.data(), n};
}

}  // namespace

TEST_GROUP(WorldWire){};

TEST(WorldWire, SizesFollowTheFieldLayout) {
    Buffer b{};
    CHECK_EQUAL(kImuBytes, encode(ImuFrame{1, 5, {}, {}}, b));
    CHECK_EQUAL(kMotorBytes, encode(motors(), b));
    CHECK_EQUAL(kMocapBytes, encode(MocapFrame{}, b));
    CHECK_EQUAL(kStartBytes, encode(StartFrame{}, b));
}

TEST(WorldWire, HeaderIsLittleEndianMagicVersionType) {
    Buffer b{};
    encode(StartFrame{}, b);
    CHECK_EQUAL(0x52, b[0]);  // 'R': kMagic 0x44574C52 low byte first
    CHECK_EQUAL(0x4C, b[1]);
    CHECK_EQUAL(0x57, b[2]);
    CHECK_EQUAL(0x44, b[3]);
    CHECK_EQUAL(kVersion, b[4]);
    CHECK_EQUAL(static_cast<int>(Type::kStart), b[5]);
}

TEST(WorldWire, RoundTripsKeepEveryField) {
    Buffer b{};
    ImuFrame imu{3, 123'456'789, {0.1, -0.2, 0.3}, {-1.0, 2.0, 9.81}};
    imu.failed = true;
    imu.gyro_bias = 0.0017;
    imu.gyro_noise_density = 1.2e-4;
    imu.accel_noise_density = 1.8e-3;
    imu.noise_seed = 0xFEDCBA9876543210ull;
    ImuFrame imu_back;
    CHECK(decode(view(b, encode(imu, b)), imu_back) == Status::kOk);
    CHECK_EQUAL(3, imu_back.slot);
    CHECK(imu_back.failed);
    DOUBLES_EQUAL(0.0017, imu_back.gyro_bias, 0.0);
    DOUBLES_EQUAL(1.2e-4, imu_back.gyro_noise_density, 0.0);
    DOUBLES_EQUAL(1.8e-3, imu_back.accel_noise_density, 0.0);
    CHECK(imu_back.noise_seed == 0xFEDCBA9876543210ull);
    CHECK_EQUAL(123'456'789, imu_back.world_time);
    for (int k = 0; k < 3; ++k) {
        DOUBLES_EQUAL(imu.gyro[k], imu_back.gyro[k], 0.0);
        DOUBLES_EQUAL(imu.accel[k], imu_back.accel[k], 0.0);
    }

    MotorFrame m_back;
    CHECK(decode(view(b, encode(motors(), b)), m_back) == Status::kOk);
    CHECK_EQUAL(2, m_back.slot);
    CHECK(m_back.armed);
    for (int k = 0; k < 4; ++k) DOUBLES_EQUAL(motors().commands[k], m_back.commands[k], 0.0);

    MocapFrame mocap;
    mocap.world_time = 40'000'000;
    mocap.position = {1.0, -2.0, 0.5};
    mocap.yaw = -3.0;
    mocap.true_position = {1.001, -2.001, 0.499};
    mocap.true_velocity = {0.1, 0.2, -0.3};
    mocap.true_attitude = {0.01, -0.02, -3.001};
    mocap.crashed = true;
    MocapFrame mocap_back;
    CHECK(decode(view(b, encode(mocap, b)), mocap_back) == Status::kOk);
    CHECK_EQUAL(40'000'000, mocap_back.world_time);
    DOUBLES_EQUAL(-3.0, mocap_back.yaw, 0.0);
    for (int k = 0; k < 3; ++k) {
        DOUBLES_EQUAL(mocap.position[k], mocap_back.position[k], 0.0);
        DOUBLES_EQUAL(mocap.true_position[k], mocap_back.true_position[k], 0.0);
        DOUBLES_EQUAL(mocap.true_velocity[k], mocap_back.true_velocity[k], 0.0);
        DOUBLES_EQUAL(mocap.true_attitude[k], mocap_back.true_attitude[k], 0.0);
    }
    CHECK(mocap_back.crashed);

    StartFrame s_back{9};
    CHECK(decode(view(b, encode(StartFrame{}, b)), s_back) == Status::kOk);
    CHECK_EQUAL(0, s_back.slot);
}

TEST(WorldWire, EncodeRefusesNonFiniteAndShortBuffers) {
    Buffer b{};
    MotorFrame m = motors();
    m.commands[1] = std::numeric_limits<double>::quiet_NaN();
    CHECK_EQUAL(0u, encode(m, b));
    ImuFrame imu{1, 0, {}, {}};
    imu.accel[2] = std::numeric_limits<double>::infinity();
    CHECK_EQUAL(0u, encode(imu, b));
    std::array<std::uint8_t, kMotorBytes - 1> small{};
    CHECK_EQUAL(0u, encode(motors(), small));
}

TEST(WorldWire, HeaderFaultsAreNamed) {
    Buffer b{};
    const std::size_t n = encode(motors(), b);
    MotorFrame out;
    Type t{};
    CHECK(peek(view(b, 5), t) == Status::kTooShort);
    Buffer bad = b;
    bad[0] ^= 0xFF;
    CHECK(decode(view(bad, n), out) == Status::kBadMagic);
    bad = b;
    bad[4] = kVersion + 1;
    CHECK(decode(view(bad, n), out) == Status::kBadVersion);
    bad = b;
    bad[5] = 77;
    CHECK(decode(view(bad, n), out) == Status::kBadType);
    CHECK(decode(view(b, n - 1), out) == Status::kBadSize);
    CHECK(decode(view(b, n + 1), out) == Status::kBadSize);
    // A valid IMU datagram is not a motor frame.
    const std::size_t imu_n = encode(ImuFrame{1, 0, {}, {}}, b);
    CHECK(decode(view(b, imu_n), out) == Status::kBadType);
}

TEST(WorldWire, FieldFaultsAreRefused) {
    Buffer b{};
    MotorFrame out;
    const std::size_t n = encode(motors(), b);
    // Commands start after header, slot, armed: offset 8, 8 bytes each.
    auto with_command = [&](int k, double v) {
        Buffer c = b;
        const std::uint64_t bits = std::bit_cast<std::uint64_t>(v);
        for (int j = 0; j < 8; ++j) c[8 + 8 * k + j] = static_cast<std::uint8_t>(bits >> (8 * j));
        return c;
    };
    CHECK(decode(view(with_command(0, 0.0), n), out) == Status::kOk);
    CHECK(decode(view(with_command(0, -0.001), n), out) == Status::kBadField);
    CHECK(decode(view(with_command(3, 1.001), n), out) == Status::kBadField);
    CHECK(decode(view(with_command(2, std::numeric_limits<double>::quiet_NaN()), n), out) ==
          Status::kBadField);
    Buffer c = b;
    c[7] = 2;  // armed is 0 or 1
    CHECK(decode(view(c, n), out) == Status::kBadField);
    c = b;
    c[6] = 0;  // slot 0 is the ground station, never a vehicle
    CHECK(decode(view(c, n), out) == Status::kBadField);

    const std::size_t s = encode(StartFrame{}, b);
    b[6] = 1;  // only the ground station starts the world
    StartFrame start;
    CHECK(decode(view(b, s), start) == Status::kBadField);

    const std::size_t m = encode(MocapFrame{}, b);
    b[m - 1] = 2;  // crashed is 0 or 1
    MocapFrame mocap;
    CHECK(decode(view(b, m), mocap) == Status::kBadField);

    // ImuFrame: failed sits after header, slot, time, gyro, accel (6 + 1 + 8 + 48 = 63);
    // the gyro noise density after it and the bias (64 + 8 = 72).
    const std::size_t i = encode(ImuFrame{1, 0, {}, {}}, b);
    ImuFrame imu;
    CHECK(decode(view(b, i), imu) == Status::kOk);
    Buffer f = b;
    f[63] = 2;  // failed is 0 or 1
    CHECK(decode(view(f, i), imu) == Status::kBadField);
    f = b;
    const std::uint64_t negative = std::bit_cast<std::uint64_t>(-1e-4);
    for (int j = 0; j < 8; ++j) f[72 + j] = static_cast<std::uint8_t>(negative >> (8 * j));
    CHECK(decode(view(f, i), imu) == Status::kBadField);  // a density is never negative
}
