// The board runtime's shutdown sequence (firmware/shutdown.hpp) flown in
// lockstep: the same per-tick body the real-time thread runs, so a SIGTERM's
// consequences are checked against the world's truth, not only in the live
// multi-process tests.
#include <algorithm>
#include <vector>

#include "sim_run.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

struct Team {
    BoardConfig board = loadBoardConfig(test::source("board/qdrone-pair.toml"));
    sil::Scenario scenario =
        sil::loadScenario(test::source("board/scenarios/hover.toml"), test::idsOf(board));
    sil::LockstepSim sim{board, scenario, 1};
    int leader = board.leader_index;
    int follower = 1 - board.leader_index;

    void flyUntil(double t) {
        while (sim.time() < t - 1e-9 && !sim.world().crashed()) sim.step();
    }
    bool has(int vehicle, ShutdownEvent e) const {
        const std::vector<ShutdownEvent>& v = sim.shutdownEvents(vehicle);
        return std::find(v.begin(), v.end(), e) != v.end();
    }
};

}  // namespace

TEST_GROUP(ShutdownLockstep){};

TEST(ShutdownLockstep, ASigtermInFlightLandsTheTeamThenTheLeaderExits) {
    Team t;
    t.flyUntil(10.0);
    CHECK(t.sim.leader().status().mode == Mode::kFlying);
    t.sim.requestStop(t.leader);
    double exit_time = -1.0, height_at_exit = -1.0;
    while (t.sim.time() < 22.0 && !t.sim.world().crashed()) {
        t.sim.step();
        if (t.sim.exited(t.leader)) {
            exit_time = t.sim.time();
            height_at_exit = t.sim.world().position().z();
            break;
        }
    }
    CHECK_FALSE(t.sim.world().crashed());
    CHECK(t.has(t.leader, ShutdownEvent::kStopRequested));
    CHECK(t.has(t.leader, ShutdownEvent::kLanding));
    CHECK(t.has(t.leader, ShutdownEvent::kSafe));
    CHECK_FALSE(t.has(t.leader, ShutdownEvent::kTimeout));
    // 0.6 m at land_speed 0.3 m/s is 2 s, then landed after 1 s on the
    // ground, then 50 ms of grace: no sooner than 13 s, and well before the
    // 10 s shutdown_landing timeout would have cut the motors (20 s).
    CHECK(exit_time >= 13.0);
    CHECK(exit_time < 20.0);
    CHECK(height_at_exit < 0.1);
    // The follower heard "disarmed, motors off" before the leader went silent.
    CHECK_FALSE(t.sim.vehicle(t.follower).follower()->status().motors_enabled);
}

TEST(ShutdownLockstep, ASecondRequestStopsEveryMotorAtOnce) {
    Team t;
    t.flyUntil(10.0);
    t.sim.requestStop(t.leader);
    t.flyUntil(10.1);
    t.sim.requestStop(t.leader);
    // kill runs at the next 100 Hz slot; the follower gets it with the next
    // command, one link latency later.
    t.flyUntil(10.15);
    CHECK(t.has(t.leader, ShutdownEvent::kKill));
    CHECK(t.sim.leader().status().mode == Mode::kDisarmed);
    CHECK(t.sim.vehicle(t.follower).follower()->status().state == FollowerState::kKilled);
}

TEST(ShutdownLockstep, AFollowerAskedToStopInFlightFollowsOnUntilTheTeamLands) {
    Team t;
    t.flyUntil(10.0);
    t.sim.requestStop(t.follower);
    // shutdown_landing (10 s) passes at 20 s with the leader still flying the
    // team: stopping this vehicle's motors in the air would bring all down.
    t.flyUntil(21.0);
    CHECK(t.has(t.follower, ShutdownEvent::kStillFollowing));
    CHECK_FALSE(t.sim.exited(t.follower));
    CHECK(t.sim.vehicle(t.follower).follower()->status().state == FollowerState::kFollowing);
    // The scenario lands at 25 s (touch-down near 28 s, disarmed once landed
    // is confirmed); once the leader disarms, the follower's motors are off
    // and it exits.
    t.flyUntil(35.0);
    CHECK(t.sim.leader().status().mode == Mode::kDisarmed);
    CHECK_FALSE(t.sim.world().crashed());
    CHECK(t.sim.exited(t.follower));
    CHECK_FALSE(t.has(t.follower, ShutdownEvent::kTimeout));
}

TEST(ShutdownLockstep, OnTheGroundDisarmedTheLeaderExitsAfterTheGraceOnly) {
    Team t;
    t.flyUntil(0.02);
    CHECK(t.sim.leader().status().mode == Mode::kDisarmed);
    t.sim.requestStop(t.leader);
    t.flyUntil(0.02 + 0.049);
    CHECK_FALSE(t.sim.exited(t.leader));
    t.flyUntil(0.02 + 0.052);
    CHECK(t.sim.exited(t.leader));
    CHECK_FALSE(t.has(t.leader, ShutdownEvent::kLanding));
}
