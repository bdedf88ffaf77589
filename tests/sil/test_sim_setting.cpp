// rigidlift-sim --set sim.KEY=VALUE: one world parameter of the scenario's
// [sim] table, overridden after the table, with the table's keys and checks;
// a bad one names the option and the reason (exit 2).
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "firmware/config/config_error.hpp"
#include "firmware/sil/sim_overrides.hpp"
#include "sim_run.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

std::string settingError(const std::string& setting) {
    hal::host::SimParams p;
    try {
        sil::applySimSetting(setting, p);
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "<no error>";
}

void expectRejected(const std::string& setting, const std::string& reason) {
    const std::string m = settingError(setting);
    CHECK_TEXT(m.rfind("--set " + setting + ": ", 0) == 0, m.c_str());
    CHECK_TEXT(m.find(reason) != std::string::npos, m.c_str());
}

std::string writeTemp(const std::string& tag, const std::string& text) {
    const std::string path =
        "/tmp/rigidlift-setting-" + std::to_string(::getpid()) + "-" + tag + ".toml";
    std::ofstream(path) << text;
    return path;
}

}  // namespace

TEST_GROUP(SimSetting){};

TEST(SimSetting, SetOverridesOneWorldParameter) {
    hal::host::SimParams p;
    sil::applySimSetting("sim.mounting_error=0.01", p);
    DOUBLES_EQUAL(0.01, p.mounting_error, 0.0);
    sil::applySimSetting("sim.follower_latency=3e-2", p);
    DOUBLES_EQUAL(0.03, p.follower_latency, 0.0);
    sil::applySimSetting("sim.mass_error=-0.1", p);
    DOUBLES_EQUAL(-0.1, p.mass_error, 0.0);
    sil::applySimSetting("sim.physics_substeps=4", p);
    CHECK_EQUAL(4, p.physics_substeps);
    sil::applySimSetting("sim.esc_hold_on_timeout=1", p);
    DOUBLES_EQUAL(1.0, p.esc_hold_on_timeout, 0.0);
    sil::applySimSetting("sim.gyro_bias=0", p);  // an integer is a number too
    DOUBLES_EQUAL(0.0, p.gyro_bias, 0.0);
    // Every key of the [sim] table is settable.
    for (const sil::SimParamSpec& spec : sil::simParameterTable()) {
        hal::host::SimParams q;
        const double v = spec.range.contains(0.001) ? 0.001 : 1.0;
        sil::applySimSetting(std::string("sim.") + spec.key + "=" + std::to_string(v), q);
        DOUBLES_EQUAL(v, q.*(spec.field), 1e-12);
    }
}

TEST(SimSetting, BadSettingsNameTheOptionAndTheReason) {
    expectRejected("sim.mass_error=2", "sim.mass_error: must be in [-0.5, 0.5] (got 2)");
    expectRejected("sim.follower_latency=-1", "sim.follower_latency: must be in [0, 10] (got -1)");
    expectRejected("sim.ground_roll=0.3", "sim.ground_roll: must be in [-0.2, 0.2] (got 0.3)");
    expectRejected("sim.mas_error=0.1", "sim.mas_error: unknown key (the keys: ");
    expectRejected("sim.mas_error=0.1", "mounting_error");
    expectRejected("mass_error=0.1", "expected sim.KEY=VALUE");
    expectRejected("sim.mass_error", "expected sim.KEY=VALUE");
    expectRejected("sim.mass_error=", "'' is not a number");
    expectRejected("sim.mass_error=abc", "'abc' is not a number");
    expectRejected("sim.mass_error=0.1\ncom_error=0.4", "is not a number");
    expectRejected("sim.mass_error=\"0.1\"", "expected a number");
    expectRejected("sim.mass_error=nan", "must be finite");
    expectRejected("sim.physics_substeps=2.5", "expected an integer");
    expectRejected("sim.physics_substeps=0", "must be in [1, 100]");
    expectRejected("sim.esc_hold_on_timeout=0.5", "sim.esc_hold_on_timeout: expected an integer");
    expectRejected("sim.esc_hold_on_timeout=2", "sim.esc_hold_on_timeout: must be in [0, 1]");
}

TEST(SimSetting, TheToolAppliesSetsAfterTheScenarioTable) {
    const std::string board = " --board " + test::source("board/qdrone-pair-tuned.toml");
    const std::string file = writeTemp("short", test::kShortScenario);
    const std::string out = "/tmp/rigidlift-setting-" + std::to_string(::getpid()) + "-out";
    auto run = [&](const std::string& args, const std::string& tag) {
        return test::runSim(
            board + " --scenario " + file + " --seed 2 --out " + out + "-" + tag + args,
            "setting-" + tag);
    };
    const auto bad = run(" --set sim.mass_error=0.1 --set sim.crash_tilt=0", "bad");
    CHECK_EQUAL(2, bad.status);
    CHECK_TEXT(bad.err.find("--set sim.crash_tilt=0: sim.crash_tilt: must be in (0, 3.14159]") !=
                   std::string::npos,
               bad.err.c_str());

    // --check loads and checks only: no --out, nothing flown.
    const std::string scenario = " --scenario " + file;
    CHECK_EQUAL(
        0, test::runSim(board + scenario + " --check --set sim.mass_error=0.1", "check").status);
    CHECK_EQUAL(2,
                test::runSim(board + scenario + " --check --set sim.mass_error=1", "check").status);

    // A set after the file's [sim] table wins over it: the file with
    // mounting_error = 0 and --set 0.005 flies as the file with 0.005 does.
    const std::string zero =
        writeTemp("zero", std::string(test::kShortScenario) + "[sim]\nmounting_error = 0\n");
    const std::string half =
        writeTemp("half", std::string(test::kShortScenario) + "[sim]\nmounting_error = 0.005\n");
    const auto a = test::runSim(board + " --scenario " + zero + " --seed 2 --out " + out +
                                    "-a --set sim.mounting_error=0.005",
                                "setting-a");
    const auto b =
        test::runSim(board + " --scenario " + half + " --seed 2 --out " + out + "-b", "setting-b");
    const auto c =
        test::runSim(board + " --scenario " + zero + " --seed 2 --out " + out + "-c", "setting-c");
    CHECK_EQUAL(0, a.status);
    CHECK_EQUAL(0, b.status);
    CHECK(test::slurp(out + "-a/log.csv") == test::slurp(out + "-b/log.csv"));
    CHECK(test::slurp(out + "-a/log.csv") != test::slurp(out + "-c/log.csv"));
    for (const std::string& f : {file, zero, half}) std::remove(f.c_str());
}
