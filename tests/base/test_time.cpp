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

// Issue 15, hostile numbers: a duration that does not fit in int64
// nanoseconds (from 2^63 ns, about 9.22e9 s) is refused by the checked
// conversion and saturates in toNanoseconds; before, 9.3e9 s gave LLONG_MIN.
TEST(Time, ConversionToNanosecondsNeverWraps) {
    Nanoseconds out = 42;
    CHECK_FALSE(checkedNanoseconds(9.3e9, out));
    CHECK_FALSE(checkedNanoseconds(-9.3e9, out));
    CHECK_FALSE(checkedNanoseconds(std::nan(""), out));
    CHECK_FALSE(checkedNanoseconds(HUGE_VAL, out));
    CHECK_FALSE(checkedNanoseconds(1e300, out));
    CHECK_EQUAL(42, out);  // untouched when refused
    CHECK_EQUAL(kMaxNanoseconds, toNanoseconds(9.3e9));
    CHECK_EQUAL(kMaxNanoseconds, toNanoseconds(1e10));
    CHECK_EQUAL(kMinNanoseconds, toNanoseconds(-9.3e9));
    CHECK_EQUAL(0, toNanoseconds(std::nan("")));
    // 2^63 ns itself does not fit; the largest double below it does, exactly.
    CHECK_FALSE(checkedRoundNanoseconds(9223372036854775808.0, out));
    CHECK(checkedRoundNanoseconds(std::nextafter(9223372036854775808.0, 0.0), out));
    CHECK_EQUAL(9223372036854774784LL, out);  // 2^63 - 1024, the double's spacing there
    // The configuration caps convert exactly (1 s timeouts, 600 s shutdown
    // landing, 10 s simulated latency, a 24 h scenario).
    CHECK(checkedNanoseconds(1.0, out));
    CHECK_EQUAL(1'000'000'000, out);
    CHECK_EQUAL(600'000'000'000, toNanoseconds(600.0));
    CHECK_EQUAL(10'000'000'000, toNanoseconds(10.0));
    CHECK_EQUAL(86'400'000'000'000, toNanoseconds(86400.0));
    CHECK_EQUAL(1'000'000, toNanoseconds(0.001));
}

TEST(Time, SaturatingAddition) {
    CHECK_EQUAL(kMaxNanoseconds, addSaturating(kMaxNanoseconds - 5, 10));
    CHECK_EQUAL(kMaxNanoseconds, addSaturating(1, kMaxNanoseconds));
    CHECK_EQUAL(kMinNanoseconds, addSaturating(kMinNanoseconds + 5, -10));
    CHECK_EQUAL(kMaxNanoseconds - 5, addSaturating(kMaxNanoseconds - 15, 10));
    CHECK_EQUAL(3'000'000'001, addSaturating(1, 3'000'000'000));
    CHECK_EQUAL(kMaxNanoseconds, roundNanosecondsSaturating(1e19));
    CHECK_EQUAL(kMinNanoseconds, roundNanosecondsSaturating(-1e19));
    CHECK_EQUAL(-3, roundNanosecondsSaturating(-2.5));  // halves away from zero, as llround
}
