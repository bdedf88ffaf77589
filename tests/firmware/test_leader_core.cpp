// The leader's shell on its own (no world): what comes in on the links
// reaches the parts, what they decide goes out on the links and the motors,
// in the task table's slots, and tunables change only at a tick boundary.
#include <memory>
#include <string>

#include "firmware/config/board_config.hpp"
#include "firmware/config/role_params.hpp"
#include "firmware/leader.hpp"
#include "role_doubles.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
using rigidlift::test::sendMessage;

namespace {

constexpr hal::Nanoseconds kMs = 1'000'000;

struct LeaderRig {
    BoardConfig board = test::pairBoard();
    LeaderParams params = makeLeaderParams(board);
    hal::host::LockstepClock clock{5'000 * kMs};
    test::StillImu imu{clock, params.estimation.mounting};
    test::RecordingMotors motors;
    hal::host::SimLinkPair ground{clock, test::instantLink(), 1};
    hal::host::SimLinkPair follower{clock, test::instantLink(), 2};
    test::DroppingLink ground_end{ground.b()};  // the leader's ends
    test::DroppingLink follower_end{follower.a()};
    link::SenderStamp ground_stamp{link::kGroundStationId, params.team.team_hash};
    link::SenderStamp follower_stamp{static_cast<std::uint16_t>(params.team.ids[1]),
                                     params.team.team_hash};
    std::unique_ptr<LeaderCore> leader;
    link::FollowerCommand last_command{};
    int commands = 0;
    int telemetry = 0;
    link::Telemetry last_telemetry{};
    hal::EscFault follower_esc = hal::EscFault::kNone;  // what the follower reports

    LeaderRig() {
        VehicleIo io;
        io.clock = &clock;
        io.imu = &imu;
        io.motors = &motors;
        io.ground = &ground_end;
        io.peers[0] = &follower_end;
        leader = std::make_unique<LeaderCore>(params, io);
    }
    // One 1 kHz tick with the ground station and the follower played here.
    void tick(bool mocap = true) {
        if (leader->status().ticks % 10 == 9) {
            link::GroundToLeader g;
            g.mocap_valid = mocap;
            g.mocap_position = {0.0, 0.0, 0.05};
            g.ref_position = {0.0, 0.0, 0.05};
            sendMessage(ground.a(), ground_stamp, link::MessageType::kGroundToLeader, g,
                        clock.now());
            link::FollowerHealth h;
            h.imu_healthy = true;
            h.esc_fault = follower_esc;
            sendMessage(follower.b(), follower_stamp, link::MessageType::kFollowerHealth, h,
                        clock.now());
        }
        leader->tick();
        test::drainAll(follower.b(), [&](const link::DecodeResult& d) {
            if (const auto* c = d.get<link::FollowerCommand>()) {
                last_command = *c;
                ++commands;
            }
        });
        test::drainAll(ground.a(), [&](const link::DecodeResult& d) {
            if (const auto* t = d.get<link::Telemetry>()) {
                last_telemetry = *t;
                ++telemetry;
            }
        });
        clock.advance(kMs);
    }
    void command(link::Command c) {
        link::GroundCommand g;
        g.command_sequence = static_cast<std::uint32_t>(c) + 100;
        g.command = c;
        sendMessage(ground.a(), ground_stamp, link::MessageType::kGroundCommand, g, clock.now());
    }
};

}  // namespace

TEST_GROUP(LeaderCore){};

TEST(LeaderCore, CommandsEachFollowerEveryTickAndReportsAt100Hz) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick();
    LONGS_EQUAL(1000, r.commands);  // one FollowerCommand a tick
    LONGS_EQUAL(100, r.telemetry);  // slot 5 of every ten
    LONGS_EQUAL(r.params.team.ids[1], r.last_command.target_id);
    CHECK(r.last_command.leader_mode == link::Mode::kDisarmed);
    CHECK_FALSE(r.last_command.motors_enabled);
    CHECK(r.leader->status().estimator_converged);
    CHECK(r.leader->status().followers_ok);
}

TEST(LeaderCore, ArmedOnTheGroundEveryVehicleIdlesAndTheFollowerIsTold) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick();
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kArmed);
    CHECK(r.last_command.leader_mode == link::Mode::kArmed);
    CHECK(r.last_command.motors_enabled);
    // u_i = [4 T(idle), 0, 0, 0] for the follower; the own motors at idle too.
    DOUBLES_EQUAL(r.params.tunables.idle_input(0), r.last_command.u[0], 1e-6);
    DOUBLES_EQUAL(0.0, r.last_command.u[1], 0.0);
    CHECK(r.motors.armed);
    DOUBLES_EQUAL(r.board.rotors.idle_command, r.motors.last[0], 1e-9);
}

TEST(LeaderCore, WithoutMotionCaptureItRefusesToArm) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick(false);
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick(false);
    CHECK(r.leader->status().mode == Mode::kDisarmed);
    CHECK((r.leader->status().failures & kFailMocap) != 0);
}

TEST(LeaderCore, AFollowersEscFaultRefusesArmingAndNamesTheVehicle) {
    LeaderRig r;
    r.follower_esc = hal::EscFault::kMissing;
    for (int k = 0; k < 1000; ++k) r.tick();
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kDisarmed);
    CHECK((r.leader->status().failures & kFailEsc) != 0);
    LONGS_EQUAL(r.params.team.ids[1], r.leader->status().esc_fault_vehicle);
    CHECK(r.leader->status().followers_ok);  // alive and healthy otherwise
}

TEST(LeaderCore, AnOwnImuDriverFaultIsAnImuFaultAtOnce) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick();
    CHECK(r.leader->status().imu_healthy);
    r.imu.reported_fault = hal::ImuFault::kStuck;  // samples still come: the driver says no
    r.tick();
    CHECK_FALSE(r.leader->status().imu_healthy);
    CHECK(r.leader->status().imu_fault == hal::ImuFault::kStuck);
}

TEST(LeaderCore, AnOwnEscFaultInTheAirFailsSafe) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick();
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick();
    r.command(link::Command::kTakeoff);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kFlying);
    r.motors.reported_health = {hal::EscFault::kRpmMismatch, 2};
    for (int k = 0; k < 10; ++k) r.tick();  // one 100 Hz slot
    CHECK(r.leader->status().mode == Mode::kFailsafe);
    CHECK((r.leader->status().failures & kFailEsc) != 0);
    LONGS_EQUAL(r.params.team.ids[0], r.leader->status().esc_fault_vehicle);
}

TEST(LeaderCore, KillIsSentToTheFollowersOnceDisarmed) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick();
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick();
    r.command(link::Command::kKill);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kDisarmed);
    CHECK(r.last_command.kill);
    CHECK_FALSE(r.motors.armed);
}

TEST(LeaderCore, TunablesTakeEffectAtTheNextTickBoundary) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick();
    CHECK(r.leader->status().followers_ok);
    LeaderTunables t = r.leader->tunables();
    t.follower_timeout = 0;  // any age is too old
    CHECK(r.leader->proposeTunables(t));
    CHECK(r.leader->tunables().follower_timeout != 0);  // not before the boundary
    r.tick();
    CHECK(r.leader->tunables().follower_timeout == 0);
    for (int k = 0; k < 5; ++k) r.tick();
    CHECK_FALSE(r.leader->status().followers_ok);
}

TEST(LeaderCore, TelemetryCountsTicksAtTheReceiveBoundAndTheKernelsDrops) {
    // PROTOCOL.md, receive loops: at most kMaxDatagramsPerTick datagrams per
    // link per tick; a tick counts once however many of its links hit it.
    LeaderRig r;
    for (int k = 0; k < 100; ++k) r.tick();
    LONGS_EQUAL(0, r.last_telemetry.links.drain_bound_ticks);
    LONGS_EQUAL(0, r.last_telemetry.links.kernel_drops);
    const int bound = hal::kMaxDatagramsPerTick;
    const std::array<std::uint8_t, 3> junk{1, 2, 3};  // malformed: read, counted, dropped
    for (int k = 0; k < 2 * bound + 2; ++k) {
        r.ground.a().send(junk);
        r.follower.b().send(junk);
    }
    r.ground_end.kernel_drops = 5;
    r.follower_end.kernel_drops = 7;
    for (int k = 0; k < 20; ++k) r.tick();  // two ticks at the bound, then the rest
    LONGS_EQUAL(2, r.last_telemetry.links.drain_bound_ticks);
    LONGS_EQUAL(5 + 7, r.last_telemetry.links.kernel_drops);  // summed over the leader's links
    LONGS_EQUAL(2 * bound + 2, r.leader->groundReceiver().counters().malformed);
    LONGS_EQUAL(2, r.leader->groundReceiver().counters().drains_at_bound);
    LONGS_EQUAL(2, r.leader->followerReceiver(0).counters().drains_at_bound);
}
