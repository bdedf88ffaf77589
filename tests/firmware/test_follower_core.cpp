// The follower's shell on its own: the leader's commands reach its mixer and
// motors, its health goes back at 100 Hz, command loss runs the machine on
// the follower's own clock, and tunables change only at a tick boundary.
#include <cmath>
#include <memory>
#include <string>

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
    FollowerParams params = makeFollowerParams(board, board.vehicles[1].id);
    hal::host::LockstepClock clock{9'000 * kMs};
    test::StillImu imu{clock, control::Mat3::Identity()};
    test::RecordingMotors motors;
    hal::host::SimLinkPair link{clock, test::instantLink(), 3};
    link::SenderStamp leader_stamp{static_cast<std::uint16_t>(board.vehicles[0].id),
                                   params.team.team_hash};
    std::unique_ptr<FollowerCore> follower;
    link::FollowerHealth health{};
    int healths = 0;

    FollowerRig() {
        VehicleIo io;
        io.clock = &clock;
        io.imu = &imu;
        io.motors = &motors;
        io.peers[0] = &link.b();
        follower = std::make_unique<FollowerCore>(params, io);
    }
    void tick(const link::FollowerCommand* command) {
        if (command != nullptr)
            sendMessage(link.a(), leader_stamp, link::MessageType::kFollowerCommand, *command,
                        clock.now());
        follower->tick();
        test::drainAll(link.a(), [&](const link::DecodeResult& d) {
            if (const auto* h = d.get<link::FollowerHealth>()) {
                health = *h;
                ++healths;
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

}  // namespace

TEST_GROUP(FollowerCore){};

TEST(FollowerCore, AppliesTheLeadersInputThroughItsMixerAndReportsHealth) {
    FollowerRig r;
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
    // The last health left on tick 90 (slot 0), after its 91st command.
    LONGS_EQUAL(91, r.health.commands_received);
}

TEST(FollowerCore, ReportsItsDriversFaultsToTheLeader) {
    FollowerRig r;
    const link::FollowerCommand c = hoverCommand(static_cast<std::uint16_t>(r.params.own_id));
    for (int k = 0; k < 100; ++k) r.tick(&c);
    CHECK(r.health.esc_fault == hal::EscFault::kNone);
    CHECK(r.health.imu_healthy);
    r.motors.reported_health = {hal::EscFault::kErrorCount, 1};
    r.imu.reported_fault = hal::ImuFault::kErrorRegister;
    for (int k = 0; k < 10; ++k) r.tick(&c);  // one health report
    CHECK(r.health.esc_fault == hal::EscFault::kErrorCount);
    CHECK_FALSE(r.health.imu_healthy);
    CHECK(r.follower->status().imu_fault == hal::ImuFault::kErrorRegister);
}

TEST(FollowerCore, IgnoresCommandsForAnotherVehicle) {
    FollowerRig r;
    const link::FollowerCommand c = hoverCommand(static_cast<std::uint16_t>(r.params.own_id + 1));
    for (int k = 0; k < 50; ++k) r.tick(&c);
    CHECK(r.follower->status().state == FollowerState::kIdle);
    CHECK_FALSE(r.motors.armed);
    LONGS_EQUAL(0, r.follower->status().commands_received);
}

TEST(FollowerCore, LosingTheLeaderRampsDownOverCommandHold) {
    FollowerRig r;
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
    const link::FollowerCommand c = hoverCommand(static_cast<std::uint16_t>(r.params.own_id));
    for (int k = 0; k < 10; ++k) r.tick(&c);
    r.follower->stopMotors();
    for (int k = 0; k < 10; ++k) r.tick(&c);
    CHECK(r.follower->status().state == FollowerState::kStopped);
    CHECK_FALSE(r.motors.armed);
}
