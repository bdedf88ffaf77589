// The parameter push end to end (PROTOCOL.md, parameter push): the real
// leader and follower shells on one instant link, the ground station played
// here. The follower boots on its own values (revision 0), the leader pushes
// its revision in slot 2 of its 100 Hz cycle, the follower confirms in its
// health, and only then does the team arm.
#include <memory>

#include "firmware/config/board_config.hpp"
#include "firmware/config/role_params.hpp"
#include "firmware/follower.hpp"
#include "firmware/leader.hpp"
#include "role_doubles.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
using rigidlift::test::sendMessage;

namespace {

constexpr hal::Nanoseconds kMs = 1'000'000;

// The first push goes out at tick 2 (slot 2); the follower takes it in the
// tick it arrives, runs it from the next boundary, and its next health (every
// 10 ticks) tells the leader: a few 100 Hz slots after boot.
constexpr int kConfirmAfterBootTicks = 2 + 1 + 1 + 10 + 1;
// A later revision waits at most one 10 Hz push period (100 ticks) longer.
constexpr int kConfirmWithinTicks = 100 + 1 + 1 + 10 + 1;

struct TeamRig {
    BoardConfig board = test::pairBoard();
    LeaderParams leader_params = test::withTestCredentials(makeLeaderParams(board), 0x1EAD0003);
    FollowerParams follower_params =
        test::withTestCredentials(makeFollowerParams(board, board.vehicles[1].id), 0xF0110003);
    hal::host::LockstepClock clock{1'000 * kMs};
    test::StillImu leader_imu{clock, leader_params.estimation.mounting};
    test::StillImu follower_imu{clock, control::Mat3::Identity()};
    test::RecordingMotors leader_motors, follower_motors;
    hal::host::SimLinkPair ground{clock, test::instantLink(), 1};
    hal::host::SimLinkPair team{clock, test::instantLink(), 2};  // a: leader, b: follower
    test::FakePeer ground_stamp{leader_params.team, link::kGroundStationId,
                                static_cast<std::uint16_t>(board.vehicles[0].id), 0x6D0003};
    std::unique_ptr<LeaderCore> leader;
    std::unique_ptr<FollowerCore> follower;
    int ticks = 0;

    TeamRig() {
        VehicleIo l;
        l.clock = &clock;
        l.imu = &leader_imu;
        l.motors = &leader_motors;
        l.ground = &ground.b();
        l.peers[0] = &team.a();
        leader = std::make_unique<LeaderCore>(leader_params, l);
        VehicleIo f;
        f.clock = &clock;
        f.imu = &follower_imu;
        f.motors = &follower_motors;
        f.peers[0] = &team.b();
        follower = std::make_unique<FollowerCore>(follower_params, f);
    }
    void tick() {
        if (leader->status().ticks % 10 == 9) {
            link::GroundToLeader g;
            g.mocap_valid = true;
            g.mocap_position = {0.0, 0.0, 0.05};
            g.ref_position = {0.0, 0.0, 0.05};
            sendMessage(ground.a(), ground_stamp, link::MessageType::kGroundToLeader, g,
                        clock.now());
        }
        leader->tick();
        follower->tick();
        test::drainAll(ground.a(), ground_stamp, clock.now(), [](const link::DecodeResult&) {});
        clock.advance(kMs);
        ++ticks;
    }
    void command(link::Command c, std::uint32_t sequence) {
        sendMessage(ground.a(), ground_stamp, link::MessageType::kGroundCommand,
                    link::GroundCommand{sequence, c}, clock.now());
    }
};

}  // namespace

TEST_GROUP(ParamPush){};

TEST(ParamPush, TheFollowerConfirmsTheBootRevisionWithinAFewSlotsAndOnlyThenTheTeamArms) {
    TeamRig r;
    LONGS_EQUAL(0, r.follower->tunables().revision);
    while (!r.leader->status().params_confirmed && r.ticks < 1000) r.tick();
    CHECK(r.ticks <= kConfirmAfterBootTicks);
    LONGS_EQUAL(1, r.follower->tunables().revision);
    for (int k = 0; k < 1000; ++k) r.tick();  // the estimator converges
    r.command(link::Command::kArm, 1);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kArmed);
    CHECK(r.follower_motors.armed);
}

TEST(ParamPush, ANewFollowerValueIsConfirmedBeforeArmingAndLosingItOnTheGroundDisarms) {
    TeamRig r;
    for (int k = 0; k < 1000; ++k) r.tick();
    CHECK(r.leader->status().params_confirmed);
    // A change of timeouts.command_hold while disarmed: pushed and confirmed.
    LeaderTunables t = r.leader->tunables();
    t.revision = 2;
    t.followers.revision = 2;
    t.followers.machine.command_hold = 3.0;
    t.requires_disarmed = true;
    CHECK(r.leader->proposeTunables(t));
    r.tick();
    CHECK_FALSE(r.leader->status().params_confirmed);
    int waited = 1;
    while (!r.leader->status().params_confirmed && waited < 1000) {
        r.tick();
        ++waited;
    }
    CHECK(waited <= kConfirmWithinTicks);
    DOUBLES_EQUAL(3.0, r.follower->tunables().machine.command_hold, 0.0);
    LONGS_EQUAL(2, r.follower->tunables().revision);
    // Armed, a new follower value (forced past the leader's guard, which
    // drops such a set while armed) is not confirmed: on the ground that is a
    // pre-arm condition lost, so the team disarms within a slot of the
    // follower's next health, and the follower takes it at the next push.
    r.command(link::Command::kArm, 1);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kArmed);
    t.revision = 3;
    t.followers.revision = 3;
    t.followers.machine.command_hold = 4.0;
    t.requires_disarmed = false;  // forced through
    CHECK(r.leader->proposeTunables(t));
    r.tick();
    LONGS_EQUAL(3, r.leader->pushedFollowerTunables().revision);
    for (int k = 0; k < 10 + 1; ++k) r.tick();  // one 100 Hz slot
    CHECK(r.leader->status().mode == Mode::kDisarmed);
    CHECK((r.leader->status().failures & kFailParams) != 0);
    waited = 12;
    while (!r.leader->status().params_confirmed && waited < 1000) {
        r.tick();
        ++waited;
    }
    CHECK(waited <= kConfirmWithinTicks);
    LONGS_EQUAL(3, r.follower->tunables().revision);
}
