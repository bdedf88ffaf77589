// The follower's command-loss and kill machine (follower_machine.hpp), every
// path: follow, ride through jitter, ramp down linearly over command_hold,
// stop, resume, kill latch, local stop, and the boot latch: a (re)started
// follower's motors stay off until it has heard the team disarmed.
#include "firmware/follower_machine.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

constexpr hal::Nanoseconds kMs = 1'000'000;
const FollowerMachineParams kParams{20 * kMs, 0.5};  // 20 ms timeout, 0.5 s ramp

link::FollowerCommand flying(double f) {
    link::FollowerCommand c;
    c.u = {f, 0.1, -0.2, 0.03};
    c.leader_mode = link::Mode::kFlying;
    c.motors_enabled = true;
    return c;
}

link::FollowerCommand disarmed() {
    link::FollowerCommand c;
    c.leader_mode = link::Mode::kDisarmed;
    c.motors_enabled = false;
    return c;
}

// A follower booted on the ground: it heard the leader disarmed first.
FollowerMachine bootedOnTheGround() {
    FollowerMachine m;
    const link::FollowerCommand c = disarmed();
    m.step(kParams, -kMs, &c, 0, false);
    return m;
}

}  // namespace

TEST_GROUP(FollowerMachine){};

TEST(FollowerMachine, IdleWithoutCommandsAndFollowsAFreshOne) {
    FollowerMachine m = bootedOnTheGround();
    CHECK(m.output().state == FollowerState::kIdle);
    const FollowerMachineOutput& a = m.step(kParams, 0, nullptr, link::kNoCommandYet, false);
    CHECK(a.state == FollowerState::kIdle);
    CHECK_FALSE(a.motors_enabled);
    const link::FollowerCommand c = flying(12.0);
    const FollowerMachineOutput& b = m.step(kParams, kMs, &c, 0, false);
    CHECK(b.state == FollowerState::kFollowing);
    CHECK(b.motors_enabled);
    DOUBLES_EQUAL(12.0, b.u(0), 0.0);
    DOUBLES_EQUAL(-0.2, b.u(2), 0.0);
    // Up to the timeout the last command still holds (link jitter).
    CHECK(m.step(kParams, 20 * kMs, &c, 20 * kMs, false).state == FollowerState::kFollowing);
}

TEST(FollowerMachine, CommandLossRampsThrustLinearlyToZeroWithoutTorqueThenStops) {
    FollowerMachine m = bootedOnTheGround();
    const link::FollowerCommand c = flying(12.0);
    m.step(kParams, 0, &c, 0, false);
    const hal::Nanoseconds lost = 21 * kMs;
    const FollowerMachineOutput& a = m.step(kParams, lost, &c, 21 * kMs, false);
    CHECK(a.state == FollowerState::kCommandLoss);
    DOUBLES_EQUAL(12.0, a.u(0), 1e-12);  // the ramp starts at the last f_i
    DOUBLES_EQUAL(0.0, a.u(1), 0.0);
    DOUBLES_EQUAL(0.0, a.u(3), 0.0);
    // Halfway through command_hold: half the thrust.
    DOUBLES_EQUAL(6.0, m.step(kParams, lost + 250 * kMs, &c, 271 * kMs, false).u(0), 1e-9);
    const FollowerMachineOutput& end = m.step(kParams, lost + 500 * kMs, &c, 521 * kMs, false);
    CHECK(end.state == FollowerState::kStopped);
    CHECK_FALSE(end.motors_enabled);
    DOUBLES_EQUAL(0.0, end.u(0), 0.0);
}

TEST(FollowerMachine, CommandsThatComeBackAreFollowedAtOnce) {
    FollowerMachine m = bootedOnTheGround();
    const link::FollowerCommand c = flying(10.0);
    m.step(kParams, 0, &c, 0, false);
    m.step(kParams, 30 * kMs, &c, 30 * kMs, false);
    const link::FollowerCommand again = flying(9.0);
    const FollowerMachineOutput& o = m.step(kParams, 40 * kMs, &again, 0, false);
    CHECK(o.state == FollowerState::kFollowing);
    DOUBLES_EQUAL(9.0, o.u(0), 0.0);
}

TEST(FollowerMachine, KillLatchesUntilTheLeaderIsDisarmedWithMotorsOff) {
    FollowerMachine m = bootedOnTheGround();
    link::FollowerCommand c = flying(10.0);
    m.step(kParams, 0, &c, 0, false);
    c.kill = true;
    CHECK(m.step(kParams, kMs, &c, 0, false).state == FollowerState::kKilled);
    c.kill = false;  // the leader flies again, but it never disarmed
    const FollowerMachineOutput& still = m.step(kParams, 2 * kMs, &c, 0, false);
    CHECK(still.state == FollowerState::kKilled);
    CHECK_FALSE(still.motors_enabled);
    c.motors_enabled = false;
    c.leader_mode = link::Mode::kDisarmed;
    CHECK(m.step(kParams, 3 * kMs, &c, 0, false).state == FollowerState::kIdle);
}

TEST(FollowerMachine, AStaleKillDoesNotKill) {
    FollowerMachine m = bootedOnTheGround();
    link::FollowerCommand c = flying(10.0);
    c.kill = true;
    CHECK(m.step(kParams, 0, &c, 25 * kMs, false).state == FollowerState::kIdle);
}

TEST(FollowerMachine, LocalStopOverridesTheLeader) {
    FollowerMachine m = bootedOnTheGround();
    const link::FollowerCommand c = flying(10.0);
    const FollowerMachineOutput& o = m.step(kParams, 0, &c, 0, true);
    CHECK(o.state == FollowerState::kStopped);
    CHECK_FALSE(o.motors_enabled);
    DOUBLES_EQUAL(0.0, o.u(0), 0.0);
}

TEST(FollowerMachine, TheTunablesInForceAreTheOnesOfEachStep) {
    // A longer timeout given at a tick boundary keeps following what the
    // shorter one would have dropped.
    FollowerMachine m = bootedOnTheGround();
    const link::FollowerCommand c = flying(10.0);
    m.step(kParams, 0, &c, 0, false);
    const FollowerMachineParams longer{50 * kMs, 0.5};
    CHECK(m.step(longer, 30 * kMs, &c, 30 * kMs, false).state == FollowerState::kFollowing);
    CHECK(m.step(kParams, 31 * kMs, &c, 31 * kMs, false).state == FollowerState::kCommandLoss);
}

TEST(FollowerMachine, AfterBootTheMotorsStayOffUntilTheLeaderIsHeardDisarmedWithMotorsOff) {
    FollowerMachine m;  // a process (re)started, maybe while its team flies
    const FollowerMachineOutput& none = m.step(kParams, 0, nullptr, link::kNoCommandYet, false);
    CHECK(none.state == FollowerState::kAwaitingDisarm);
    CHECK_FALSE(none.motors_enabled);
    STRCMP_EQUAL("awaiting_disarm", followerStateName(none.state));

    // The leader flies (the failsafe descent, say) and asks for thrust: ignored.
    link::FollowerCommand c = flying(26.0);
    c.leader_mode = link::Mode::kFailsafe;
    for (int k = 1; k <= 50; ++k) {
        const FollowerMachineOutput& o = m.step(kParams, k * kMs, &c, 0, false);
        CHECK(o.state == FollowerState::kAwaitingDisarm);
        CHECK_FALSE(o.motors_enabled);
        DOUBLES_EQUAL(0.0, o.u.norm(), 0.0);
    }
    // Motors off is not enough while the leader is not disarmed (landing, a
    // kill's motors-off in flight), nor disarmed with motors still enabled.
    c.motors_enabled = false;
    CHECK(m.step(kParams, 60 * kMs, &c, 0, false).state == FollowerState::kAwaitingDisarm);
    c = disarmed();
    c.motors_enabled = true;
    CHECK(m.step(kParams, 61 * kMs, &c, 0, false).state == FollowerState::kAwaitingDisarm);
    // A disarmed command older than command_timeout is not the team now.
    c = disarmed();
    CHECK(m.step(kParams, 62 * kMs, &c, 21 * kMs, false).state == FollowerState::kAwaitingDisarm);
    // Heard disarmed with its motors off: from now on it follows.
    CHECK(m.step(kParams, 63 * kMs, &c, 0, false).state == FollowerState::kIdle);
    const link::FollowerCommand go = flying(12.0);
    const FollowerMachineOutput& f = m.step(kParams, 64 * kMs, &go, 0, false);
    CHECK(f.state == FollowerState::kFollowing);
    CHECK(f.motors_enabled);
    DOUBLES_EQUAL(12.0, f.u(0), 0.0);
}

TEST(FollowerMachine, AKillBeforeTheTeamWasHeardDisarmedKillsAndKeepsTheLatch) {
    FollowerMachine m;
    link::FollowerCommand c = flying(10.0);
    c.kill = true;
    CHECK(m.step(kParams, 0, &c, 0, false).state == FollowerState::kKilled);
    c.kill = false;
    CHECK_FALSE(m.step(kParams, kMs, &c, 0, false).motors_enabled);
    c = disarmed();
    CHECK(m.step(kParams, 2 * kMs, &c, 0, false).state == FollowerState::kIdle);
}
