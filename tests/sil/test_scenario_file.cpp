// Scenario files: what loads, and every bad input rejected with file, key and reason,
// by the parser and by rigidlift-sim (exit status 2). The operator's reading
// (firmware/scenario, what rigidlift-gcs links) gives the same scenario but for
// the world's [sim] table, which it leaves to the simulator.
#include <cstdio>
#include <filesystem>
#include <string>

#include "base/time.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/scenario/scenario.hpp"
#include "firmware/sil/sim_overrides.hpp"
#include "sim_run.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

const char* kScenario = R"(schema = 1
name = "unit"
duration = 10.0
seed = 3
[start]
position = [0.0, 0.0, 0.0]
yaw = 0.0
[[setpoint]]
t = 4.0
position = [0.0, 0.0, 0.6]
yaw = 0.0
shape = "minjerk"
[sim]
motor_time_constant = 0.03
follower_latency = 0.005
[[disturbance]]
from = 5.0
to = 6.0
force = [0.5, 0.0, 0.0]
[[event]]
t = 7.0
kind = "follower_link_loss"
duration = 0.5
vehicle = 2
)";

std::string with(const std::string& from, const std::string& to) {
    std::string s = kScenario;
    const auto at = s.find(from);
    if (at == std::string::npos) return "<<test bug: '" + from + "' not found>>";
    return s.replace(at, from.size(), to);
}

std::string errorOf(const std::string& text) {
    try {
        sil::parseScenario(text, "unit.toml", {1, 2});
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "";
}

void expectRejected(const std::string& text, const std::string& key, const std::string& reason) {
    const std::string m = errorOf(text);
    CHECK_TEXT(m.rfind("unit.toml:", 0) == 0, m.c_str());
    CHECK_TEXT(m.find(" " + key + ": ") != std::string::npos, m.c_str());
    CHECK_TEXT(m.find(reason) != std::string::npos, m.c_str());
}

}  // namespace

TEST_GROUP(ScenarioFile){};

TEST(ScenarioFile, LoadsEveryPart) {
    const sil::Scenario s = sil::parseScenario(kScenario, "unit.toml", {1, 2});
    STRCMP_EQUAL("unit", s.name.c_str());
    DOUBLES_EQUAL(10.0, s.duration, 0.0);
    CHECK_EQUAL(3u, s.seed);
    CHECK_EQUAL(1u, s.setpoints.size());
    CHECK(s.setpoints[0].shape == control::SetpointShape::kMinJerk);
    DOUBLES_EQUAL(0.03, s.sim.motor_time_constant, 0.0);
    DOUBLES_EQUAL(0.005, s.sim.follower_latency, 0.0);
    DOUBLES_EQUAL(0.002, hal::host::SimParams{}.follower_latency, 0.0);  // the issue's default
    DOUBLES_EQUAL(0.5, s.disturbances[0].force.x(), 0.0);
    CHECK(s.events[0].kind == sil::EventKind::kFollowerLinkLoss);
    CHECK_EQUAL(2, s.events[0].vehicle);
}

TEST(ScenarioFile, BadInputsNameTheKey) {
    expectRejected(with("seed = 3", "seed = 3\ncolour = 1"), "colour", "unknown key");
    expectRejected(with("motor_time_constant = 0.03", "motor_time_konstant = 0.03"),
                   "sim.motor_time_konstant", "unknown key");
    expectRejected(with("follower_latency = 0.005", "follower_latency = -0.005"),
                   "sim.follower_latency", "must be in [0, 10] (got -0.005)");
    expectRejected(with("duration = 10.0", "duration = 0.0"), "duration", "must be in (0, 86400]");
    expectRejected(with("shape = \"minjerk\"", "shape = \"cubic\""), "setpoint[1].shape",
                   "must be one of \"step\", \"linear\", \"minjerk\"");
    expectRejected(with("t = 4.0", "t = 0.0"), "setpoint[1].t", "setpoint times must increase");
    expectRejected(with("kind = \"follower_link_loss\"", "kind = \"meteor\""), "event[1].kind",
                   "must be one of");
    expectRejected(with("vehicle = 2", "vehicle = 9"), "event[1].vehicle",
                   "no vehicle with id 9 in the board file");
    expectRejected(with("duration = 0.5\n", ""), "event[1].duration", "missing required key");
    expectRejected(with("to = 6.0", "to = 4.0"), "disturbance[1].to", "must be after `from`");
    expectRejected(with("position = [0.0, 0.0, 0.6]", "position = [0.0, 0.6]"),
                   "setpoint[1].position", "expected an array of 3 numbers, got 2 elements");
    expectRejected(with("yaw = 0.0\n[[setpoint]]", "yaw = nan\n[[setpoint]]"), "start.yaw",
                   "must be finite");
    expectRejected(with("schema = 1", "schema = 5"), "schema", "unsupported schema 5");
}

TEST(ScenarioFile, RotorFaultsTakeARotorAndTheWeakRotorAScale) {
    const std::string rotor = "kind = \"rotor_thrust\"\nduration = 0.5\nvehicle = 2\nrotor = 4\n";
    const sil::Scenario s =
        sil::parseScenario(with("kind = \"follower_link_loss\"\nduration = 0.5\nvehicle = 2\n",
                                rotor + "scale = 0.5\n"),
                           "unit.toml", {1, 2});
    LONGS_EQUAL(1, static_cast<long>(s.events.size()));
    CHECK(s.events[0].kind == sil::EventKind::kRotorThrust);
    LONGS_EQUAL(3, s.events[0].rotor);  // rotor 4 of the file, 0-based
    DOUBLES_EQUAL(0.5, s.events[0].scale, 0.0);
    LONGS_EQUAL(2, s.events[0].vehicle);
    const std::string link = "kind = \"follower_link_loss\"\nduration = 0.5\nvehicle = 2\n";
    expectRejected(with(link, rotor), "event[1].scale", "missing required key");
    expectRejected(with(link, rotor + "scale = 1.5\n"), "event[1].scale", "must be in [0, 1]");
    expectRejected(with(link, "kind = \"esc_silent\"\nduration = 1\nvehicle = 2\nrotor = 5\n"),
                   "event[1].rotor", "must be in [1, 4] (got 5)");
    expectRejected(with(link, "kind = \"esc_silent\"\nduration = 1\nvehicle = 2\n"),
                   "event[1].rotor", "missing required key");
    expectRejected(with(link,
                        "kind = \"esc_silent\"\nduration = 1\nvehicle = 2\nrotor = 1\n"
                        "scale = 0.5\n"),
                   "event[1].scale", "takes no scale");
    expectRejected(with(link, "kind = \"imu_stuck\"\nduration = 1\nvehicle = 2\nrotor = 1\n"),
                   "event[1].rotor", "concerns no single rotor");
    expectRejected(with(link, "kind = \"imu_stuck\"\nvehicle = 2\n"), "event[1].duration",
                   "missing required key");
}

TEST(ScenarioFile, SimulatorExitsTwoOnABadScenario) {
    const std::string path = "/tmp/rigidlift-bad-scenario-" + std::to_string(::getpid()) + ".toml";
    {
        std::ofstream f(path);
        f << with("kind = \"follower_link_loss\"", "kind = \"meteor\"");
    }
    const auto r =
        test::runSim("--board " + test::source("board/qdrone-pair.toml") + " --scenario " + path +
                         " --out /tmp/rigidlift-bad-scenario-out",
                     "bad");
    std::remove(path.c_str());
    CHECK_EQUAL(2, r.status);
    CHECK_TEXT(r.err.find(path + ":") != std::string::npos, r.err.c_str());
    CHECK_TEXT(r.err.find("event[1].kind: must be one of") != std::string::npos, r.err.c_str());
    const auto missing = test::runSim("--board " + test::source("board/qdrone-pair.toml") +
                                          " --scenario /nonexistent.toml --out /tmp/x",
                                      "missing");
    CHECK_EQUAL(2, missing.status);
    CHECK_TEXT(missing.err.find("/nonexistent.toml: cannot open file") != std::string::npos,
               missing.err.c_str());
}

TEST(ScenarioFile, ReadmeNamesEverySimKeyAndEventKind) {
    const std::string readme = test::slurp(test::source("README.md"));
    for (const sil::SimParamSpec& p : sil::simParameterTable()) {
        CHECK_TEXT(readme.find(std::string("`") + p.key + "`") != std::string::npos, p.key);
    }
    for (const char* kind :
         {"arm", "takeoff", "land", "disarm", "kill", "mocap_dropout", "follower_link_loss",
          "ground_link_loss", "imu_fault", "imu_stuck", "esc_silent", "rotor_thrust"}) {
        CHECK_TEXT(readme.find(std::string("`") + kind + "`") != std::string::npos, kind);
    }
}

namespace {

void expectSameVec(const control::Vec3& a, const control::Vec3& b, const std::string& what) {
    for (int k = 0; k < 3; ++k) DOUBLES_EQUAL_TEXT(a(k), b(k), 0.0, what.c_str());
}

// Every part the two readings share, field by field.
void expectSameScenario(const sil::Scenario& a, const scenario::Scenario& b) {
    const std::string& f = a.file;
    STRCMP_EQUAL_TEXT(a.name.c_str(), b.name.c_str(), f.c_str());
    DOUBLES_EQUAL_TEXT(a.duration, b.duration, 0.0, f.c_str());
    CHECK_EQUAL_TEXT(a.seed, b.seed, f.c_str());
    CHECK_EQUAL_TEXT(a.auto_takeoff, b.auto_takeoff, f.c_str());
    expectSameVec(a.start_position, b.start_position, f);
    DOUBLES_EQUAL_TEXT(a.start_yaw, b.start_yaw, 0.0, f.c_str());
    CHECK_EQUAL_TEXT(a.setpoints.size(), b.setpoints.size(), f.c_str());
    for (std::size_t k = 0; k < a.setpoints.size() && k < b.setpoints.size(); ++k) {
        DOUBLES_EQUAL_TEXT(a.setpoints[k].t, b.setpoints[k].t, 0.0, f.c_str());
        expectSameVec(a.setpoints[k].position, b.setpoints[k].position, f);
        DOUBLES_EQUAL_TEXT(a.setpoints[k].yaw, b.setpoints[k].yaw, 0.0, f.c_str());
        CHECK_TEXT(a.setpoints[k].shape == b.setpoints[k].shape, f.c_str());
    }
    CHECK_EQUAL_TEXT(a.events.size(), b.events.size(), f.c_str());
    for (std::size_t k = 0; k < a.events.size() && k < b.events.size(); ++k) {
        DOUBLES_EQUAL_TEXT(a.events[k].t, b.events[k].t, 0.0, f.c_str());
        CHECK_TEXT(a.events[k].kind == b.events[k].kind, f.c_str());
        DOUBLES_EQUAL_TEXT(a.events[k].duration, b.events[k].duration, 0.0, f.c_str());
        CHECK_EQUAL_TEXT(a.events[k].vehicle, b.events[k].vehicle, f.c_str());
        CHECK_EQUAL_TEXT(a.events[k].rotor, b.events[k].rotor, f.c_str());
        DOUBLES_EQUAL_TEXT(a.events[k].scale, b.events[k].scale, 0.0, f.c_str());
    }
    CHECK_EQUAL_TEXT(a.disturbances.size(), b.disturbances.size(), f.c_str());
    for (std::size_t k = 0; k < a.disturbances.size() && k < b.disturbances.size(); ++k) {
        DOUBLES_EQUAL_TEXT(a.disturbances[k].from, b.disturbances[k].from, 0.0, f.c_str());
        DOUBLES_EQUAL_TEXT(a.disturbances[k].to, b.disturbances[k].to, 0.0, f.c_str());
        expectSameVec(a.disturbances[k].force, b.disturbances[k].force, f);
        expectSameVec(a.disturbances[k].torque, b.disturbances[k].torque, f);
    }
}

}  // namespace

TEST(ScenarioFile, TheOperatorReadsEveryShippedScenarioAsTheSimulatorDoes) {
    const BoardConfig board = loadBoardConfig(test::source("board/quad-4.toml"));
    int files = 0;
    for (const auto& entry : std::filesystem::directory_iterator(test::source("board/scenarios"))) {
        const std::string path = entry.path().string();
        expectSameScenario(sil::loadScenario(path, test::idsOf(board)),
                           scenario::loadScenario(path, test::idsOf(board)));
        ++files;
    }
    CHECK(files >= 11);  // README, board files: the shipped scenarios
    // And the fault suite's (tests/faults/, docs/faults.md).
    int faults = 0;
    for (const auto& entry : std::filesystem::directory_iterator(test::source("tests/faults"))) {
        const std::string path = entry.path().string();
        if (entry.path().extension() != ".toml") continue;
        expectSameScenario(sil::loadScenario(path, test::idsOf(board)),
                           scenario::loadScenario(path, test::idsOf(board)));
        ++faults;
    }
    CHECK(faults >= 12);
    expectSameScenario(sil::parseScenario(kScenario, "unit.toml", {1, 2}),
                       scenario::parseScenario(kScenario, "unit.toml", {1, 2}));
}

TEST(ScenarioFile, TheOperatorLeavesTheSimTableToTheSimulator) {
    // A [sim] key only the world knows, wrong here: the simulator rejects it,
    // the operator's reading (rigidlift-gcs) does not read the table at all.
    const std::string text = with("follower_latency = 0.005", "follower_latency = 0.005\nwarp = 9");
    expectRejected(text, "sim.warp", "unknown key");
    const scenario::Scenario s = scenario::parseScenario(text, "unit.toml", {1, 2});
    STRCMP_EQUAL("unit", s.name.c_str());
    CHECK_EQUAL(1u, s.events.size());
    // A reader given for the table sees it, and may reject it.
    int calls = 0;
    try {
        scenario::parseScenario(text, "unit.toml", {1, 2}, [&](TomlFields& sim) {
            ++calls;
            DOUBLES_EQUAL(0.03, sim.number("motor_time_constant"), 0.0);
        });
    } catch (const ConfigError&) {
        FAIL("a reader that does not finish() rejects nothing");
    }
    CHECK_EQUAL(1, calls);
    // Everything outside [sim] is still checked, with the same messages.
    std::string m;
    try {
        scenario::parseScenario(with("vehicle = 2", "vehicle = 9"), "unit.toml", {1, 2});
    } catch (const ConfigError& e) {
        m = e.what();
    }
    CHECK_TEXT(m.find("unit.toml:") == 0, m.c_str());
    CHECK_TEXT(m.find("event[1].vehicle: no vehicle with id 9") != std::string::npos, m.c_str());
}

TEST(ScenarioFile, ConsoleLinesAreReadInTimeOrderAndCheckedAsConsoleLines) {
    const std::string base = kScenario;
    const sil::Scenario s =
        sil::parseScenario(base + "[[console]]\nt = 6.0\nline = \"get control.kp\"\n" +
                               "[[console]]\nt = 2.5\nline = \"set control.k_r 4\"\n",
                           "unit.toml", {1, 2});
    LONGS_EQUAL(2, s.console.size());
    DOUBLES_EQUAL(2.5, s.console[0].t, 0.0);
    STRCMP_EQUAL("set control.k_r 4", s.console[0].line.c_str());
    STRCMP_EQUAL("get control.kp", s.console[1].line.c_str());
    expectRejected(base + "[[console]]\nt = 11.0\nline = \"status\"\n", "console[1].t",
                   "must be in [0, 10)");
    expectRejected(base + "[[console]]\nt = 1.0\nline = \"\"\n", "console[1].line",
                   "1 to 256 characters");
    expectRejected(base + "[[console]]\nt = 1.0\nline = \"" + std::string(257, 'x') + "\"\n",
                   "console[1].line", "1 to 256 characters");
    expectRejected(base + "[[console]]\nt = 1.0\nline = \"get\\tx\"\n", "console[1].line",
                   "printable ASCII");
    expectRejected(base + "[[console]]\nt = 1.0\nline = \"status\"\ncolour = 2\n",
                   "console[1].colour", "unknown key");
}

namespace {
// `text` with the first `from` replaced by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    if (at == std::string::npos) return "<<test bug: '" + from + "' not found>>";
    return text.replace(at, from.size(), to);
}
}  // namespace

// Issue 15: what the scenario schedules at or after its end never happens;
// before, it was accepted and silently dropped. The message names the entry
// (file:line, key) and the duration.
TEST(ScenarioFile, TimesAtOrAfterTheEndAreRefused) {
    expectRejected(with("t = 7.0", "t = 10.0"), "event[1].t",
                   "must be in [0, 10 s) (got 10 s): the scenario ends at duration = 10 s, and "
                   "event \"follower_link_loss\" would never happen");
    expectRejected(with("t = 7.0", "t = 1e300"), "event[1].t", "duration = 10 s");
    expectRejected(with("t = 4.0", "t = 12.0"), "setpoint[1].t",
                   "must be in (0, 10 s] (got 12 s): the scenario ends at duration = 10 s");
    expectRejected(replaced(with("shape = \"minjerk\"", "shape = \"step\""), "t = 4.0", "t = 10.0"),
                   "setpoint[1].t", "a step setpoint must be before the end, in (0, 10 s)");
    expectRejected(with("from = 5.0", "from = 10.0"), "disturbance[1].from",
                   "must be in [0, 10 s) (got 10 s)");
    expectRejected(with("duration = 0.5", "duration = 1e300"), "event[1].duration",
                   "must be in (0, 86400] (got 1e+300)");
    expectRejected(with("to = 6.0", "to = 1e300"), "disturbance[1].to", "must be in [0, 86400]");
    const std::string base = kScenario;
    expectRejected(base + "[[console]]\nt = 10.0\nline = \"status\"\n", "console[1].t",
                   "must be in [0, 10)");
    // A ramp arriving exactly at the end shapes the flight before it: kept.
    const sil::Scenario ends = sil::parseScenario(with("t = 4.0", "t = 10.0"), "unit.toml", {1, 2});
    DOUBLES_EQUAL(10.0, ends.setpoints[0].t, 0.0);
    // An event just before the end, and a fault lasting past it, are kept.
    const sil::Scenario late = sil::parseScenario(
        replaced(with("t = 7.0", "t = 9.999"), "duration = 0.5", "duration = 86400"), "unit.toml",
        {1, 2});
    DOUBLES_EQUAL(9.999, late.events[0].t, 0.0);
    DOUBLES_EQUAL(86400.0, late.events[0].duration, 0.0);
}

// Setpoint segments divide by their length (up to its cube for minjerk).
TEST(ScenarioFile, SetpointSegmentsAreAtLeastATick) {
    expectRejected(with("t = 4.0", "t = 1e-320"), "setpoint[1].t",
                   "must be at least 1 ms after the previous setpoint");
}

// [sim] latencies near INT64_MAX ns overflowed the due time (UBSan at
// sim_devices.cpp), and from 1e10 s they silently became zero.
TEST(ScenarioFile, SimLatenciesAreCapped) {
    const char* const keys[] = {"follower_latency", "follower_jitter", "ground_latency",
                                "ground_jitter", "mocap_latency"};
    for (const char* key : keys) {
        expectRejected(with("follower_latency = 0.005", std::string(key) + " = 9.2e9"),
                       std::string("sim.") + key, "must be in [0, 10] (got 9.2e+09)");
    }
    expectRejected(with("motor_time_constant = 0.03", "motor_time_constant = 1e10"),
                   "sim.motor_time_constant", "must be in [0, 1] (got 1e+10)");
    const sil::Scenario s = sil::parseScenario(
        with("follower_latency = 0.005", "follower_latency = 10.0\nmocap_latency = 10.0"),
        "unit.toml", {1, 2});
    DOUBLES_EQUAL(10.0, s.sim.follower_latency, 0.0);
    CHECK_EQUAL(10'000'000'000, base::toNanoseconds(s.sim.mocap_latency));
}

TEST(ScenarioFile, ADirectoryIsNamedAsOne) {
    try {
        sil::loadScenario("/tmp", {1, 2});
        FAIL("a directory must be rejected");
    } catch (const ConfigError& e) {
        STRCMP_EQUAL("/tmp: is a directory, not a file", e.what());
    }
}
