// The live multi-process SIL under the test build (ASan + UBSan, a shared
// 2-core machine): what must hold whatever the load. Each flight is real
// processes over real UDP on loopback in real time; the figures of merit
// (tracking) are measured on the release build by `scripts/sil --live`.
#include <fcntl.h>

#include <cmath>
#include <fstream>
#include <string>

#include "firmware/config/board_config.hpp"
#include "firmware/runtime/flight_runtime.hpp"
#include "live_team.hpp"
#include "pty_terminal.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using test::Csv;

namespace {

const char* kBoard = "board/qdrone-pair-tuned.toml";
const char* kScenario = "board/scenarios/live-hover.toml";
constexpr int kFailFollowers = 1 << 3;  // firmware/modes.hpp FailureBits

std::string dirFor(const char* tag) {
    return "/tmp/rigidlift-live-" + std::to_string(::getpid()) + "-" + tag;
}

firmware::BoardConfig board() {
    return firmware::loadBoardConfig(test::source(kBoard));
}

// First row index at or after clock `from_ns` whose mode is `mode`, or -1.
long firstRowWithMode(const Csv& log, long long from_ns, const std::string& mode) {
    for (std::size_t r = 0; r < log.rows.size(); ++r) {
        if (static_cast<long long>(log.num(r, "clock_ns")) >= from_ns &&
            log.text(r, "mode") == mode)
            return static_cast<long>(r);
    }
    return -1;
}

long long clockAt(const Csv& log, long row) {
    return static_cast<long long>(log.num(static_cast<std::size_t>(row), "clock_ns"));
}

void checkNoRealtimeAllocations(test::Process& p, const char* who) {
    const std::string out = p.output();
    CHECK_TEXT(out.find("rt-alloc-trap: 0 heap allocation(s) on the real-time thread") !=
                   std::string::npos,
               (std::string(who) + ": " + out).c_str());
}

}  // namespace

TEST_GROUP(LiveFlights){};

// Two rigidlift-fw processes take off, hover and land; both real-time
// threads allocate nothing in the whole flight, the leader's included while
// its console changes two gains in the hover (issue 13).
TEST(LiveFlights, TwoVehicleHoverReachesFlyingAndLands) {
    const std::string dir = dirFor("hover");
    test::LiveTeam team(test::source(kBoard), test::source(kScenario), {1, 2}, 30000, dir);
    team.startAll(true);
    {
        test::Terminal console(team.leaderConsole());
        CHECK(console.ok());
        CHECK(console.sync());
        // In the hover (the take-off ramp ends at 4 s of the ground station's clock).
        while (test::monotonicNs() < team.groundStationStartedNs() + 7'000'000'000LL)
            test::sleepSeconds(0.05);
        const std::string set = console.ask("set control.kp 7 5.56 35 control.k_r 9");
        CHECK_TEXT(set.rfind("OK revision 2", 0) == 0, set.c_str());
        const std::string status = console.ask("status");
        CHECK_TEXT(status.find("mode flying") != std::string::npos, status.c_str());
        CHECK_TEXT(status.find("parameters: revision 2") != std::string::npos, status.c_str());
    }
    const int gcs = team.groundStation().wait(16.0 + 10.0);
    CHECK_EQUAL_TEXT(0, gcs, team.groundStation().output().c_str());
    // The change reached the ground station in the telemetry (ParamChanged).
    const std::string gcs_out = team.groundStation().output();
    CHECK_TEXT(
        gcs_out.find("param control.k_r 10 -> 9 at tick ") != std::string::npos &&
            gcs_out.find("param control.kp 6.9 5.56 35 -> 7 5.56 35 at tick ") != std::string::npos,
        gcs_out.c_str());
    team.stopAll();
    LONGS_EQUAL_TEXT(0, team.vehicle(0).status(), team.vehicle(0).output().c_str());
    LONGS_EQUAL_TEXT(0, team.vehicle(1).status(), team.vehicle(1).output().c_str());
    checkNoRealtimeAllocations(team.vehicle(0), "leader");
    checkNoRealtimeAllocations(team.vehicle(1), "follower");

    const Csv log = test::readCsv(team.vehicleDir(1) + "/flight.csv");
    CHECK(log.complete);
    LONGS_EQUAL(0, log.bad_rows);
    const long flying = firstRowWithMode(log, 0, "flying");
    CHECK_TEXT(flying >= 0, "never reached flying");
    const long landing = firstRowWithMode(log, clockAt(log, flying), "landing");
    CHECK_TEXT(landing >= 0, "never landed");
    const long disarmed = firstRowWithMode(log, clockAt(log, landing), "disarmed");
    CHECK_TEXT(disarmed >= 0, "not disarmed after the landing");

    // Tracking within a coarse bound while hovering (the take-off's min-jerk
    // ends at 4 s of the ground station's clock; the land event comes at 10 s):
    // the leader's motion capture of C against the reference, from 2 s after
    // the take-off ramp to the landing. 10 cm: five times the lockstep hover's
    // 9 mm bound would be 4.5 cm; twice that covers a loaded machine's jitter.
    const long long hover_from = team.groundStationStartedNs() + 6'000'000'000LL;
    double worst = 0.0;
    int rows = 0;
    for (long r = flying; r < landing; ++r) {
        if (clockAt(log, r) < hover_from) continue;
        for (const char* a : {"x", "y", "z"}) {
            worst = std::max(worst,
                             std::abs(log.num(static_cast<std::size_t>(r), a) -
                                      log.num(static_cast<std::size_t>(r), std::string(a) + "d")));
        }
        ++rows;
    }
    CHECK_TEXT(rows > 200, std::to_string(rows).c_str());  // > 2 s of hover at 100 Hz
    CHECK_TEXT(worst < 0.10, std::to_string(worst).c_str());

    // The follower's bus, written by its process from the 1 kHz thread's ring
    // (candump -l): its RawCommand (data type 1030 from node 100: id
    // 0x07040664) once a tick while the process ran, none dropped.
    {
        std::ifstream can(team.vehicleDir(2) + "/can-2.log");
        CHECK_TEXT(can.good(), "no can-2.log");
        std::string line;
        double first = -1.0, last_t = -1.0;
        long raw = 0;
        while (std::getline(can, line)) {
            if (line.find(" can0 07040664#") == std::string::npos) continue;
            const double t = std::stod(line.substr(1, line.find(')') - 1));
            if (first < 0) first = t;
            last_t = t;
            ++raw;
        }
        // One RawCommand a tick: as many as the ticks the process reports
        // (skipped deadlines skip a tick and its RawCommand alike), plus the
        // runtime's motors-off writes on the way out.
        const std::string& out = team.vehicle(1).output();
        const auto at = out.rfind(" ticks, ");
        CHECK_TEXT(at != std::string::npos, out.c_str());
        const long ticks = std::stol(out.substr(out.rfind(' ', at - 1) + 1));
        CHECK_TEXT(
            raw == ticks + firmware::runtime::kExitMotorWrites,
            (std::to_string(raw) + " RawCommands, " + std::to_string(ticks) + " ticks").c_str());
        CHECK_TEXT(raw > 10000 && last_t - first > 10.0, std::to_string(raw).c_str());
        CHECK_TEXT(team.vehicle(1).output().find("CAN log frames dropped") == std::string::npos,
                   team.vehicle(1).output().c_str());
    }

    // The world's truth: the team ended on the ground, not crashed.
    const Csv world = test::readCsv(dir + "/world.csv");
    CHECK(world.rows.size() > 1000);
    const std::size_t last = world.rows.size() - 1;
    CHECK(world.num(last, "crashed") == 0.0);
    CHECK_TEXT(world.num(last, "z") < 0.05, std::to_string(world.num(last, "z")).c_str());
}

// Killing the follower's process mid-flight: the leader no longer hears it
// and goes to failsafe (firmware/leader.hpp) within timeouts.follower.
TEST(LiveFlights, FollowerProcessKilledBringsTheLeaderToFailsafe) {
    const firmware::BoardConfig b = board();
    const std::string dir = dirFor("kill");
    test::LiveTeam team(test::source(kBoard), test::source(kScenario), {1, 2}, 31000, dir);
    team.startAll();
    test::sleepSeconds(7.0);  // airborne, hovering
    const long long killed_at = test::monotonicNs();
    team.vehicle(1).signal(SIGKILL);
    test::sleepSeconds(2.0);
    team.stopAll();
    const Csv log = test::readCsv(team.vehicleDir(1) + "/flight.csv");
    const long before = firstRowWithMode(log, killed_at - 20'000'000, "flying");
    CHECK_TEXT(before >= 0 && clockAt(log, before) <= killed_at, "was not flying when killed");
    const long failsafe = firstRowWithMode(log, killed_at, "failsafe");
    CHECK_TEXT(failsafe >= 0, "the leader never went to failsafe");
    CHECK(static_cast<int>(log.num(static_cast<std::size_t>(failsafe), "failures")) &
          kFailFollowers);
    // The follower is "lost" timeouts.follower after its last health message
    // (sent at 100 Hz, so up to 10 ms before the kill), judged at the next
    // 100 Hz mode update (10 ms) and logged in the row after it (10 ms);
    // 50 ms more for a loaded machine's scheduling.
    const double delay = 1e-9 * static_cast<double>(clockAt(log, failsafe) - killed_at);
    CHECK_TEXT(delay <= b.timeouts.follower + 0.03 + 0.05, std::to_string(delay).c_str());
    CHECK_TEXT(delay >= b.timeouts.follower - 0.01 - 0.001, std::to_string(delay).c_str());
    LONGS_EQUAL_TEXT(0, team.vehicle(0).status(), team.vehicle(0).output().c_str());
}

// SIGTERM in flight: the leader lands first, then exits 0 once disarmed.
TEST(LiveFlights, SigtermInFlightLandsThenExits) {
    const firmware::BoardConfig b = board();
    const std::string dir = dirFor("term");
    test::LiveTeam team(test::source(kBoard), test::source(kScenario), {1, 2}, 32000, dir);
    team.startAll();
    test::sleepSeconds(7.0);
    const long long signalled = test::monotonicNs();
    team.vehicle(0).signal(SIGTERM);
    // A descent from 0.6 m at land_speed, plus 1 s on the ground to be judged
    // landed, well inside shutdown_landing.
    const int status = team.vehicle(0).wait(b.timeouts.shutdown_landing + 2.0);
    const double exited = 1e-9 * static_cast<double>(test::monotonicNs() - signalled);
    CHECK_EQUAL_TEXT(0, status, team.vehicle(0).output().c_str());
    CHECK_TEXT(team.vehicle(0).output().find("landing before exit") != std::string::npos,
               team.vehicle(0).output().c_str());
    CHECK_TEXT(exited < b.timeouts.shutdown_landing, std::to_string(exited).c_str());
    team.stopAll();
    const Csv log = test::readCsv(team.vehicleDir(1) + "/flight.csv");
    CHECK(log.complete);
    const long landing = firstRowWithMode(log, signalled, "landing");
    CHECK_TEXT(landing >= 0, "did not land");
    // The signal is taken within 0.1 s (sigtimedwait's period), acted on at
    // the next 100 Hz slot, logged in the next row.
    CHECK(1e-9 * static_cast<double>(clockAt(log, landing) - signalled) < 0.1 + 0.03 + 0.05);
    CHECK(firstRowWithMode(log, clockAt(log, landing), "disarmed") >= 0);
    // Truth: on the ground, in one piece, when the leader stopped.
    const Csv world = test::readCsv(dir + "/world.csv");
    CHECK(world.rows.size() > 0);
    CHECK(world.num(world.rows.size() - 1, "crashed") == 0.0);
    const long long exit_ns = signalled + static_cast<long long>(exited * 1e9);
    bool seen = false;
    for (std::size_t r = 0; r < world.rows.size() && !seen; ++r) {
        if (static_cast<long long>(world.num(r, "clock_ns")) >= exit_ns) {
            CHECK_TEXT(world.num(r, "z") < 0.05, std::to_string(world.num(r, "z")).c_str());
            seen = true;
        }
    }
    CHECK_TEXT(seen, "the world stopped before the leader exited");
}

// SIGTERM while disarmed exits at once; SIGKILL leaves a readable log up to
// the last once-a-second flush. The leader runs alone (no world: disarmed).
TEST(LiveFlights, DisarmedSigtermExitsAtOnceAndSigkillLeavesAReadableLog) {
    const std::string dir = dirFor("log");
    std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
    {
        test::Process leader({test::binary("rigidlift-fw"), "--board", test::source(kBoard),
                              "--vehicle", "1", "--hal", "host", "--world", "127.0.0.1:33000",
                              "--key-file", test::sharedKeyFile(), "--log", dir + "/a"},
                             dir + "/a.out");
        test::sleepSeconds(1.0);
        const long long t0 = test::monotonicNs();
        leader.signal(SIGTERM);
        CHECK_EQUAL_TEXT(0, leader.wait(5.0), leader.output().c_str());
        // sigtimedwait's 0.1 s period, then the 50 ms the leader keeps telling its followers.
        CHECK(1e-9 * static_cast<double>(test::monotonicNs() - t0) < 0.5);
        // Nothing lost on the way out: a flight row every 10th tick from the
        // first, an attitude row every tick (the tick count is the runtime's report).
        const std::string out = leader.output();
        const auto at = out.find(" ticks, ");
        CHECK_TEXT(at != std::string::npos, out.c_str());
        const long ticks = std::strtol(out.c_str() + out.rfind(' ', at - 1) + 1, nullptr, 10);
        CHECK(ticks > 500);
        const Csv flight = test::readCsv(dir + "/a/flight.csv");
        const Csv attitude = test::readCsv(dir + "/a/attitude.csv");
        CHECK(flight.complete && attitude.complete);
        LONGS_EQUAL((ticks + 9) / 10, static_cast<long>(flight.rows.size()));
        LONGS_EQUAL(ticks, static_cast<long>(attitude.rows.size()));
    }
    {
        test::Process leader({test::binary("rigidlift-fw"), "--board", test::source(kBoard),
                              "--vehicle", "1", "--hal", "host", "--world", "127.0.0.1:33000",
                              "--key-file", test::sharedKeyFile(), "--log", dir + "/b"},
                             dir + "/b.out");
        test::sleepSeconds(3.5);
        leader.signal(SIGKILL);
        LONGS_EQUAL(128 + SIGKILL, leader.wait(5.0));
        const Csv flight = test::readCsv(dir + "/b/flight.csv");
        const Csv attitude = test::readCsv(dir + "/b/attitude.csv");
        // Every complete row parses; at least the 2 s up to the flush before
        // the kill are there (a flush each second since the start, 3.5 s run).
        LONGS_EQUAL(0, flight.bad_rows);
        LONGS_EQUAL(0, attitude.bad_rows);
        CHECK_TEXT(flight.rows.size() >= 200, std::to_string(flight.rows.size()).c_str());
        CHECK_TEXT(attitude.rows.size() >= 2000, std::to_string(attitude.rows.size()).c_str());
        CHECK(flight.col("clock_ns") > 0 && flight.col("lateness_max_us") > 0);
    }
    std::system(("rm -rf " + dir).c_str());
}
