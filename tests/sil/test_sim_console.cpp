// A scenario's [[console]] lines in lockstep flights (issue 13): the change is
// in force from the tick after the line is typed. Attitude gains (k_R, eq. 19)
// act in that very tick, position-loop gains (K_p, eq. 13) from its next
// 100 Hz step, and params.csv records the tick. Checked against a twin flight
// without the line: the two are bit-identical up to the change, by determinism.
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "base/rates.hpp"
#include "sim_run.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

std::string hoverWith(const std::string& console) {
    std::ifstream in(test::source("board/scenarios/hover.toml"));
    std::stringstream s;
    s << in.rdbuf() << "\n" << console;
    return s.str();
}

struct Twins {
    BoardConfig board = loadBoardConfig(test::source("board/qdrone-pair.toml"));
    sil::Scenario with;
    sil::Scenario without =
        sil::loadScenario(test::source("board/scenarios/hover.toml"), test::idsOf(board));
    explicit Twins(const std::string& console)
        : with(sil::parseScenario(hoverWith(console), "console.toml", test::idsOf(board))) {}
};

bool same(const control::Vec3& a, const control::Vec3& b) {
    return a.x() == b.x() && a.y() == b.y() && a.z() == b.z();
}

}  // namespace

TEST_GROUP(SimConsole){};

TEST(SimConsole, GainsActFromTheNextTickAndTheLogSaysWhich) {
    // At 10.0034 s: typed before the tick at 10.004 s (index 10004), not a
    // 100 Hz slot, so the two kinds of parameter start at different ticks.
    Twins t("[[console]]\nt = 10.0034\nline = \"set control.kp 8 6.5 40 control.k_r 5\"\n");
    sil::LockstepSim a(t.board, t.with, 1), b(t.board, t.without, 1);
    char dir[] = "/tmp/rl-sim-console-XXXXXX";
    CHECK(::mkdtemp(dir) != nullptr);
    std::string error;
    CHECK_TEXT(a.logConsole(dir, error), error.c_str());
    std::uint64_t torque_tick = 0, force_tick = 0;
    bool torque_differs = false, force_differs = false;
    while (a.time() < 10.5 && !a.world().crashed()) {
        const std::uint64_t tick = a.leader().status().ticks;  // the one about to run
        a.step();
        b.step();
        const bool tau_same =
            same(a.leader().attitudeLoop().torque, b.leader().attitudeLoop().torque);
        const bool f_same = same(a.leader().positionLoop().force, b.leader().positionLoop().force);
        if (!tau_same && !torque_differs) torque_tick = tick, torque_differs = true;
        if (!f_same && !force_differs) force_tick = tick, force_differs = true;
        if (a.time() < 10.004 - 1e-9) {
            CHECK_TEXT(tau_same && f_same, "the twins differ before the console line");
        }
    }
    CHECK(torque_differs);
    CHECK(force_differs);
    const std::uint64_t in_force = a.leader().tunablesTick();
    CHECK(in_force == 10004);
    CHECK(torque_tick == in_force);  // k_R: that very tick
    // K_p: the first 100 Hz step (slot 0) at or after it.
    CHECK(force_tick == 10010);
    LONGS_EQUAL(2, a.leader().tunables().revision);
    DOUBLES_EQUAL(8.0, a.leader().tunables().control.position.params.kp.x(), 0.0);
    DOUBLES_EQUAL(5.0, a.leader().tunables().control.attitude.params.k_r, 0.0);
    CHECK(a.console()->transcript().find("OK revision 2") != std::string::npos);

    std::ifstream csv(std::string(dir) + "/params.csv");
    std::string header, row1, row2;
    std::getline(csv, header);
    std::getline(csv, row1);
    std::getline(csv, row2);
    STRCMP_EQUAL("tick,t,revision,name,old,new", header.c_str());
    // Each row says the first tick the parameter acted in.
    STRCMP_EQUAL("10010,10.010,2,control.kp,6.9 5.56 35,8 6.5 40", row1.c_str());
    STRCMP_EQUAL("10004,10.004,2,control.k_r,3.9,5", row2.c_str());
    std::system((std::string("rm -rf ") + dir).c_str());
}

TEST(SimConsole, AnUnstableOrAGuardedChangeInFlightIsRefusedAndTheFlightIsUntouched) {
    Twins t(
        "[[console]]\nt = 10.0\nline = \"set control.kd 0.15 7.87 23.3\"\n"
        "[[console]]\nt = 10.0\nline = \"set control.w0 2\"\n"
        "[[console]]\nt = 10.5\nline = \"get control.kd\"\n");
    sil::LockstepSim a(t.board, t.with, 1), b(t.board, t.without, 1);
    while (a.time() < 11.0 && !a.world().crashed()) {
        a.step();
        b.step();
        CHECK(same(a.leader().attitudeLoop().torque, b.leader().attitudeLoop().torque));
    }
    CHECK(a.leader().status().mode == Mode::kFlying);
    const std::string& log = a.console()->transcript();
    CHECK_TEXT(
        log.find("ERR control.kp/ki/kd: eq. 14 is unstable on the x axis") != std::string::npos,
        log.c_str());
    CHECK(log.find("ERR control.w0: is refused while armed or flying") != std::string::npos);
    CHECK(log.find("OK control.kd = 10.8 7.87 23.3") != std::string::npos);
    LONGS_EQUAL(1, a.leader().tunables().revision);
    LONGS_EQUAL(2, a.console()->counters().errors);
}

TEST(SimConsole, TwoChangesDueAtTheSameTickTakeOneTickEach) {
    Twins t(
        "[[console]]\nt = 5.0\nline = \"set control.k_r 4\"\n"
        "[[console]]\nt = 5.0\nline = \"set control.k_omega 1.5\"\n");
    sil::LockstepSim a(t.board, t.with, 1);
    while (a.time() < 5.01) a.step();
    const std::string& log = a.console()->transcript();
    CHECK_TEXT(log.find("OK revision 2") != std::string::npos &&
                   log.find("OK revision 3") != std::string::npos,
               log.c_str());
    LONGS_EQUAL(3, a.leader().tunables().revision);
    LONGS_EQUAL(5001, a.leader().tunablesTick());  // the second one tick after the first
}
