// The summary's verdict on a flight: the time the true team was airborne, and
// failed (not completed, not crashed) when the scenario asked for a flight
// that never happened; rigidlift-sim exits 3 for such a run.
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "firmware/sil/flight_score.hpp"
#include "sim_run.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
using control::Vec3;

namespace {

// `root` goes before the file's tables, `tail` after them.
sil::Scenario shortScenario(const std::string& root = "", const std::string& tail = "") {
    return sil::parseScenario(root + test::kShortScenario + tail, "short.toml", {1, 2});
}

}  // namespace

TEST_GROUP(FlightSummary){};

TEST(FlightSummary, AirborneTimeCountsTheRowsAboveTheGround) {
    sil::FlightScore score(shortScenario());
    const Vec3 ref(0.0, 0.0, 0.6);
    score.add(0.01, Vec3(0, 0, 0.1), ref, 0.0, false, Mode::kArmed);    // resting at start z
    score.add(0.02, Vec3(0, 0, 0.1), ref, 0.0, false, Mode::kFlying);   // flying, still resting
    score.add(0.03, Vec3(0, 0, 0.2), ref, 0.0, false, Mode::kFlying);   // off: 10 ms
    score.add(0.05, Vec3(0, 0, 0.3), ref, 0.0, false, Mode::kFlying);   // 20 ms more
    score.add(0.06, Vec3(0, 0, 0.1), ref, 0.0, false, Mode::kLanding);  // down again
    sil::SimSummary s;
    s.completed = true;
    score.finish(Vec3::Zero(), s);
    DOUBLES_EQUAL(0.03, s.airborne_time_s, 1e-12);
    CHECK(s.completed);
    CHECK_FALSE(s.failed);
}

TEST(FlightSummary, ARunThatNeverLeftTheGroundFailed) {
    const Vec3 ground(0, 0, 0.1), ref(0.0, 0.0, 0.6);
    struct Case {
        Mode mode;
        const char* reason;
    };
    for (const Case& c : {Case{Mode::kDisarmed, "never took off: never reached flying mode"},
                          Case{Mode::kFlying, "never took off: flying mode, but never left"}}) {
        sil::FlightScore score(shortScenario());
        for (int k = 1; k <= 300; ++k) score.add(0.01 * k, ground, ref, 0.0, false, c.mode);
        sil::SimSummary s;
        s.completed = true;
        score.finish(Vec3::Zero(), s);
        CHECK(s.failed);
        CHECK_FALSE(s.completed);
        CHECK_TEXT(s.failed_reason.rfind(c.reason, 0) == 0, s.failed_reason.c_str());
        DOUBLES_EQUAL(0.0, s.airborne_time_s, 0.0);
    }
    // A crash stays a crash, not a failure.
    sil::FlightScore crashed(shortScenario());
    crashed.add(0.01, ground, ref, 0.0, false, Mode::kDisarmed);
    sil::SimSummary s;
    s.crashed = true;
    crashed.finish(Vec3::Zero(), s);
    CHECK_FALSE(s.failed);
    // No take-off asked for (no auto take-off, no takeoff event): staying on
    // the ground is what the scenario wanted.
    sil::FlightScore grounded(shortScenario("auto_takeoff = false\n"));
    grounded.add(0.01, ground, ref, 0.0, false, Mode::kDisarmed);
    sil::SimSummary g;
    g.completed = true;
    grounded.finish(Vec3::Zero(), g);
    CHECK(g.completed);
    CHECK_FALSE(g.failed);
    CHECK(sil::scenarioAsksForFlight(shortScenario()));
    CHECK_FALSE(sil::scenarioAsksForFlight(shortScenario("auto_takeoff = false\n")));
    CHECK(sil::scenarioAsksForFlight(
        shortScenario("auto_takeoff = false\n", "[[event]]\nt = 1.0\nkind = \"takeoff\"\n")));
}

TEST(FlightSummary, LockstepRunsAreJudged) {
    const BoardConfig board = loadBoardConfig(test::source("board/qdrone-pair-tuned.toml"));
    const sil::Scenario flown = shortScenario();
    sil::LockstepSim sim(board, flown, 1);
    const sil::SimSummary ok = sim.run(nullptr);
    CHECK(ok.completed);
    CHECK_FALSE(ok.failed);
    CHECK(ok.airborne_time_s > 2.0 && ok.airborne_time_s < 3.0);
    // Motion capture that never arrives: the leader never arms.
    sil::Scenario blind = shortScenario();
    blind.sim.mocap_latency = 10.0;  // the [sim] cap, longer than the 3 s flight
    sil::LockstepSim never(board, blind, 1);
    const sil::SimSummary failed = never.run(nullptr);
    CHECK_FALSE(failed.crashed);
    CHECK_FALSE(failed.completed);
    CHECK(failed.failed);
    STRCMP_EQUAL("never took off: never reached flying mode", failed.failed_reason.c_str());
}

TEST(FlightSummary, TheToolExitsThreeWhenTheRunFailed) {
    const std::string dir = "/tmp/rigidlift-summary-" + std::to_string(::getpid());
    const std::string file = dir + "-blind.toml";
    std::ofstream(file) << test::kShortScenario << "[sim]\nmocap_latency = 10.0\n";
    const auto r = test::runSim("--board " + test::source("board/qdrone-pair-tuned.toml") +
                                    " --scenario " + file + " --out " + dir + "-failed",
                                "summary-failed");
    std::remove(file.c_str());
    CHECK_EQUAL(3, r.status);
    CHECK_TEXT(r.err.find("short: failed: never took off") != std::string::npos, r.err.c_str());
    const std::string summary = test::slurp(dir + "-failed/summary.json");
    CHECK_TEXT(summary.find("\"failed_reason\": \"never took off") != std::string::npos,
               summary.c_str());
    CHECK_TEXT(summary.find("\"completed\": false") != std::string::npos, summary.c_str());
    CHECK_TEXT(summary.find("\"airborne_time_s\": 0.0") != std::string::npos, summary.c_str());
}
