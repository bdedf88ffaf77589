// The prompt's goto (firmware/gcs/goto_planner.hpp): a min-jerk move from
// rest, starting now, whose peak speed 1.875 d / T stays under 0.5 m/s.
#include <cmath>

#include "firmware/gcs/goto_planner.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

TEST_GROUP(GotoPlanner){};

TEST(GotoPlanner, MoveStartsNowAndPeaksAtTheSpeedLimit) {
    GotoPlanner p(control::Vec3(0, 0, 0), 0.0);
    p.holdAt(control::Vec3(1.0, 2.0, 0.0), 0.0);  // where the team stands
    // 2 m up: T = 1.875 * 2 / 0.5 = 7.5 s, from t = 10 s to 17.5 s.
    CHECK(p.request(10.0, control::Vec3(1.0, 2.0, 2.0), 0.0));
    DOUBLES_EQUAL(17.5, p.moveEnd(), 1e-12);
    const control::Trajectory& t = p.trajectory();
    DOUBLES_EQUAL(0.0, t.sample(9.99).position.z(), 0.0);  // held until now
    DOUBLES_EQUAL(1.0, t.sample(9.99).position.x(), 0.0);
    DOUBLES_EQUAL(0.0, t.sample(10.0).velocity.z(), 1e-12);
    // Mid-move: half way, at the peak speed 0.5 m/s.
    DOUBLES_EQUAL(1.0, t.sample(13.75).position.z(), 1e-12);
    DOUBLES_EQUAL(0.5, t.sample(13.75).velocity.z(), 1e-12);
    DOUBLES_EQUAL(2.0, t.sample(17.5).position.z(), 1e-12);
    DOUBLES_EQUAL(2.0, t.sample(100.0).position.z(), 1e-12);
}

TEST(GotoPlanner, ShortMovesTakeOneSecondAndYawIsLimitedToo) {
    DOUBLES_EQUAL(1.0, GotoPlanner::moveDuration({0, 0, 0}, 0, {0.1, 0, 0}, 0), 1e-12);
    // 2 rad of yaw: 1.875 * 2 / 0.5 = 7.5 s.
    DOUBLES_EQUAL(7.5, GotoPlanner::moveDuration({0, 0, 1}, 0, {0, 0, 1}, 2.0), 1e-12);
}

TEST(GotoPlanner, AGotoDuringAMoveIsRefused) {
    GotoPlanner p(control::Vec3(0, 0, 0), 0.0);
    CHECK(p.request(0.0, control::Vec3(0, 0, 1.0), 0.0));  // 3.75 s
    DOUBLES_EQUAL(3.75, p.moveEnd(), 1e-12);
    CHECK_FALSE(p.request(2.0, control::Vec3(1, 0, 1.0), 0.0));
    DOUBLES_EQUAL(0.5, p.trajectory().sample(1.875).position.z(), 1e-12);  // unchanged
    CHECK(p.request(4.0, control::Vec3(0, 0, 0.5), 0.0));
    DOUBLES_EQUAL(1.0, p.trajectory().sample(4.0).position.z(), 1e-12);
}
