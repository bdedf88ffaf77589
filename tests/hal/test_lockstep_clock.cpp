// The lockstep clock of software-in-the-loop.
#include "hal/host/lockstep_clock.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::hal;

TEST_GROUP(LockstepClock){};

TEST(LockstepClock, AdvancesOnlyWhenTold) {
    host::LockstepClock clock(5);
    const Clock& as_interface = clock;
    CHECK_EQUAL(5, as_interface.now());
    CHECK(clock.advance(1'000'000));  // one 1 kHz tick
    CHECK_EQUAL(1'000'005, as_interface.now());
    CHECK(clock.advance(0));
    CHECK_EQUAL(1'000'005, as_interface.now());
}

TEST(LockstepClock, RefusesToGoBack) {
    host::LockstepClock clock(100);
    CHECK_FALSE(clock.advance(-1));
    CHECK_EQUAL(100, clock.now());
}

TEST(LockstepClock, HoursOfOneKilohertzTicksStayExact) {
    // 10 h of 1 ms ticks = 3.6e13 ns, far inside int64; integer time never drifts.
    host::LockstepClock clock;
    for (int k = 0; k < 36'000'000; ++k) clock.advance(1'000'000);
    CHECK_EQUAL(36'000'000'000'000LL, clock.now());
    DOUBLES_EQUAL(36000.0, toSeconds(clock.now()), 1e-9);
}
