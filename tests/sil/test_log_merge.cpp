// The live SIL's merge (rigidlift-sim --merge) on small hand-written logs:
// timing joined on CLOCK_MONOTONIC, truth from the nearest world row, the
// summary's figures worked out by hand, bad files named by file:line.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/record/csv_writer.hpp"
#include "firmware/sil/lockstep_sim.hpp"
#include "firmware/sil/log_merge.hpp"
#include "firmware/sil/scenario.hpp"
#include "sil/sim_run.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

// Setpoint at 3 ms: the error window holds only rows from t = 0.003 on;
// duration 5 ms: later flight rows are beyond the scenario.
const char* kScenario = R"(schema = 1
name = "merge"
duration = 0.005
seed = 1
[start]
position = [0.0, 0.0, 0.0]
yaw = 0.0
[[setpoint]]
t = 0.003
position = [0.0, 0.0, 0.6]
yaw = 0.0
shape = "minjerk"
)";

const char* kWorldHeader = "clock_ns,t,x,y,z,vx,vy,vz,roll,pitch,yaw,crashed\n";
// Four world steps, 2 ms apart (clock_ns), truth x growing 0.1 m a row.
const char* kWorldRows =
    "1000000000,0.001,1.0,2.0,3.0,0.1,0,0,0,0,0,0\n"
    "1002000000,0.003,1.1,2.0,3.0,0.1,0,0,0.1,0,0,0\n"
    "1004000000,0.005,1.2,2.0,3.0,0.1,0,0,0.3,0.4,0.5,0\n"
    "1006000000,0.007,1.3,2.0,3.0,0.1,0,0,0,0,0,0\n";

struct Files {
    std::string dir, world, flight, log;
};

Files files(const std::string& tag) {
    Files f;
    f.dir = "/tmp/rigidlift-merge-" + std::to_string(::getpid()) + "-" + tag;
    std::system(("mkdir -p " + f.dir).c_str());
    f.world = f.dir + "/world.csv";
    f.flight = f.dir + "/flight.csv";
    f.log = f.dir + "/log.csv";
    return f;
}

void write(const std::string& path, const std::string& text) {
    std::ofstream(path) << text;
}

// The leader's flight.csv: log.csv's columns, then clock_ns and a timing column.
struct Flight {
    std::vector<std::string> columns;
    std::string text;
    explicit Flight(const BoardConfig& board) : columns(sil::logColumns(board)) {
        columns.push_back("clock_ns");
        columns.push_back("tick_us_max");
        for (std::size_t k = 0; k < columns.size(); ++k) text += (k ? "," : "") + columns[k];
        text += "\n";
    }
    // Every column "0" (mode "flying", t and x..yaw the leader's own "9")
    // unless given.
    void row(const std::map<std::string, std::string>& values) {
        for (std::size_t k = 0; k < columns.size(); ++k) {
            const std::string& c = columns[k];
            std::string v = (k <= 9) ? "9" : (c == "mode" ? "flying" : "0");
            if (const auto it = values.find(c); it != values.end()) v = it->second;
            text += (k ? "," : "") + v;
        }
        text += "\n";
    }
};

std::vector<std::vector<std::string>> readCsv(const std::string& path) {
    std::vector<std::vector<std::string>> out;
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
        std::vector<std::string> fields;
        std::stringstream s(line);
        std::string f;
        while (std::getline(s, f, ',')) fields.push_back(f);
        out.push_back(fields);
    }
    return out;
}

std::string mergeError(const BoardConfig& board, const sil::Scenario& sc, const Files& f) {
    try {
        sil::mergeLogs(board, sc, f.world, f.flight, f.log);
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "<no error>";
}

}  // namespace

TEST_GROUP(LogMerge) {
    BoardConfig board;
    sil::Scenario scenario;
    void setup() override {
        board = loadBoardConfig(test::source("board/qdrone-pair.toml"));
        scenario = sil::parseScenario(kScenario, "merge.toml", test::idsOf(board));
    }
    // The flight of the hand-worked example.
    Flight example() {
        Flight fl(board);
        fl.row({{"clock_ns", "999000000"}});  // before the world started: skipped
        // 0.5 ms after world row 0: t = 0.001 + 0.25 * 0.002, truth of row 0.
        fl.row({{"clock_ns", "1000500000"},
                {"xd", "0.9"},
                {"yd", "2.0"},
                {"zd", "3.0"},
                {"sat_1", "1"},
                {"est_roll", "0.125"}});
        // 1.6 ms after row 1: t = 0.003 + 0.8 * 0.002, truth of row 2 (0.4 ms away).
        fl.row({{"clock_ns", "1003600000"}, {"xd", "1.0"}, {"yd", "2.0"}, {"zd", "2.5"}});
        fl.row({{"clock_ns", "1005000000"}});  // t = 0.006 > duration: skipped
        fl.row({{"clock_ns", "1008000000"}});  // after the world stopped: skipped
        return fl;
    }
};

TEST(LogMerge, JoinsOnTheMonotonicClockAndKeepsTheLockstepColumns) {
    const Files f = files("join");
    write(f.world, std::string(kWorldHeader) + kWorldRows);
    write(f.flight, example().text);
    const sil::MergeResult r = sil::mergeLogs(board, scenario, f.world, f.flight, f.log);
    CHECK_EQUAL(5, r.flight_rows);
    CHECK_EQUAL(3, r.skipped_rows);

    const auto rows = readCsv(f.log);
    const std::vector<std::string> columns = sil::logColumns(board);
    CHECK_EQUAL(3u, rows.size());
    CHECK(rows[0] == columns);
    auto at = [&](int row, const std::string& name) {
        const auto it = std::find(columns.begin(), columns.end(), name);
        return rows[row][it - columns.begin()];
    };
    CHECK_EQUAL(columns.size(), rows[1].size());
    DOUBLES_EQUAL(0.0015, std::stod(at(1, "t")), 1e-12);
    DOUBLES_EQUAL(1.0, std::stod(at(1, "x")), 0.0);  // the truth, not the leader's 9
    DOUBLES_EQUAL(0.1, std::stod(at(1, "vx")), 0.0);
    DOUBLES_EQUAL(0.0, std::stod(at(1, "roll")), 0.0);
    STRCMP_EQUAL("flying", at(1, "mode").c_str());
    STRCMP_EQUAL("0.125", at(1, "est_roll").c_str());  // passed through as written
    DOUBLES_EQUAL(0.0046, std::stod(at(2, "t")), 1e-12);
    DOUBLES_EQUAL(1.2, std::stod(at(2, "x")), 0.0);
    DOUBLES_EQUAL(0.3, std::stod(at(2, "roll")), 0.0);
    DOUBLES_EQUAL(0.4, std::stod(at(2, "pitch")), 0.0);
    DOUBLES_EQUAL(0.5, std::stod(at(2, "yaw")), 0.0);
}

TEST(LogMerge, SummaryFiguresWorkedByHand) {
    const Files f = files("summary");
    write(f.world, std::string(kWorldHeader) + kWorldRows);
    write(f.flight, example().text);
    const sil::SimSummary s = sil::mergeLogs(board, scenario, f.world, f.flight, f.log).summary;
    CHECK_FALSE(s.crashed);
    CHECK(s.completed);
    CHECK_EQUAL(2, s.rows);
    // Only the second row (t = 0.0046) is inside the window (t >= 0.003):
    // e = (1.2, 2.0, 3.0) - (1.0, 2.0, 2.5) = (0.2, 0, 0.5).
    DOUBLES_EQUAL(0.2, s.rms_error.x(), 1e-12);
    DOUBLES_EQUAL(0.0, s.rms_error.y(), 1e-12);
    DOUBLES_EQUAL(0.5, s.rms_error.z(), 1e-12);
    DOUBLES_EQUAL(0.2, s.max_error.x(), 1e-12);
    DOUBLES_EQUAL(0.5, s.max_error.z(), 1e-12);
    DOUBLES_EQUAL(0.2, s.final_error.x(), 1e-12);
    DOUBLES_EQUAL(0.5, s.final_error.z(), 1e-12);
    // Tilt of roll 0.3, pitch 0.4 (ZYX): cos(tilt) = R_zz = cos 0.3 cos 0.4
    // = 0.955336 * 0.921061 = 0.879923, tilt = acos(0.879923) = 0.495096 rad.
    DOUBLES_EQUAL(0.495096, s.max_tilt_rad, 1e-5);
    DOUBLES_EQUAL(0.5, s.saturated_fraction, 1e-12);  // sat_1 = 1 in one row of two
    DOUBLES_EQUAL(0.0046, s.sim_time_s, 1e-12);
    DOUBLES_EQUAL(0.0046, s.airborne_time_s, 1e-12);  // z = 3 m: off the ground from the start
    CHECK_FALSE(s.failed);
}

TEST(LogMerge, ATeamLeftOnTheGroundFailed) {
    const Files f = files("grounded");
    std::string world = kWorldRows;
    for (std::size_t at = 0; (at = world.find(",2.0,3.0,", at)) != std::string::npos;)
        world.replace(at, 9, ",2.0,0.0,");  // z = 0: resting at the start
    write(f.world, std::string(kWorldHeader) + world);
    Flight fl(board);
    fl.row({{"clock_ns", "1000500000"}, {"mode", "disarmed"}});
    fl.row({{"clock_ns", "1003600000"}, {"mode", "disarmed"}});
    write(f.flight, fl.text);
    const sil::SimSummary s = sil::mergeLogs(board, scenario, f.world, f.flight, f.log).summary;
    CHECK_FALSE(s.crashed);
    CHECK_FALSE(s.completed);
    CHECK(s.failed);
    STRCMP_EQUAL("never took off: never reached flying mode", s.failed_reason.c_str());
    DOUBLES_EQUAL(0.0, s.airborne_time_s, 0.0);
}

TEST(LogMerge, CrashedWhenTheWorldsLastRowSaysSo) {
    const Files f = files("crash");
    write(f.world, std::string(kWorldHeader) + kWorldRows +
                       "1008000000,0.009,1.3,2.0,3.0,0.1,0,0,0,0,0,1\n");
    write(f.flight, example().text);
    const sil::SimSummary s = sil::mergeLogs(board, scenario, f.world, f.flight, f.log).summary;
    CHECK(s.crashed);
    CHECK_FALSE(s.completed);
}

TEST(LogMerge, AWorldStoppedEarlyDidNotComplete) {
    const Files f = files("early");
    write(f.world, std::string(kWorldHeader) + kWorldRows);
    write(f.flight, example().text);
    scenario.duration = 1.0;  // the world's rows end at 7 ms
    const sil::SimSummary s = sil::mergeLogs(board, scenario, f.world, f.flight, f.log).summary;
    CHECK_FALSE(s.crashed);
    CHECK_FALSE(s.completed);
}

TEST(LogMerge, BadFilesAreNamedWithLineAndReason) {
    const Files f = files("bad");
    write(f.flight, example().text);
    write(f.world, "clock_ns,t,x,y,z,vx,vy,vz,roll,yaw,crashed\n1,0.001,0,0,0,0,0,0,0,0,0\n");
    std::string e = mergeError(board, scenario, f);
    CHECK_TEXT(e.find(f.world + ":1:1: pitch: missing column") != std::string::npos, e.c_str());

    // A short row before the last is an error (only the last line may be torn).
    write(f.world, std::string(kWorldHeader) + "1000000000,0.001,1.0,2.0\n" + kWorldRows);
    e = mergeError(board, scenario, f);
    CHECK_TEXT(e.find(f.world + ":2:1: row has 4 fields, the header 12") != std::string::npos,
               e.c_str());

    write(f.world, std::string(kWorldHeader) + "1000000000,0.001,1.0,2.0,3.0,0,0,0,0,0,0,2\n");
    e = mergeError(board, scenario, f);
    CHECK_TEXT(e.find(f.world + ":2:") != std::string::npos && e.find("crashed") != e.npos,
               e.c_str());

    write(f.world, std::string(kWorldHeader) + kWorldRows);
    Flight fl(board);
    fl.row({{"clock_ns", "1000500000"}, {"xd", "abc"}});
    write(f.flight, fl.text);
    e = mergeError(board, scenario, f);
    CHECK_TEXT(e.find(f.flight + ":2:") != std::string::npos &&
                   e.find("xd: 'abc' is not a finite number") != e.npos,
               e.c_str());

    std::string swapped = example().text;
    swapped.replace(swapped.find("xd,yd"), 5, "yd,xd");
    write(f.flight, swapped);
    e = mergeError(board, scenario, f);
    CHECK_TEXT(e.find("column 11 is 'yd', log.csv has 'xd'") != std::string::npos, e.c_str());

    std::string no_clock = example().text;
    no_clock.replace(no_clock.find("clock_ns"), 8, "clock_xx");
    write(f.flight, no_clock);
    e = mergeError(board, scenario, f);
    CHECK_TEXT(e.find("clock_ns: missing column") != std::string::npos, e.c_str());
}

TEST(LogMerge, TheToolExitsTwoOnBadInput) {
    const Files f = files("tool");
    write(f.world, std::string(kWorldHeader) + "1000000000,0.001,1.0,2.0\n" + kWorldRows);
    write(f.flight, example().text);
    write(f.dir + "/merge.toml", kScenario);
    const test::ProcessResult r = test::runSim(
        "--merge --board " + test::source("board/qdrone-pair.toml") + " --scenario " + f.dir +
            "/merge.toml --world-log " + f.world + " --flight-log " + f.flight + " --out " + f.dir,
        "merge-tool");
    CHECK_EQUAL(2, r.status);
    CHECK_TEXT(r.err.find(f.world + ":2:1:") != std::string::npos, r.err.c_str());
}

// A lockstep run's log.csv turned into the two live files (world.csv: its
// truth columns on a clock; flight.csv: the log itself plus clock_ns and a
// timing column) must merge back into the same log and the same figures, to
// the log's 7 significant digits: the two summaries mean the same thing.
TEST(LogMerge, MergingALockstepRunReproducesItsLogAndSummary) {
    const sil::Scenario takeoff = sil::parseScenario(R"(schema = 1
name = "takeoff"
duration = 6.0
seed = 5
[start]
position = [0.0, 0.0, 0.0]
yaw = 0.0
[[setpoint]]
t = 4.0
position = [0.1, -0.1, 0.4]
yaw = 0.0
shape = "minjerk"
)",
                                                     "takeoff.toml", test::idsOf(board));
    const Files f = files("lockstep");
    const std::string lockstep_log = f.dir + "/lockstep.csv";
    sil::SimSummary lockstep;
    {
        CsvWriter log(lockstep_log);
        sil::LockstepSim sim(board, takeoff, takeoff.seed);
        sil::LockstepSim::writeHeader(log, board);
        lockstep = sim.run(&log);
        CHECK(log.close());
    }
    const auto rows = readCsv(lockstep_log);
    std::string world = kWorldHeader, flight;
    for (std::size_t k = 0; k < rows[0].size(); ++k) flight += rows[0][k] + ",";
    flight += "clock_ns,tick_us\n";
    for (std::size_t r = 1; r < rows.size(); ++r) {
        const long long clock = 7'000'000'000LL + std::llround(std::stod(rows[r][0]) * 1e9);
        world += std::to_string(clock);
        for (int k = 0; k < 10; ++k) world += "," + rows[r][k];
        world += ",0\n";
        for (const std::string& v : rows[r]) flight += v + ",";
        flight += std::to_string(clock) + ",3\n";
    }
    write(f.world, world);
    write(f.flight, flight);
    const sil::SimSummary merged = sil::mergeLogs(board, takeoff, f.world, f.flight, f.log).summary;

    STRCMP_EQUAL(test::slurp(lockstep_log).c_str(), test::slurp(f.log).c_str());
    CHECK_FALSE(lockstep.crashed);
    CHECK_FALSE(merged.crashed);
    CHECK_EQUAL(lockstep.rows, merged.rows);
    // Positions of about 1 m logged to 7 digits: each error is off by < 1e-6 m.
    for (int k = 0; k < 3; ++k) {
        DOUBLES_EQUAL(lockstep.rms_error(k), merged.rms_error(k), 1e-6);
        DOUBLES_EQUAL(lockstep.max_error(k), merged.max_error(k), 1e-6);
        DOUBLES_EQUAL(lockstep.final_error(k), merged.final_error(k), 1e-6);
    }
    CHECK(lockstep.max_error.maxCoeff() > 0.01);  // the reference moved: not all zeros
    DOUBLES_EQUAL(lockstep.max_tilt_rad, merged.max_tilt_rad, 1e-6);
    DOUBLES_EQUAL(lockstep.saturated_fraction, merged.saturated_fraction, 0.0);
    DOUBLES_EQUAL(lockstep.sim_time_s, merged.sim_time_s, 1e-6);
    DOUBLES_EQUAL(lockstep.airborne_time_s, merged.airborne_time_s, 1e-6);
    CHECK(lockstep.airborne_time_s > 1.0);
}

// A flight log cut short (SIGKILL mid-row, the writer's buffer reaching the
// disk part-way): the rows up to the last newline merge, the torn tail is
// dropped rather than taken for a bad row.
TEST(LogMerge, ATornLastLineIsDropped) {
    const Files f = files("torn");
    write(f.world, std::string(kWorldHeader) + kWorldRows);
    write(f.flight, example().text + "1003700000,9,9,9");
    const sil::MergeResult r = sil::mergeLogs(board, scenario, f.world, f.flight, f.log);
    CHECK_EQUAL(5, r.flight_rows);
    CHECK_EQUAL(3u, readCsv(f.log).size());  // header and the same two rows as above
}

// The same with the newline written but fields lost (the last line has another
// field count than the header's): dropped and said so, where the same row
// before the last is an error (BadFilesAreNamedWithLineAndReason). One torn
// line at most: a short row followed by an unterminated one is an error.
TEST(LogMerge, ALastLineWithAnotherFieldCountIsDropped) {
    const Files f = files("torn-fields");
    write(f.world, std::string(kWorldHeader) + kWorldRows + "1008000000,0.009,1.4\n");
    write(f.flight, example().text + "1003700000,9,9,9\n");
    const sil::MergeResult r = sil::mergeLogs(board, scenario, f.world, f.flight, f.log);
    CHECK_EQUAL(5, r.flight_rows);
    CHECK_EQUAL(3u, readCsv(f.log).size());

    write(f.flight, example().text + "1003700000,9,9,9\n1003800000,9");
    const std::string e = mergeError(board, scenario, f);
    CHECK_TEXT(e.find(f.flight + ":7:1: row has 4 fields") != std::string::npos, e.c_str());
}
