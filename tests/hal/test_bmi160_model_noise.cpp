// The BMI160 register model's sensor errors, read at register level as a
// driver would (SPI read bit, burst from GYR_X_L): white noise of the
// datasheet's densities at the configured output data rate, and the gyro
// bias. Expected values come from the BMI160 figures and the register
// scales alone (protocols.md B1-B3), not from the model's code.
#include <array>
#include <cmath>
#include <cstdint>

#include "hal/host/bmi160_model.hpp"
#include "hal/host/lockstep_clock.hpp"
#include "hal/host/world.hpp"
#include "moments.hpp"

// CppUTest last: its leak detector redefines `new` for everything after it.
#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::hal;
using namespace rigidlift::hal::host;
using rigidlift::test::Moments;

namespace {

struct AtRest final : ImuTruthSource {
    ImuTruth imuTruth() const noexcept override {
        ImuTruth t;
        t.accel = control::Vec3(0.0, 0.0, 9.81);
        return t;
    }
};

void writeRegister(Bmi160Model& m, LockstepClock& clock, std::uint8_t reg, std::uint8_t value) {
    const std::array<std::uint8_t, 2> tx{static_cast<std::uint8_t>(reg & 0x7F), value};
    std::array<std::uint8_t, 2> rx{};
    CHECK(m.transfer(tx, rx));
    clock.advance(500'000);  // > 450 us between writes while suspended (B1)
}

}  // namespace

TEST_GROUP(Bmi160ModelNoise){};

TEST(Bmi160ModelNoise, DataRegistersCarryTheDatasheetDensitiesAtTheOutputRate) {
    // sigma = density sqrt(ODR) at 1600 Hz (sqrt = 40):
    //   gyro  0.007 deg/s/sqrt(Hz) -> 0.28 deg/s; at +-125 deg/s, 262.4 LSB/(deg/s)
    //         (the datasheet's nominal 16.4 x 16) -> 73.47 LSB
    //   accel 180 ug/sqrt(Hz) -> 7.2 mg; at +-2 g, 16384 LSB/g -> 117.96 LSB
    // bias 0.1 deg/s -> 26.24 LSB on each gyro axis, sign from the seed.
    // Quantisation adds 1/12 LSB^2 of variance (0.001 % here). With N = 32000
    // samples: a mean within 5 sigma/sqrt(N), a sigma within 5/sqrt(2N) = 2 %.
    const SimParams sim{};
    Bmi160ModelParams p;
    p.gyro_noise_density = sim.gyro_noise_density;
    p.accel_noise_density = sim.accel_noise_density;
    p.gyro_bias = sim.gyro_bias;
    p.seed = 42;
    LockstepClock clock;
    AtRest truth;
    Bmi160Model m(truth, clock, p);
    clock.advance(10'000'000);  // power-up
    std::array<std::uint8_t, 2> tx{0xFF, 0x00}, rx{};
    CHECK(m.transfer(tx, rx));            // the dummy read of 0x7F: SPI from here on
    writeRegister(m, clock, 0x40, 0x2C);  // ACC_CONF: 1600 Hz, normal filter
    writeRegister(m, clock, 0x41, 0x03);  // ACC_RANGE: +-2 g
    writeRegister(m, clock, 0x42, 0x2C);  // GYR_CONF: 1600 Hz
    writeRegister(m, clock, 0x43, 0x04);  // GYR_RANGE: +-125 deg/s
    writeRegister(m, clock, 0x7E, 0x11);  // accel normal
    clock.advance(4'000'000);
    writeRegister(m, clock, 0x7E, 0x15);  // gyro normal
    clock.advance(81'000'000);

    constexpr int kN = 32000;
    constexpr double kGyroLsbPerDps = 262.4, kAccelLsbPerG = 16384.0;
    const double gyro_sigma = 0.28 * kGyroLsbPerDps;
    const double accel_sigma = 7.2e-3 * kAccelLsbPerG;
    const double bias = 0.1 * kGyroLsbPerDps;
    std::array<Moments, 3> g{}, a{};
    for (int k = 0; k < kN; ++k) {
        clock.advance(625'000);  // one 1600 Hz period
        std::array<std::uint8_t, 13> burst_tx{0x8C}, burst_rx{};
        CHECK(m.transfer(burst_tx, burst_rx));
        for (int i = 0; i < 3; ++i) {
            const auto word = [&](int at) {
                return static_cast<double>(
                    static_cast<std::int16_t>(burst_rx[1 + at] | (burst_rx[2 + at] << 8)));
            };
            g[i].add(word(2 * i));
            a[i].add(word(6 + 2 * i));
        }
    }
    const double root_n = std::sqrt(static_cast<double>(kN));
    for (int i = 0; i < 3; ++i) {
        DOUBLES_EQUAL(bias, std::abs(g[i].mean), 5.0 * gyro_sigma / root_n);
        DOUBLES_EQUAL(gyro_sigma, g[i].sigma(), gyro_sigma * 5.0 / std::sqrt(2.0 * kN));
        DOUBLES_EQUAL(accel_sigma, a[i].sigma(), accel_sigma * 5.0 / std::sqrt(2.0 * kN));
    }
    DOUBLES_EQUAL(0.0, a[0].mean, 5.0 * accel_sigma / root_n);
    // 9.81 m/s^2 = 1.000341 g -> 16389.6 LSB
    DOUBLES_EQUAL(9.81 / 9.80665 * kAccelLsbPerG, a[2].mean, 5.0 * accel_sigma / root_n);
}

TEST(Bmi160ModelNoise, SetSensorErrorsEqualsConstructingWithThem) {
    // The live SIL learns the errors from the world's first frame: the same
    // seed must give the same bias signs and noise as the lockstep model.
    const SimParams sim{};
    Bmi160ModelParams p;
    p.gyro_noise_density = sim.gyro_noise_density;
    p.accel_noise_density = sim.accel_noise_density;
    p.gyro_bias = sim.gyro_bias;
    p.seed = 7;
    LockstepClock clock;
    AtRest truth;
    Bmi160Model built(truth, clock, p);
    Bmi160Model told(truth, clock, Bmi160ModelParams{});
    told.setSensorErrors(p.gyro_noise_density, p.accel_noise_density, p.gyro_bias, p.seed);
    // Both get every transfer at the same clock time.
    const auto both = [&](std::uint8_t reg, std::uint8_t value) {
        const std::array<std::uint8_t, 2> tx{reg, value};
        std::array<std::uint8_t, 2> rx{};
        CHECK(built.transfer(tx, rx));
        CHECK(told.transfer(tx, rx));
    };
    clock.advance(10'000'000);
    both(0xFF, 0x00);  // the dummy read
    both(0x7E, 0x11);
    clock.advance(4'000'000);
    both(0x7E, 0x15);
    clock.advance(90'000'000);
    for (int k = 0; k < 100; ++k) {
        clock.advance(10'000'000);
        std::array<std::uint8_t, 13> tx{0x8C}, a{}, b{};
        CHECK(built.transfer(tx, a));
        CHECK(told.transfer(tx, b));
        CHECK(a == b);
    }
}
