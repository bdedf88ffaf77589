// Time conversions and the rate groups: exact where the numbers are exact in
// binary, rounded to nearest otherwise, and the 100 Hz slots of Section 4's
// two rate groups.
#include <cstdint>

#include "base/rates.hpp"
#include "base/time.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::base;

TEST_GROUP(Time){};

TEST(Time, SecondsAndNanoseconds) {
    DOUBLES_EQUAL(1.5, toSeconds(1'500'000'000), 1e-15);
    DOUBLES_EQUAL(-0.25, toSeconds(-250'000'000), 1e-15);
    DOUBLES_EQUAL(2.0, secondsSince(1'000'000'000, 3'000'000'000), 1e-15);
    DOUBLES_EQUAL(1.5, toMilliseconds(1'500'000), 1e-15);
    DOUBLES_EQUAL(2.5, toMicroseconds(2'500), 1e-15);
    // A board-file duration to the clock: rounded to the nearest nanosecond.
    CHECK(toNanoseconds(0.02) == 20'000'000);
    CHECK(toNanoseconds(1e-9 * 0.4) == 0);
    CHECK(toNanoseconds(1e-9 * 0.6) == 1);
    CHECK(toNanoseconds(-0.5) == -500'000'000);
    // 2^53 ns (104 days) still converts to within a nanosecond.
    const Nanoseconds big = Nanoseconds{1} << 53;
    CHECK(toNanoseconds(toSeconds(big)) - big <= 1);
}

TEST(Time, RateGroups) {
    // Section 4: 1 kHz attitude and allocation, 100 Hz position.
    DOUBLES_EQUAL(1e-3, toSeconds(kTickPeriod), 1e-18);
    DOUBLES_EQUAL(kFastRateHz / kSlowRateHz, kTicksPerSlowTick, 0.0);
    int slot0 = 0, slot5 = 0;
    for (std::uint64_t tick = 0; tick < 1000; ++tick) {
        slot0 += inSlowSlot(tick, 0) ? 1 : 0;
        slot5 += inSlowSlot(tick, 5) ? 1 : 0;
        CHECK(!(inSlowSlot(tick, 0) && inSlowSlot(tick, 5)));
    }
    LONGS_EQUAL(100, slot0);  // 100 Hz over one second
    LONGS_EQUAL(100, slot5);
    CHECK(inSlowSlot(0, 0));
    CHECK(inSlowSlot(15, 5));
}
