// The scenario's fault windows, the one rule both the lockstep simulator and
// the live SIL's world server apply: on while t is in [t_event, t_event + duration).
#include "firmware/sil/sim_world.hpp"
#include "sim_run.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

TEST_GROUP(ActiveFaults){};

TEST(ActiveFaults, EachFaultIsOnFromItsStartUntilJustBeforeItsEnd) {
    const BoardConfig board = loadBoardConfig(test::source("board/qdrone-pair.toml"));
    sil::Scenario s;
    const int follower_id = board.vehicles[1].id;
    s.events.push_back({2.0, sil::EventKind::kImuFault, 0.5, follower_id});
    s.events.push_back({3.0, sil::EventKind::kFollowerLinkLoss, 1.0, follower_id});
    s.events.push_back({4.5, sil::EventKind::kGroundLinkLoss, 0.25, 0});
    s.events.push_back({1.0, sil::EventKind::kLand, 0.0, 0});  // not a fault

    CHECK_FALSE(sil::activeFaults(s, board, 1.999).imu_failed[1]);
    CHECK(sil::activeFaults(s, board, 2.0).imu_failed[1]);
    CHECK(sil::activeFaults(s, board, 2.499).imu_failed[1]);
    CHECK_FALSE(sil::activeFaults(s, board, 2.5).imu_failed[1]);
    CHECK_FALSE(sil::activeFaults(s, board, 2.2).imu_failed[0]);  // only the named vehicle

    const sil::ActiveFaults at35 = sil::activeFaults(s, board, 3.5);
    CHECK(at35.follower_link_down[1]);
    CHECK_FALSE(at35.follower_link_down[0]);
    CHECK_FALSE(at35.ground_link_down);
    CHECK_FALSE(sil::activeFaults(s, board, 4.0).follower_link_down[1]);

    CHECK(sil::activeFaults(s, board, 4.6).ground_link_down);
    CHECK_FALSE(sil::activeFaults(s, board, 4.75).ground_link_down);
}
