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

TEST(ActiveFaults, RotorAndImuFaultsAreOnForTheirVehicleAndRotorOnly) {
    const BoardConfig board = loadBoardConfig(test::source("board/qdrone-pair.toml"));
    sil::Scenario s;
    const int leader_id = board.vehicles[0].id, follower_id = board.vehicles[1].id;
    s.events.push_back({2.0, sil::EventKind::kImuStuck, 0.5, leader_id});
    s.events.push_back({3.0, sil::EventKind::kEscSilent, 1.0, follower_id, 3});
    s.events.push_back({4.0, sil::EventKind::kRotorThrust, 2.0, follower_id, 1, 0.5});
    s.events.push_back({5.0, sil::EventKind::kRotorThrust, 2.0, follower_id, 1, 0.5});

    CHECK(sil::activeFaults(s, board, 2.0).imu_stuck[0]);
    CHECK_FALSE(sil::activeFaults(s, board, 2.0).imu_stuck[1]);
    CHECK_FALSE(sil::activeFaults(s, board, 2.0).imu_failed[0]);  // stuck is not absent
    CHECK_FALSE(sil::activeFaults(s, board, 2.5).imu_stuck[0]);

    const sil::ActiveFaults at3 = sil::activeFaults(s, board, 3.0);
    CHECK(at3.esc_silent[1][3]);
    CHECK_FALSE(at3.esc_silent[1][2]);
    CHECK_FALSE(at3.esc_silent[0][3]);
    CHECK_FALSE(sil::activeFaults(s, board, 4.0).esc_silent[1][3]);

    // Healthy rotors deliver all of their thrust; overlapping weak-rotor
    // events multiply (half of a half).
    DOUBLES_EQUAL(1.0, sil::activeFaults(s, board, 3.9).rotor_scale[1][1], 0.0);
    DOUBLES_EQUAL(0.5, sil::activeFaults(s, board, 4.0).rotor_scale[1][1], 0.0);
    DOUBLES_EQUAL(0.25, sil::activeFaults(s, board, 5.5).rotor_scale[1][1], 0.0);
    DOUBLES_EQUAL(1.0, sil::activeFaults(s, board, 5.5).rotor_scale[1][0], 0.0);
    DOUBLES_EQUAL(1.0, sil::activeFaults(s, board, 5.5).rotor_scale[0][1], 0.0);
    DOUBLES_EQUAL(0.5, sil::activeFaults(s, board, 6.5).rotor_scale[1][1], 0.0);
    DOUBLES_EQUAL(1.0, sil::activeFaults(s, board, 7.0).rotor_scale[1][1], 0.0);
}

namespace {

// The team on the ground (no flight asked for), 1 s, with `events`.
sil::Scenario groundScenario(const BoardConfig& board,
                             const std::vector<sil::ScenarioEvent>& events) {
    sil::Scenario s = sil::parseScenario(R"(schema = 1
name = "ground"
duration = 1.0
auto_takeoff = false
[start]
position = [0.0, 0.0, 0.0]
)",
                                         "ground.toml", test::idsOf(board));
    s.events = events;
    return s;
}

}  // namespace

// The lockstep simulator applies each window to the bus model or the world
// it names, and lifts it at the window's end.
TEST(ActiveFaults, TheLockstepRunInjectsEachFaultIntoItsModel) {
    const BoardConfig board = loadBoardConfig(test::source("board/qdrone-pair-tuned.toml"));
    const int follower_id = board.vehicles[1].id;
    const sil::Scenario s =
        groundScenario(board, {{0.2, sil::EventKind::kEscSilent, 0.2, follower_id, 2},
                               {0.2, sil::EventKind::kImuStuck, 0.2, follower_id},
                               {0.2, sil::EventKind::kRotorThrust, 0.2, follower_id, 0, 0.5}});
    sil::LockstepSim sim(board, s, 1);
    while (sim.time() < 0.3) sim.step();
    using hal::host::EscModelFault;
    CHECK(sim.devices(1).escModel(2).fault() == EscModelFault::kSilent);
    CHECK(sim.devices(1).escModel(1).fault() == EscModelFault::kNone);
    CHECK(sim.devices(0).escModel(2).fault() == EscModelFault::kNone);
    DOUBLES_EQUAL(0.5, sim.world().rotorThrustScale(1, 0), 0.0);
    DOUBLES_EQUAL(1.0, sim.world().rotorThrustScale(0, 0), 0.0);
    // The stuck chip's frames are frozen: its driver has called them stuck
    // (100 identical frames, 62.5 ms at 1600 Hz) and restarts the chip; the
    // leader's is untouched.
    CHECK(sim.devices(1).imuDriver().fault() != hal::ImuFault::kNone);
    CHECK(sim.devices(0).imuDriver().fault() == hal::ImuFault::kNone);
    // The silent ESC sent no Status in the window: 50 Hz would be 5 by now.
    const std::uint64_t statuses = sim.devices(1).escModel(2).statusesSent();
    while (sim.time() < 0.39) sim.step();
    CHECK_EQUAL(statuses, sim.devices(1).escModel(2).statusesSent());
    while (sim.time() < 0.5) sim.step();
    CHECK(sim.devices(1).escModel(2).fault() == EscModelFault::kNone);
    DOUBLES_EQUAL(1.0, sim.world().rotorThrustScale(1, 0), 0.0);
    CHECK(sim.devices(1).escModel(2).statusesSent() > statuses);
    // Unstuck, the chip's fresh frames bring its driver back.
    while (sim.time() < 0.95) sim.step();
    CHECK(sim.devices(1).imuDriver().fault() == hal::ImuFault::kNone);
}

TEST(ActiveFaults, AnImuStuckInTheSimulatorIsDiagnosedStuckByTheDriver) {
    const BoardConfig board = loadBoardConfig(test::source("board/qdrone-pair-tuned.toml"));
    // Stuck from 0.3 s (the driver has started the chip by then: gyro start 80 ms).
    const sil::Scenario s =
        groundScenario(board, {{0.3, sil::EventKind::kImuStuck, 1.0, board.vehicles[0].id}});
    sil::LockstepSim sim(board, s, 1);
    while (sim.time() < 0.29) sim.step();
    CHECK(sim.devices(0).imuDriver().fault() == hal::ImuFault::kNone);
    while (sim.time() < 0.6 && sim.devices(0).imuDriver().fault() == hal::ImuFault::kNone)
        sim.step();
    CHECK(sim.devices(0).imuDriver().fault() == hal::ImuFault::kStuck);
    CHECK(sim.devices(1).imuDriver().fault() == hal::ImuFault::kNone);
}
