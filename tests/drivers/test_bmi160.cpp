// The BMI160 driver against the register-level model (hal/host/bmi160_model)
// on a manual clock. Expected values come from protocols.md section B and the
// hand computations in the comments.
#include <cmath>
#include <cstdint>

#include "bmi160_rig.hpp"
#include "drivers/bmi160.hpp"

// CppUTest last: its leak detector redefines `new` for everything after it.
#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::test;
using drivers::Bmi160;
using drivers::Bmi160Config;
using hal::ImuFault;
using hal::ImuSample;
using hal::Nanoseconds;
using hal::host::Bmi160Model;
using hal::host::Bmi160ModelParams;

namespace {

constexpr double kPi = 3.14159265358979323846;

Bmi160ModelParams noisy() {
    return noisyModel(Bmi160ModelParams{}.seed);
}

Bmi160Config noStuckCheck() {
    Bmi160Config c;
    c.stuck_frames = 0;  // noise off: a constant truth gives identical frames
    return c;
}

}  // namespace

TEST_GROUP(Bmi160Codes){};

TEST(Bmi160Codes, RangeAndRateCodesOfTheDataSheet) {
    // protocols.md B1/B3: ACC_RANGE 0x03/0x05/0x08/0x0C, GYR_RANGE 0..4,
    // ODR code 0x0C = 1600 Hz, 0x08 = 100 Hz; no 1000 Hz or 3200 Hz for both.
    CHECK_EQUAL(0x03, drivers::bmi160::accelRangeCode(2));
    CHECK_EQUAL(0x0C, drivers::bmi160::accelRangeCode(16));
    CHECK_EQUAL(-1, drivers::bmi160::accelRangeCode(6));
    CHECK_EQUAL(0, drivers::bmi160::gyroRangeCode(2000));
    CHECK_EQUAL(4, drivers::bmi160::gyroRangeCode(125));
    CHECK_EQUAL(0x0C, drivers::bmi160::odrCode(1600));
    CHECK_EQUAL(0x08, drivers::bmi160::odrCode(100));
    CHECK_EQUAL(-1, drivers::bmi160::odrCode(1000));
    CHECK_EQUAL(-1, drivers::bmi160::odrCode(3200));
    // LSB sizes (B3): 16 g -> 4.7884e-3 m/s^2; 2000 deg/s -> 2000/32768 deg/s
    // = 0.061035 deg/s = 1.06526e-3 rad/s (Linux: 1065 urad/s).
    DOUBLES_EQUAL(4.7884e-3, drivers::bmi160::accelScale(16), 1e-7);
    DOUBLES_EQUAL(1.06526e-3, drivers::bmi160::gyroScale(2000), 1e-8);
}

TEST(Bmi160Codes, ProperAxisMappings) {
    CHECK(drivers::isProperAxisMapping(control::Mat3::Identity()));
    control::Mat3 yaw90;  // sensor x -> body y, sensor y -> body -x
    yaw90 << 0, -1, 0, 1, 0, 0, 0, 0, 1;
    CHECK(drivers::isProperAxisMapping(yaw90));
    CHECK(drivers::isProperAxisMapping(control::rotationFromRollPitchYaw(0.1, -0.5, 2.0)));
    control::Mat3 mirror = control::Mat3::Identity();
    mirror(2, 2) = -1.0;  // det -1: a left-handed sensor frame
    CHECK_FALSE(drivers::isProperAxisMapping(mirror));
    CHECK_FALSE(drivers::isProperAxisMapping(2.0 * control::Mat3::Identity()));
    Bmi160Config c;
    c.sensor_to_body = mirror;
    CHECK(drivers::checkBmi160Config(c) != nullptr);
    c = Bmi160Config{};
    c.odr_hz = 1000;  // the chip has no 1 kHz rate
    CHECK(drivers::checkBmi160Config(c) != nullptr);
    CHECK(drivers::checkBmi160Config(Bmi160Config{}) == nullptr);
}

TEST_GROUP(Bmi160StartUp){};

TEST(Bmi160StartUp, TheDataSheetSequenceOnTheBus) {
    Rig rig;
    const Nanoseconds running_at = rig.startUp();
    CHECK(rig.imu.phase() == Bmi160::Phase::kRunning);
    CHECK(rig.imu.fault() == ImuFault::kNone);
    // Waits, by hand: power-up 10 ms + soft reset 100 ms + 5 config writes
    // with 0.5 ms each + FIFO flush 0.5 ms + accel 4 ms + gyro 81 ms = 198 ms.
    LONGS_EQUAL(198 * kMs, running_at);

    struct Expected {
        std::uint8_t tx0, tx1;
        int rx1;  // -1: don't care
    };
    const Expected expected[] = {
        {0xFF, 0x00, 0xFF},  // dummy read of 0x7F in I2C mode: not answered, switches to SPI
        {0x7E, 0xB6, -1},    // soft reset
        {0xFF, 0x00, 0xFF},  // dummy read again (the reset went back to I2C)
        {0x80, 0x00, 0xD1},  // CHIP_ID
        {0x40, 0x2C, -1},    // ACC_CONF: bwp normal (0x20) | 1600 Hz (0x0C)
        {0xC0, 0x00, 0x2C},  // read back
        {0x41, 0x0C, -1},    // ACC_RANGE +-16 g
        {0xC1, 0x00, 0x0C}, {0x42, 0x2C, -1},  // GYR_CONF 1600 Hz normal
        {0xC2, 0x00, 0x2C}, {0x43, 0x00, -1},  // GYR_RANGE +-2000 deg/s
        {0xC3, 0x00, 0x00}, {0x47, 0xC0, -1},  // FIFO_CONFIG_1: gyro + accel, headerless
        {0xC7, 0x00, 0xC0}, {0x7E, 0xB0, -1},  // FIFO flush
        {0x7E, 0x11, -1},                      // accel normal
        {0x7E, 0x15, -1},                      // gyro normal
        {0x83, 0x00, 0x14},                    // PMU_STATUS: acc 01, gyr 01
        {0x82, 0x00, 0x00},                    // ERR_REG clear
        {0x7E, 0xB0, -1},                      // flush the start-up frames
    };
    const int n = sizeof expected / sizeof expected[0];
    LONGS_EQUAL(n, rig.spi.kept);
    for (int k = 0; k < n; ++k) {
        const auto& r = rig.spi.records[k];
        LONGS_EQUAL(2, r.length);
        LONGS_EQUAL(expected[k].tx0, r.tx[0]);
        LONGS_EQUAL(expected[k].tx1, r.tx[1]);
        if (expected[k].rx1 >= 0) LONGS_EQUAL(expected[k].rx1, r.rx[1]);
    }
    LONGS_EQUAL(1, rig.imu.counters().init_attempts);
    CHECK(rig.model.spiMode());
}

TEST(Bmi160StartUp, NoSampleBeforeTheGyroHasStarted) {
    Rig rig(noStuckCheck());
    // Drive as the firmware would: service() and read() each 1 ms tick.
    Nanoseconds first_sample = -1;
    Nanoseconds gyro_commanded = -1;
    for (int k = 0; k < 400 && first_sample < 0; ++k) {
        rig.clock.advance(kMs);
        rig.imu.service(rig.clock.now());
        if (gyro_commanded < 0 && rig.spi.kept >= 17) gyro_commanded = rig.clock.now();
        ImuSample s;
        if (rig.imu.read(s)) first_sample = rig.clock.now();
        if (rig.imu.phase() != Bmi160::Phase::kRunning)
            CHECK(rig.imu.fault() == ImuFault::kStarting);
    }
    CHECK(gyro_commanded > 0);
    CHECK(first_sample > 0);
    // The gyro needs >= 80 ms after 0x15 (the driver waits 81 ms).
    CHECK(first_sample - gyro_commanded >= 80 * kMs);
    CHECK(first_sample < 300 * kMs);
}

TEST(Bmi160StartUp, ReadNeverTouchesTheBusWhileNotRunning) {
    Rig rig;
    ImuSample s;
    for (int k = 0; k < 2000 && rig.imu.phase() != Bmi160::Phase::kRunning; ++k) {
        rig.serviceStep(2'000 * kMs);
        if (rig.imu.phase() == Bmi160::Phase::kRunning) break;
        const long before = rig.spi.count;
        CHECK_FALSE(rig.imu.read(s));
        LONGS_EQUAL(before, rig.spi.count);
    }
    // Faulted (the chip vanishes while running): read() stops at once.
    rig.model.setPresence(Bmi160Model::Presence::kAbsentMisoHigh);
    for (int k = 0; k < 300; ++k) {
        rig.clock.advance(kMs);
        const bool running = rig.imu.phase() == Bmi160::Phase::kRunning;
        const long before = rig.spi.count;
        const bool got = rig.imu.read(s);
        if (!running) {
            CHECK_FALSE(got);
            LONGS_EQUAL(before, rig.spi.count);
        }
    }
    CHECK(rig.imu.fault() == ImuFault::kNotFound);
}

TEST(Bmi160StartUp, BadConfigNeverStarts) {
    Bmi160Config c;
    c.gyro_range_dps = 300;
    Rig rig(c);
    CHECK(rig.imu.configError() != nullptr);
    for (int k = 0; k < 10; ++k) rig.imu.service(k * 100 * kMs);
    LONGS_EQUAL(0, rig.spi.count);
    CHECK(rig.imu.fault() == ImuFault::kStarting);
}

TEST_GROUP(Bmi160Data){};

TEST(Bmi160Data, ScalingAtTheDefaultRanges) {
    Rig rig(noStuckCheck());
    rig.truth.truth.gyro = control::Vec3(1.0, -0.5, 0.25);
    rig.truth.truth.accel = control::Vec3(0.3, -0.2, 9.80665);
    CHECK(rig.startUp() > 0);
    ImuSample s;
    CHECK(rig.ticks(5, &s) == 5);
    // Gyro, +-2000 deg/s. The model (a chip at the data sheet's nominal 16.4
    // LSB/(deg/s)) gives 1 rad/s = 57.2958 deg/s -> 939.65 -> 940 LSB; the
    // driver's 2^15/2000 = 16.384 LSB/(deg/s) reads 940 / 16.384 = 57.373
    // deg/s = 1.001349 rad/s: 1 rad/s + 0.1 % (pitfall 8) + quantisation.
    // -0.5 -> -469.83 -> -470 LSB -> -0.500674; 0.25 -> 234.91 -> 235 -> 0.250337.
    DOUBLES_EQUAL(1.001349, s.gyro.x(), 1e-6);
    DOUBLES_EQUAL(-0.500674, s.gyro.y(), 1e-6);
    DOUBLES_EQUAL(0.250337, s.gyro.z(), 1e-6);
    // Accel, +-16 g, 2048 LSB/g, 4.78840e-3 m/s^2 per LSB: 9.80665 -> exactly
    // 2048 LSB -> 9.80665; 0.3 -> 62.65 -> 63 LSB -> 0.301669;
    // -0.2 -> -41.77 -> -42 LSB -> -0.201113.
    DOUBLES_EQUAL(0.301669, s.accel.x(), 1e-6);
    DOUBLES_EQUAL(-0.201113, s.accel.y(), 1e-6);
    DOUBLES_EQUAL(9.80665, s.accel.z(), 1e-9);
    // Within one LSB plus the 0.1 % convention difference of the truth.
    for (int a = 0; a < 3; ++a) {
        CHECK(std::abs(s.gyro[a] - rig.truth.truth.gyro[a]) <=
              1.06526e-3 + 1.1e-3 * std::abs(rig.truth.truth.gyro[a]));
        CHECK(std::abs(s.accel[a] - rig.truth.truth.accel[a]) <= 4.7884e-3);
    }
}

TEST(Bmi160Data, ScalingAtTheFinestRanges) {
    Bmi160Config c = noStuckCheck();
    c.accel_range_g = 2;
    c.gyro_range_dps = 125;
    Rig rig(c);
    rig.truth.truth.gyro = control::Vec3(1.0, 0.0, 0.0);
    rig.truth.truth.accel = control::Vec3(0.3, -0.2, 9.80665);
    CHECK(rig.startUp() > 0);
    LONGS_EQUAL(0x03, rig.model.reg(0x41));  // ACC_RANGE +-2 g
    LONGS_EQUAL(0x04, rig.model.reg(0x43));  // GYR_RANGE +-125 deg/s
    ImuSample s;
    CHECK(rig.ticks(3, &s) == 3);
    // +-125 deg/s: model 262.4 LSB/(deg/s): 57.2958 * 262.4 = 15034.41 -> 15034
    // LSB; driver 32768/125 = 262.144: 15034 / 262.144 = 57.3502 deg/s = 1.000949 rad/s.
    DOUBLES_EQUAL(1.000949, s.gyro.x(), 1e-6);
    // +-2 g, 16384 LSB/g, 5.98550e-4 m/s^2 per LSB: 0.3 -> 501.21 -> 501 LSB ->
    // 0.299874; -0.2 -> -334.14 -> -334 -> -0.199916; 9.80665 -> 16384 -> 9.80665.
    DOUBLES_EQUAL(0.299874, s.accel.x(), 1e-6);
    DOUBLES_EQUAL(-0.199916, s.accel.y(), 1e-6);
    DOUBLES_EQUAL(9.80665, s.accel.z(), 1e-9);
}

TEST(Bmi160Data, AxisMappingIntoTheBodyFrame) {
    // The chip is mounted yawed 90 degrees: sensor x along body y, sensor y
    // along body -x. R = sensor_to_body = [0 -1 0; 1 0 0; 0 0 1].
    control::Mat3 r;
    r << 0, -1, 0, 1, 0, 0, 0, 0, 1;
    Bmi160ModelParams mounted;
    mounted.sensor_to_body = r;
    // A driver told the truth reads the body frame back.
    {
        Bmi160Config c = noStuckCheck();
        c.sensor_to_body = r;
        Rig rig(c, mounted);
        rig.truth.truth.gyro = control::Vec3(0.5, 0.0, 0.0);       // roll rate
        rig.truth.truth.accel = control::Vec3(0.0, 2.0, 9.80665);  // push left
        CHECK(rig.startUp() > 0);
        ImuSample s;
        CHECK(rig.ticks(3, &s) == 3);
        // 0.5 rad/s: 28.648 deg/s * 16.4 = 469.83 -> 470 LSB -> 0.500674 rad/s.
        DOUBLES_EQUAL(0.500674, s.gyro.x(), 1e-6);
        DOUBLES_EQUAL(0.0, s.gyro.y(), 1e-12);
        // 2.0 / 4.7884e-3 = 417.68 -> 418 LSB -> 2.001553.
        DOUBLES_EQUAL(2.001553, s.accel.y(), 1e-6);
        DOUBLES_EQUAL(0.0, s.accel.x(), 1e-12);
    }
    // A driver told "identity" reads sensor axes: R^T (0.5, 0, 0) = (0, -0.5, 0),
    // R^T (0, 2, g) = (2, 0, g).
    {
        Rig rig(noStuckCheck(), mounted);
        rig.truth.truth.gyro = control::Vec3(0.5, 0.0, 0.0);
        rig.truth.truth.accel = control::Vec3(0.0, 2.0, 9.80665);
        CHECK(rig.startUp() > 0);
        ImuSample s;
        CHECK(rig.ticks(3, &s) == 3);
        DOUBLES_EQUAL(-0.500674, s.gyro.y(), 1e-6);
        DOUBLES_EQUAL(2.001553, s.accel.x(), 1e-6);
    }
}

TEST(Bmi160Data, SixteenHundredHertzReadAtOneKilohertz) {
    Rig rig(noStuckCheck());
    rig.truth.truth.gyro = control::Vec3(0.1, 0.2, -0.3);
    rig.truth.truth.accel = control::Vec3(0.0, 0.0, 9.80665);
    CHECK(rig.startUp() > 0);
    rig.ticks(1);  // the first tick after the final flush
    const auto before = rig.imu.counters();
    const long transfers_before = rig.spi.count;
    ImuSample s;
    // 1 s of 1 kHz ticks: 1600 frames (+-1 for the phase), every tick has 1 or
    // 2 (the frame period 0.625 ms is shorter than a tick).
    LONGS_EQUAL(1000, rig.ticks(1000, &s));
    const auto after = rig.imu.counters();
    const auto frames = static_cast<long>(after.frames - before.frames);
    CHECK(frames >= 1599 && frames <= 1601);
    LONGS_EQUAL(1000, static_cast<long>(after.samples - before.samples));
    // Two transfers a tick (FIFO_LENGTH, FIFO_DATA) plus a health check
    // every 100 ms: 2000 + 10.
    LONGS_EQUAL(2010, rig.spi.count - transfers_before);
    // Noise off: the mean of identical frames is the quantised truth. 0.1 rad/s
    // -> 93.97 -> 94 LSB -> 0.100135; 0.2 -> 187.93 -> 188 -> 0.200270;
    // -0.3 -> -281.90 -> -282 -> -0.300405.
    DOUBLES_EQUAL(0.100135, s.gyro.x(), 1e-6);
    DOUBLES_EQUAL(0.200270, s.gyro.y(), 1e-6);
    DOUBLES_EQUAL(-0.300405, s.gyro.z(), 1e-6);
    DOUBLES_EQUAL(9.80665, s.accel.z(), 1e-9);
    LONGS_EQUAL(rig.clock.now(), s.time);  // stamped with the clock
}

TEST(Bmi160Data, TheMeanOfNoisyFramesIsTheTruth) {
    Bmi160ModelParams p = noisy();
    Rig rig(Bmi160Config{}, p);
    rig.truth.truth.gyro = control::Vec3(0.1, 0.2, -0.3);
    rig.truth.truth.accel = control::Vec3(0.0, 0.0, 9.80665);
    CHECK(rig.startUp() > 0);
    control::Vec3 gyro_sum = control::Vec3::Zero(), accel_sum = control::Vec3::Zero();
    int n = 0;
    for (int k = 0; k < 2000; ++k) {
        rig.clock.advance(kMs);
        ImuSample s;
        if (rig.imu.read(s)) {
            gyro_sum += s.gyro;
            accel_sum += s.accel;
            ++n;
        }
    }
    CHECK(n >= 1999);
    CHECK(rig.imu.fault() == ImuFault::kNone);
    // 3200 frames: the mean's sigma is 4e-3/sqrt(3200) = 7e-5 rad/s; allow the
    // 0.1 % scale difference (3e-4 at 0.3 rad/s) plus 5 sigma.
    const control::Vec3 g = gyro_sum / n;
    for (int a = 0; a < 3; ++a)
        DOUBLES_EQUAL(rig.truth.truth.gyro[a], g[a],
                      1.1e-3 * std::abs(rig.truth.truth.gyro[a]) + 4e-4);
    DOUBLES_EQUAL(9.80665, accel_sum.z() / n, 8e-3);
}

TEST(Bmi160Data, ALateTickLosesNothingAndAVeryLateOneFlushes) {
    Rig rig(noStuckCheck());
    CHECK(rig.startUp() > 0);
    rig.ticks(10);
    auto c0 = rig.imu.counters();
    // 5 ms late: 5 / 0.625 = 8 frames wait in the FIFO; one read takes them all.
    rig.clock.advance(5 * kMs);
    ImuSample s;
    CHECK(rig.imu.read(s));
    auto c1 = rig.imu.counters();
    CHECK(c1.frames - c0.frames >= 7 && c1.frames - c0.frames <= 9);
    // 8 ms late: 12.8 frames > 10 per read (kMaxTransfer 128 = 1 + 10 * 12 + 7):
    // flushed, counted, no sample this tick, samples again the next.
    rig.clock.advance(8 * kMs);
    CHECK_FALSE(rig.imu.read(s));
    auto c2 = rig.imu.counters();
    LONGS_EQUAL(c1.fifo_flushes + 1, c2.fifo_flushes);
    LONGS_EQUAL(c1.frames, c2.frames);
    CHECK(rig.ticks(3) == 3);
    CHECK(rig.imu.fault() == ImuFault::kNone);
    LONGS_EQUAL(10, Bmi160::kMaxFramesPerRead);
}

TEST(Bmi160Data, ModelFifoOverflowDropsTheOldest) {
    Rig rig(noStuckCheck());
    CHECK(rig.startUp() > 0);
    // 100 ms unread: 160 frames into a 1024-byte FIFO holding 85 (1020 bytes).
    rig.clock.advance(100 * kMs);
    ImuSample s;
    CHECK_FALSE(rig.imu.read(s));  // too many pending: flushed
    CHECK(rig.model.counters().fifo_overflows >= 70);
    CHECK(rig.ticks(2) == 2);
}
