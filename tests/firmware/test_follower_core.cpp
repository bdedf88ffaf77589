// The follower's shell on its own: the leader's commands reach its mixer and
// motors, its health goes back at 100 Hz, command loss runs the machine on
// the follower's own clock, and tunables change only at a tick boundary.
#include <cmath>
#include <memory>
#include <string>

#include "board_text.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/config/role_params.hpp"
#include "firmware/follower.hpp"
#include "role_doubles.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
using rigidlift::test::sendMessage;

namespace {

constexpr hal::Nanoseconds kMs = 1'000'000;

struct FollowerRig {
    BoardConfig board = test::pairBoard();
    FollowerParams params =
        test::withTestCredentials(makeFollowerParams(board, board.vehicles[1].id), 0xF0110002);
    hal::host::LockstepClock clock{9'000 * kMs};
    test::StillImu imu{clock, control::Mat3::Identity()};
    test::RecordingMotors motors;
    hal::host::SimLinkPair link{clock, test::instantLink(), 3};
    test::FakePeer leader_stamp{params.team, static_cast<std::uint16_t>(board.vehicles[0].id),
                                static_cast<std::uint16_t>(params.own_id), 0x1EAD0002};
    std::unique_ptr<FollowerCore> follower;
    link::FollowerHealth health{};
    int healths = 0;
    link::FollowerInertial inertial{};
    int inertials = 0;

    FollowerRig() {
        VehicleIo io;
        io.clock = &clock;
        io.imu = &imu;
        io.motors = &motors;
        io.peers[0] = &link.b();
        follower = std::make_unique<FollowerCore>(params, io);
    }
    // Booted on the ground: the leader is heard disarmed first, which a
    // follower needs before it follows (FollowerMachine's boot latch).
    void bootOnTheGround();
    void push(const link::FollowerParams& p) {
        sendMessage(link.a(), leader_stamp, link::MessageType::kFollowerParams, p, clock.now());
    }
    void tick(const link::FollowerCommand* command) {
        if (command != nullptr)
            sendMessage(link.a(), leader_stamp, link::MessageType::kFollowerCommand, *command,
                        clock.now());
        follower->tick();
        test::drainAll(link.a(), leader_stamp, clock.now(), [&](const link::DecodeResult& d) {
            if (const auto* h = d.get<link::FollowerHealth>()) {
                health = *h;
                ++healths;
            } else if (const auto* m = d.get<link::FollowerInertial>()) {
                inertial = *m;
                ++inertials;
            }
        });
        clock.advance(kMs);
    }
};

link::FollowerCommand hoverCommand(std::uint16_t target) {
    link::FollowerCommand c;
    c.target_id = target;
    c.u = {8.0, 0.0, 0.0, 0.0};  // 2 N a rotor, no torque
    c.leader_mode = link::Mode::kFlying;
    c.motors_enabled = true;
    return c;
}

link::FollowerCommand disarmedCommand(std::uint16_t target) {
    link::FollowerCommand c;
    c.target_id = target;
    c.leader_mode = link::Mode::kDisarmed;
    c.motors_enabled = false;
    return c;
}

link::FollowerParams pushed(std::uint16_t target, std::uint32_t revision) {
    link::FollowerParams p;
    p.target_id = target;
    p.revision = revision;
    p.command_timeout = 35 * kMs;
    p.command_hold = 1.25;
    p.idle_command = 0.08;
    return p;
}

// A push is taken in the tick that receives it, in force from the next tick
// boundary, and reported by the next health (100 Hz: at most 10 ticks later).
constexpr int kConfirmWithinTicks = 1 + 1 + 10;

void FollowerRig::bootOnTheGround() {
    // The handshake (PROTOCOL.md, "Replay protection"): the leader played
    // here hears the follower's first health before its commands count.
    tick(nullptr);
    const link::FollowerCommand c = disarmedCommand(static_cast<std::uint16_t>(params.own_id));
    tick(&c);
    healths = 0;  // the boot tick's; the tests count their own
}

}  // namespace

TEST_GROUP(FollowerCore){};

TEST(FollowerCore, AppliesTheLeadersInputThroughItsMixerAndReportsHealth) {
    FollowerRig r;
    r.bootOnTheGround();
    const link::FollowerCommand c = hoverCommand(static_cast<std::uint16_t>(r.params.own_id));
    for (int k = 0; k < 100; ++k) r.tick(&c);
    CHECK(r.follower->status().state == FollowerState::kFollowing);
    CHECK(r.motors.armed);
    // 2 N a rotor through the thrust model T = (26/4)((1 - 0.3) c + 0.3 c^2):
    // 0.3 c^2 + 0.7 c - 2/6.5 = 0.
    const double k = 0.3, t = 2.0 / 6.5;
    const double expected = (-(1 - k) + std::sqrt((1 - k) * (1 - k) + 4 * k * t)) / (2 * k);
    for (double cmd : r.motors.last) DOUBLES_EQUAL(expected, cmd, 1e-9);
    LONGS_EQUAL(10, r.healths);  // 100 Hz
    CHECK(r.health.imu_healthy);
    CHECK(r.health.mode == link::Mode::kFlying);
    // Tick 0 was the handshake (no command), the boot's disarmed command tick
    // 1 and the hovers ticks 2..101, so the last health left on tick 100
    // (slot 0), after the 100th command.
    LONGS_EQUAL(100, r.health.commands_received);
}

TEST(FollowerCore, StreamsEachFreshImuSampleToTheLeaderInItsOwnFrame) {
    FollowerRig r;
    r.bootOnTheGround();
    const int before = r.inertials;
    const std::uint32_t sequence = r.inertial.sample_sequence;
    for (int k = 0; k < 25; ++k) r.tick(nullptr);
    // One a tick, each sample counted, as the driver gave it: at rest and
    // level in its own frame, the specific force is +g along its z.
    LONGS_EQUAL(25, r.inertials - before);
    LONGS_EQUAL(sequence + 25, r.inertial.sample_sequence);
    DOUBLES_EQUAL(0.0, r.inertial.accel[0], 0.0);
    DOUBLES_EQUAL(9.81, r.inertial.accel[2], 9.81 * std::ldexp(1.0, -24));  // float32 rounding
    DOUBLES_EQUAL(0.0, r.inertial.gyro[1], 0.0);
    LONGS_EQUAL(0, r.inertial.sample_age);  // read and sent in the same tick
    CHECK(r.inertial.imu_healthy);
    // No fresh sample, nothing sent; the count does not move.
    r.imu.alive = false;
    for (int k = 0; k < 3; ++k) r.tick(nullptr);
    LONGS_EQUAL(25, r.inertials - before);
    r.imu.alive = true;
    // The driver's own verdict travels with the sample.
    r.imu.reported_fault = hal::ImuFault::kSaturated;
    r.tick(nullptr);
    LONGS_EQUAL(26, r.inertials - before);
    LONGS_EQUAL(sequence + 26, r.inertial.sample_sequence);
    CHECK_FALSE(r.inertial.imu_healthy);
    LONGS_EQUAL(0, r.follower->inertialSendFailures());
}

TEST(FollowerCore, OnlyTheFirstFollowerInTheTeamFileStreamsItsImu) {
    // A team of three: vehicles 2 and 3 follow; the leader's standby lane
    // uses the first follower's stream, so vehicle 3 sends none.
    const BoardConfig trio = parseBoardConfig(
        std::string(test::kValidBoard) + test::vehicleBlock(3, "follower"), "trio.toml");
    CHECK(makeFollowerParams(trio, trio.vehicles[1].id).streams_inertial);
    CHECK_FALSE(makeFollowerParams(trio, trio.vehicles[2].id).streams_inertial);
    FollowerRig r;
    CHECK(r.params.streams_inertial);  // the pair's only follower
    r.params.streams_inertial = false;
    VehicleIo io;
    io.clock = &r.clock;
    io.imu = &r.imu;
    io.motors = &r.motors;
    io.peers[0] = &r.link.b();
    r.follower = std::make_unique<FollowerCore>(r.params, io);
    r.bootOnTheGround();
    const int before = r.inertials;
    for (int k = 0; k < 25; ++k) r.tick(nullptr);
    LONGS_EQUAL(0, r.inertials - before);
    CHECK(r.healths > 0);  // it still reports its health
}

TEST(FollowerCore, ReportsItsDriversFaultsToTheLeader) {
    FollowerRig r;
    r.bootOnTheGround();
    const link::FollowerCommand c = hoverCommand(static_cast<std::uint16_t>(r.params.own_id));
    for (int k = 0; k < 100; ++k) r.tick(&c);
    CHECK(r.health.esc_fault == hal::EscFault::kNone);
    LONGS_EQUAL(0, r.health.esc_rotor);
    CHECK(r.health.imu_healthy);
    r.motors.reported_health = {hal::EscFault::kErrorCount, 1};
    r.imu.reported_fault = hal::ImuFault::kErrorRegister;
    for (int k = 0; k < 10; ++k) r.tick(&c);  // one health report
    CHECK(r.health.esc_fault == hal::EscFault::kErrorCount);
    LONGS_EQUAL(2, r.health.esc_rotor);  // the mixer's rotor 1 is 2 on the wire (1..4)
    CHECK_FALSE(r.health.imu_healthy);
    CHECK(r.follower->status().imu_fault == hal::ImuFault::kErrorRegister);
}

TEST(FollowerCore, IgnoresCommandsForAnotherVehicle) {
    FollowerRig r;
    r.bootOnTheGround();
    const link::FollowerCommand c = hoverCommand(static_cast<std::uint16_t>(r.params.own_id + 1));
    for (int k = 0; k < 50; ++k) r.tick(&c);
    CHECK(r.follower->status().state == FollowerState::kIdle);
    CHECK_FALSE(r.motors.armed);
    LONGS_EQUAL(1, r.follower->status().commands_received);  // the boot's own, none since
}

TEST(FollowerCore, LosingTheLeaderRampsDownOverCommandHold) {
    FollowerRig r;
    r.bootOnTheGround();
    const link::FollowerCommand c = hoverCommand(static_cast<std::uint16_t>(r.params.own_id));
    for (int k = 0; k < 100; ++k) r.tick(&c);
    const hal::Nanoseconds timeout = r.params.tunables.machine.command_timeout;
    const int timeout_ticks = static_cast<int>(timeout / kMs);
    for (int k = 0; k < timeout_ticks; ++k) r.tick(nullptr);
    CHECK(r.follower->status().state == FollowerState::kFollowing);
    r.tick(nullptr);
    CHECK(r.follower->status().state == FollowerState::kCommandLoss);
    const int hold_ticks = static_cast<int>(r.params.tunables.machine.command_hold * 1000);
    for (int k = 0; k < hold_ticks; ++k) r.tick(nullptr);
    CHECK(r.follower->status().state == FollowerState::kStopped);
    CHECK_FALSE(r.motors.armed);
    CHECK(r.health.mode == link::Mode::kDisarmed || r.health.mode == link::Mode::kFailsafe);
}

TEST(FollowerCore, TunablesTakeEffectAtTheNextTickBoundary) {
    FollowerRig r;
    r.bootOnTheGround();
    const link::FollowerCommand c = hoverCommand(static_cast<std::uint16_t>(r.params.own_id));
    for (int k = 0; k < 10; ++k) r.tick(&c);
    FollowerTunables t = r.follower->tunables();
    t.machine.command_timeout = 200 * kMs;  // much longer than the board's
    CHECK(r.follower->proposeTunables(t));
    CHECK(r.follower->tunables().machine.command_timeout != 200 * kMs);
    r.tick(&c);
    CHECK(r.follower->tunables().machine.command_timeout == 200 * kMs);
    for (int k = 0; k < 150; ++k) r.tick(nullptr);
    CHECK(r.follower->status().state == FollowerState::kFollowing);  // still within 200 ms
}

TEST(FollowerCore, ALocalStopHoldsWhateverTheLeaderSends) {
    FollowerRig r;
    r.bootOnTheGround();
    const link::FollowerCommand c = hoverCommand(static_cast<std::uint16_t>(r.params.own_id));
    for (int k = 0; k < 10; ++k) r.tick(&c);
    r.follower->stopMotors();
    for (int k = 0; k < 10; ++k) r.tick(&c);
    CHECK(r.follower->status().state == FollowerState::kStopped);
    CHECK_FALSE(r.motors.armed);
}

TEST(FollowerCore, ReportsItsBootValuesAsRevisionZero) {
    FollowerRig r;
    for (int k = 0; k < 10; ++k) r.tick(nullptr);
    LONGS_EQUAL(1, r.healths);
    LONGS_EQUAL(0, r.health.params_revision);
}

TEST(FollowerCore, APushedRevisionIsInForceFromTheNextBoundaryAndConfirmedWithinNTicks) {
    FollowerRig r;
    r.bootOnTheGround();
    const auto id = static_cast<std::uint16_t>(r.params.own_id);
    const link::FollowerCommand idle = disarmedCommand(id);
    for (int k = 0; k < 13; ++k) r.tick(&idle);  // mid-way between two health reports
    r.push(pushed(id, 4));
    r.tick(&idle);                                    // received and proposed in this tick
    LONGS_EQUAL(0, r.follower->tunables().revision);  // not before the boundary
    LONGS_EQUAL(1, r.follower->status().params_applied);
    r.tick(&idle);
    const FollowerTunables& t = r.follower->tunables();
    LONGS_EQUAL(4, t.revision);
    LONGS_EQUAL(35 * kMs, t.machine.command_timeout);
    DOUBLES_EQUAL(1.25, t.machine.command_hold, 0.0);
    DOUBLES_EQUAL(0.08, t.idle_command, 0.0);
    int ticks = 2;
    while (r.health.params_revision != 4 && ticks < 100) {
        r.tick(&idle);
        ++ticks;
    }
    LONGS_EQUAL(4, r.health.params_revision);
    CHECK(ticks <= kConfirmWithinTicks);
    LONGS_EQUAL(0, r.follower->status().params_refused);
}

TEST(FollowerCore, RefusesAPushWhileFollowingAndTakesItOnceTheMotorsAreOff) {
    FollowerRig r;
    r.bootOnTheGround();
    const auto id = static_cast<std::uint16_t>(r.params.own_id);
    const link::FollowerCommand hover = hoverCommand(id);
    for (int k = 0; k < 20; ++k) r.tick(&hover);
    CHECK(r.follower->status().state == FollowerState::kFollowing);
    r.push(pushed(id, 2));
    for (int k = 0; k < 20; ++k) r.tick(&hover);
    LONGS_EQUAL(1, r.follower->status().params_refused);
    LONGS_EQUAL(0, r.follower->tunables().revision);
    LONGS_EQUAL(0, r.health.params_revision);
    // The same tick as the first enabled command counts as running too.
    FollowerRig fresh;
    fresh.tick(nullptr);  // the handshake only: no command yet
    sendMessage(fresh.link.a(), fresh.leader_stamp, link::MessageType::kFollowerCommand, hover,
                fresh.clock.now());
    fresh.push(pushed(id, 2));  // after the command, in the same drain
    fresh.tick(nullptr);
    fresh.tick(nullptr);
    LONGS_EQUAL(0, fresh.follower->tunables().revision);
    LONGS_EQUAL(1, fresh.follower->status().params_refused);
    // Disarmed by the leader: the next push is taken.
    const link::FollowerCommand idle = disarmedCommand(id);
    r.tick(&idle);
    CHECK_FALSE(r.motors.armed);
    r.push(pushed(id, 2));
    r.tick(&idle);
    r.tick(&idle);
    LONGS_EQUAL(2, r.follower->tunables().revision);
    LONGS_EQUAL(1, r.follower->status().params_refused);
}

TEST(FollowerCore, APushOfTheRevisionInForceIsANoOpAndAnotherVehiclesIsIgnored) {
    FollowerRig r;
    r.bootOnTheGround();
    const auto id = static_cast<std::uint16_t>(r.params.own_id);
    const link::FollowerCommand idle = disarmedCommand(id);
    r.push(pushed(static_cast<std::uint16_t>(id + 1), 9));
    r.tick(&idle);
    r.tick(&idle);
    LONGS_EQUAL(0, r.follower->tunables().revision);
    LONGS_EQUAL(0, r.follower->status().params_applied);
    r.push(pushed(id, 3));
    r.tick(&idle);
    r.tick(&idle);
    LONGS_EQUAL(3, r.follower->tunables().revision);
    // The leader's 1 Hz repeat, even while following: neither taken nor refused.
    const link::FollowerCommand hover = hoverCommand(id);
    r.push(pushed(id, 3));
    r.tick(&idle);
    for (int k = 0; k < 5; ++k) r.tick(&hover);
    r.push(pushed(id, 3));
    r.tick(&hover);
    LONGS_EQUAL(1, r.follower->status().params_applied);
    LONGS_EQUAL(0, r.follower->status().params_refused);
}
