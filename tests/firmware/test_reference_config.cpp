// The team file's [reference] table (firmware/config/reference_config.hpp)
// and the scenario trajectory the ground station builds from it.
#include <string>

#include "board_text.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/scenario/scenario.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

std::string withReference(const std::string& table) {
    return std::string(test::kValidBoard) + "[reference]\n" + table;
}

std::string rejection(const std::string& text) {
    try {
        parseBoardConfig(text, "unit.toml");
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "";
}

// 1-based line of `needle` in `text`.
int lineIn(const std::string& text, const std::string& needle) {
    int line = 1;
    const auto at = text.find(needle);
    for (std::size_t k = 0; k < at && k < text.size(); ++k) line += text[k] == '\n';
    return line;
}

void expectRejected(const std::string& text, const std::string& key, const std::string& reason) {
    const std::string message = rejection(text);
    const std::string context = "message was: '" + message + "'";
    const std::string where = "unit.toml:" + std::to_string(lineIn(text, key.substr(10))) + ":";
    CHECK_TEXT(message.rfind(where, 0) == 0, context.c_str());
    CHECK_TEXT(message.find(" " + key + ": ") != std::string::npos, context.c_str());
    CHECK_TEXT(message.find(reason) != std::string::npos, context.c_str());
}

}  // namespace

TEST_GROUP(ReferenceConfig){};

TEST(ReferenceConfig, AbsentTableIsTheSetpointsExactly) {
    const BoardConfig c = parseBoardConfig(test::kValidBoard, "unit.toml");
    DOUBLES_EQUAL(0.0, c.reference.corner_blend, 0.0);
}

TEST(ReferenceConfig, TheBlendLoadsAndReachesTheScenarioTrajectory) {
    const BoardConfig c = parseBoardConfig(withReference("corner_blend = 1.5\n"), "unit.toml");
    DOUBLES_EQUAL(1.5, c.reference.corner_blend, 0.0);
    scenario::Scenario s;
    s.start_position = control::Vec3(0, 0, 0.6);
    s.setpoints.push_back({2.0, control::Vec3(1, 0, 0.6), 0.0, control::SetpointShape::kLinear});
    const control::Trajectory t = scenario::scenarioTrajectory(s, c.reference.corner_blend);
    DOUBLES_EQUAL(1.5, t.cornerBlend(), 0.0);
    // 0.5 m/s from t = 0 to 2 s: the stop at 2 s is rounded, (5/32) dv T short.
    DOUBLES_EQUAL(1.0 - 5.0 / 32.0 * 0.5 * 1.5, t.sample(2.0).position.x(), 1e-12);
    DOUBLES_EQUAL(1.0, t.sampleRaw(2.0).position.x(), 0.0);
}

TEST(ReferenceConfig, BadValuesAreRejectedWithFileLineKeyAndReason) {
    expectRejected(withReference("corner_blend = -0.5\n"), "reference.corner_blend",
                   "must be in [0, 10] (got -0.5)");
    expectRejected(withReference("corner_blend = 11\n"), "reference.corner_blend",
                   "must be in [0, 10] (got 11)");
    expectRejected(withReference("corner_blend = nan\n"), "reference.corner_blend",
                   "must be finite");
    expectRejected(withReference("corner_blend = \"1\"\n"), "reference.corner_blend",
                   "expected a number");
    expectRejected(withReference("corner_blnd = 1\n"), "reference.corner_blnd", "unknown key");
}
