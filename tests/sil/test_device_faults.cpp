// Device faults through the real drivers in whole lockstep flights: a fault
// injected in a bus model (an ESC, the BMI160's registers) is diagnosed by
// its driver and handled by the core: arming refused on the ground, failsafe
// in the air, with the reason in the leader's status and its telemetry.
#include "sim_run.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

struct Rig {
    BoardConfig board = loadBoardConfig(test::source("board/qdrone-pair-tuned.toml"));
    sil::Scenario scenario =
        sil::loadScenario(test::source("board/scenarios/hover.toml"), test::idsOf(board));
    sil::LockstepSim sim{board, scenario, 1};

    // Steps until `done` or `seconds` of simulated time have passed.
    template <class Done>
    void until(double seconds, Done done) {
        const double end = sim.time() + seconds;
        while (sim.time() < end && !sim.world().crashed() && !done()) sim.step();
    }
    const LeaderStatus& leader() const { return sim.leader().status(); }
};

constexpr int kLeader = 0, kFollower = 1;  // qdrone-pair-tuned's file order

}  // namespace

TEST_GROUP(DeviceFaults){};

TEST(DeviceFaults, AFollowerWithASilentEscKeepsTheTeamOnTheGround) {
    Rig r;
    // Before the first Status: a dead ESC never answers at all.
    r.sim.devices(kFollower).escModel(3).setFault(hal::host::EscModelFault::kSilent);
    r.until(3.0, [] { return false; });  // hover.toml asks to arm from t = 0
    CHECK(r.leader().mode == Mode::kDisarmed);
    CHECK((r.leader().failures & kFailEsc) != 0);
    LONGS_EQUAL(r.board.vehicles[kFollower].id, r.leader().esc_fault_vehicle);
    CHECK(r.sim.vehicle(kFollower).follower()->status().esc.fault == hal::EscFault::kMissing);
    LONGS_EQUAL(3, r.sim.vehicle(kFollower).follower()->status().esc.rotor);
    CHECK(r.sim.world().onGround());
}

TEST(DeviceFaults, TheLeadersEscWhoseErrorCountRisesInFlightFailsSafe) {
    Rig r;
    r.until(8.0, [&] { return r.leader().mode == Mode::kFlying && r.sim.time() > 6.0; });
    CHECK(r.leader().mode == Mode::kFlying);
    const double t0 = r.sim.time();
    r.sim.devices(kLeader).escModel(0).setFault(hal::host::EscModelFault::kErrorCount);
    r.until(2.0, [&] { return r.leader().mode == Mode::kFailsafe; });
    CHECK(r.leader().mode == Mode::kFailsafe);
    CHECK((r.leader().failures & kFailEsc) != 0);
    LONGS_EQUAL(r.board.vehicles[kLeader].id, r.leader().esc_fault_vehicle);
    // The count rises with every Status (50 Hz, esc.status_rate); the driver
    // calls it a fault at the second rise (within 2 x 20 ms), the leader acts
    // at its next 100 Hz slot (10 ms): within 0.05 s, plus a tick of bus delay.
    CHECK_TEXT(r.sim.time() - t0 <= 0.052, std::to_string(r.sim.time() - t0).c_str());
}

TEST(DeviceFaults, AnErrorFlagInTheFollowersImuFailsTheTeamSafeWithinAHealthPeriod) {
    Rig r;
    r.until(8.0, [&] { return r.leader().mode == Mode::kFlying && r.sim.time() > 6.0; });
    CHECK(r.leader().mode == Mode::kFlying);
    const double t0 = r.sim.time();
    r.sim.devices(kFollower).imuModel().setErrorRegister(0x01);  // ERR_REG fatal_err
    r.until(1.0, [&] { return r.leader().mode == Mode::kFailsafe; });
    CHECK(r.leader().mode == Mode::kFailsafe);
    CHECK(r.sim.vehicle(kFollower).follower()->status().imu_fault == hal::ImuFault::kErrorRegister);
    // The driver reads ERR_REG every 100 ms; the follower reports at 100 Hz;
    // the leader judges at its next 100 Hz slot: within 0.1 + 0.01 + 0.01 s
    // plus the link's latency.
    CHECK_TEXT(r.sim.time() - t0 <= 0.125, std::to_string(r.sim.time() - t0).c_str());
    CHECK((r.leader().failures & kFailFollowers) != 0);
}

namespace {

// Flies the hover, hangs the follower's firmware at 8 s, returns its four
// rotors' thrust 0.5 s later (after the ESCs' 0.2 s command timeout and ten
// 20 ms motor lags) and before the hang.
struct HangResult {
    double before = 0.0, after = 0.0;  // summed rotor thrust of the follower, N
};
HangResult hangTheFollower(double hold) {
    Rig r;
    r.scenario.sim.esc_hold_on_timeout = hold;
    sil::LockstepSim sim(r.board, r.scenario, 1);
    const auto thrust = [&] {
        double t = 0.0;
        for (int k = 0; k < 4; ++k) t += sim.world().rotorThrustState(kFollower, k);
        return t;
    };
    while (sim.time() < 8.0 && !sim.world().crashed()) sim.step();
    HangResult out;
    out.before = thrust();
    sim.hang(kFollower);
    while (sim.time() < 8.5 && !sim.world().crashed()) sim.step();
    out.after = thrust();
    return out;
}

}  // namespace

TEST(DeviceFaults, AHungFirmwaresEscsStopAfterTheirTimeoutOrHoldAsConfigured) {
    // Hovering, each vehicle carries about half the team's weight:
    // (2 x 1.121 + 0.453) kg x 9.81 / 2 = 13.2 N.
    const HangResult stop = hangTheFollower(0.0);
    DOUBLES_EQUAL(13.2, stop.before, 2.0);
    // Stopped 0.2 s after the last RawCommand, then 0.3 s of 20 ms lag:
    // e^-15 of the thrust left.
    CHECK_TEXT(stop.after < 0.01, std::to_string(stop.after).c_str());
    // An ESC that holds keeps the hover thrust it was last given (the thrust
    // before the hang lags that command by 20 ms of a hover's small changes).
    const HangResult hold = hangTheFollower(1.0);
    DOUBLES_EQUAL(13.2, hold.after, 2.0);
    DOUBLES_EQUAL(hold.before, hold.after, 0.5);
}
