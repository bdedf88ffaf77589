// Every BMI160 fault of issue 12, injected into the register model: the right
// ImuFault, no sample while faulted, and a re-initialisation (through
// service(), at a bounded rate) that recovers once the fault is cleared.
#include <cstdint>

#include "bmi160_rig.hpp"
#include "drivers/bmi160.hpp"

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

Bmi160ModelParams noisy() {
    return noisyModel(7);
}

// Ticks of 1 ms (service then read) until the fault shows; the time it took,
// or -1. Checks no sample comes once the driver is faulted.
Nanoseconds ticksUntilFault(Rig& rig, ImuFault fault, int limit_ms) {
    const Nanoseconds start = rig.clock.now();
    for (int k = 0; k < limit_ms; ++k) {
        rig.clock.advance(kMs);
        rig.imu.service(rig.clock.now());
        ImuSample s;
        const bool got = rig.imu.read(s);
        if (rig.imu.fault() != ImuFault::kNone) CHECK_FALSE(got);
        if (rig.imu.fault() == fault) return rig.clock.now() - start;
    }
    return -1;
}

// Ticks until the driver runs again and gives samples; the time, or -1.
Nanoseconds ticksUntilRecovered(Rig& rig, int limit_ms) {
    const Nanoseconds start = rig.clock.now();
    for (int k = 0; k < limit_ms; ++k) {
        rig.clock.advance(kMs);
        rig.imu.service(rig.clock.now());
        ImuSample s;
        if (rig.imu.read(s) && rig.imu.fault() == ImuFault::kNone) return rig.clock.now() - start;
    }
    return -1;
}

void runningRig(Rig& rig) {
    CHECK(rig.startUp() > 0);
    CHECK(rig.ticks(20) == 20);
    CHECK(rig.imu.fault() == ImuFault::kNone);
}

}  // namespace

TEST_GROUP(Bmi160Faults){};

TEST(Bmi160Faults, AbsentAtStartIsNotFoundAndRetriesAtABoundedRate) {
    for (auto presence :
         {Bmi160Model::Presence::kAbsentMisoHigh, Bmi160Model::Presence::kAbsentMisoLow}) {
        Rig rig(Bmi160Config{}, noisy());
        rig.model.setPresence(presence);
        // 3 s: the first attempt starts at 10 ms, then one every retry_period
        // (500 ms) at most: 10, 510, ..., 2510 ms = 6 attempts.
        CHECK(ticksUntilFault(rig, ImuFault::kNotFound, 3000) > 0);
        rig.ticks(3000 - static_cast<int>(rig.clock.now() / kMs));
        CHECK(rig.imu.fault() == ImuFault::kNotFound);
        CHECK(rig.imu.counters().init_attempts <= 6);
        CHECK(rig.imu.counters().init_attempts >= 5);
        LONGS_EQUAL(0, static_cast<long>(rig.imu.counters().samples));
        rig.model.setPresence(Bmi160Model::Presence::kPresent);
        // Next attempt within 500 ms, then ~190 ms of start-up.
        const Nanoseconds t = ticksUntilRecovered(rig, 1000);
        CHECK(t > 0 && t < 750 * kMs);
    }
}

TEST(Bmi160Faults, WrongChipIdIsNotFound) {
    Rig rig(Bmi160Config{}, noisy());
    rig.model.setChipId(0xD3);  // a BMI120
    CHECK(ticksUntilFault(rig, ImuFault::kNotFound, 500) > 0);
    rig.model.setChipId(0xD1);
    CHECK(ticksUntilRecovered(rig, 1000) > 0);
}

TEST(Bmi160Faults, FailedTransfersAreBusErrorsAtStartAndWhileRunning) {
    Rig rig(Bmi160Config{}, noisy());
    rig.model.setTransferFailure(true);
    CHECK(ticksUntilFault(rig, ImuFault::kBusError, 100) > 0);
    rig.model.setTransferFailure(false);
    CHECK(ticksUntilRecovered(rig, 1000) > 0);
    const auto errors = rig.imu.counters().bus_errors;
    CHECK(errors >= 1);
    // While running: every read's transfer fails; the third read in a row
    // is a bus error (Bmi160::kReadFailuresToFault).
    rig.model.setTransferFailure(true);
    CHECK(ticksUntilFault(rig, ImuFault::kBusError, Bmi160::kReadFailuresToFault + 1) > 0);
    CHECK(rig.imu.phase() != Bmi160::Phase::kRunning);
    rig.model.setTransferFailure(false);
    CHECK(ticksUntilRecovered(rig, 1000) > 0);
}

TEST(Bmi160Faults, OneFailedTransferCostsASampleNotTheImu) {
    Rig rig(Bmi160Config{}, noisy());
    runningRig(rig);
    for (int failing = 1; failing < Bmi160::kReadFailuresToFault; ++failing) {
        rig.model.setTransferFailure(true);
        ImuSample s;
        for (int k = 0; k < failing; ++k) {
            rig.clock.advance(kMs);
            rig.imu.service(rig.clock.now());
            CHECK_FALSE(rig.imu.read(s));  // no sample from a failed read
        }
        CHECK(rig.imu.fault() == ImuFault::kNone);
        rig.model.setTransferFailure(false);
        rig.clock.advance(kMs);
        rig.imu.service(rig.clock.now());
        CHECK(rig.imu.read(s));  // the next read has the frames the failed one left
        CHECK(rig.imu.phase() == Bmi160::Phase::kRunning);
    }
}

TEST(Bmi160Faults, StuckDataAfterOneHundredIdenticalFrames) {
    Rig rig(Bmi160Config{}, noisy());
    runningRig(rig);
    rig.model.setStuck(true);
    // The last good frame and 99 frozen copies of it: 100 identical frames,
    // the 99th copy 99 * 0.625 = 61.9 ms after the injection.
    const Nanoseconds t = ticksUntilFault(rig, ImuFault::kStuck, 200);
    CHECK(t >= 60 * kMs && t <= 64 * kMs);
    rig.model.setStuck(false);
    CHECK(ticksUntilRecovered(rig, 1500) > 0);
}

TEST(Bmi160Faults, SaturatedAfterEightRailedFrames) {
    Rig rig(Bmi160Config{}, noisy());
    runningRig(rig);
    rig.model.setSaturated(true);
    // 8 frames at +32767: 8 * 0.625 = 5 ms.
    const Nanoseconds t = ticksUntilFault(rig, ImuFault::kSaturated, 50);
    CHECK(t >= 5 * kMs && t <= 6 * kMs);
    rig.model.setSaturated(false);
    CHECK(ticksUntilRecovered(rig, 1000) > 0);
}

TEST(Bmi160Faults, OneRailedFrameIsNoFault) {
    Rig rig(Bmi160Config{}, noisy());
    runningRig(rig);
    rig.model.setSaturated(true);
    rig.clock.advance(700'000);  // one frame (0.625 ms) at the rail
    ImuSample s;
    rig.imu.read(s);
    rig.model.setSaturated(false);
    CHECK(rig.ticks(20) == 20);
    CHECK(rig.imu.fault() == ImuFault::kNone);
}

TEST(Bmi160Faults, ErrorRegisterAtStartAndWhileRunning) {
    {
        Rig rig(Bmi160Config{}, noisy());
        rig.model.setErrorRegister(0x01);  // fatal_err
        CHECK(ticksUntilFault(rig, ImuFault::kErrorRegister, 500) > 0);
        CHECK(rig.imu.counters().inits_completed == 0);
        rig.model.setErrorRegister(0x00);
        CHECK(ticksUntilRecovered(rig, 1000) > 0);
    }
    {
        Rig rig(Bmi160Config{}, noisy());
        runningRig(rig);
        rig.model.setErrorRegister(0x02);  // err_code 1
        // Checked every 100 ms.
        const Nanoseconds t = ticksUntilFault(rig, ImuFault::kErrorRegister, 200);
        CHECK(t > 0 && t <= 101 * kMs);
        rig.model.setErrorRegister(0x00);
        CHECK(ticksUntilRecovered(rig, 1000) > 0);
    }
    {
        // i2c_fail_err and mag_drdy_err concern an aux magnetometer: no fault.
        Rig rig(Bmi160Config{}, noisy());
        runningRig(rig);
        rig.model.setErrorRegister(0xA0);
        CHECK(rig.ticks(300) == 300);
        CHECK(rig.imu.fault() == ImuFault::kNone);
    }
}

TEST(Bmi160Faults, ChipVanishingWhileRunningIsNotFound) {
    Rig rig(Bmi160Config{}, noisy());
    runningRig(rig);
    rig.model.setPresence(Bmi160Model::Presence::kAbsentMisoLow);
    // MISO low: FIFO_LENGTH 0 (no samples), CHIP_ID 0x00 at the next health
    // check, within 100 ms.
    const Nanoseconds t = ticksUntilFault(rig, ImuFault::kNotFound, 200);
    CHECK(t > 0 && t <= 101 * kMs);
    rig.model.setPresence(Bmi160Model::Presence::kPresent);
    CHECK(ticksUntilRecovered(rig, 1000) > 0);
}

TEST(Bmi160Faults, BitErrorsOnTheBusNeverLetItStart) {
    Rig rig(Bmi160Config{}, noisy());
    // Bit errors on MISO (the model corrupts rx only). Eight reads of an
    // attempt carry a byte that matters (CHIP_ID, five read-backs, PMU_STATUS,
    // ERR_REG): at 10 % per bit one survives with 0.9^8 = 43 %, all eight with
    // 0.43^8 = 1e-3. A corrupted read-back is a bus error, a corrupted chip id
    // "not found": either fault, never kNone.
    rig.model.setBitErrorProbability(0.1);
    rig.ticks(3000);
    CHECK(rig.imu.fault() == ImuFault::kBusError || rig.imu.fault() == ImuFault::kNotFound);
    LONGS_EQUAL(0, static_cast<long>(rig.imu.counters().samples));
    CHECK(rig.model.counters().bit_flips > 0);
    rig.model.setBitErrorProbability(0.0);
    CHECK(ticksUntilRecovered(rig, 1000) > 0);
}

TEST(Bmi160Faults, RetriesAreAtLeastARetryPeriodApart) {
    Bmi160Config c;
    c.retry_period = 300 * kMs;
    Rig rig(c, noisy());
    runningRig(rig);
    const auto attempts0 = rig.imu.counters().init_attempts;
    // A fault that re-init does not clear: 2 s gives at most 2000 / 300 + 1 = 7 attempts.
    rig.model.setStuck(true);
    rig.ticks(2000);
    const auto attempts = rig.imu.counters().init_attempts - attempts0;
    CHECK(attempts >= 5 && attempts <= 7);
}
