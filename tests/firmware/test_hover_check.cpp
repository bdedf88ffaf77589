// The hover check (firmware/config/hover_check.hpp): a team that cannot hover
// level within its rotor limits is named before it is flown. The figures are
// bounds from the geometry, not the allocator's own numbers.
#include <cmath>
#include <string>

#include "board_text.hpp"
#include "control/team_model.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/hover_check.hpp"
#include "firmware/config/param_checks.hpp"
#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

TEST_GROUP(HoverCheck){};

TEST(HoverCheck, TheShippedFlyingBoardsHover) {
    for (const char* name : {"board/qdrone-pair.toml", "board/qdrone-pair-tuned.toml",
                             "board/triangle-3.toml", "board/quad-4.toml"}) {
        const BoardConfig c = loadBoardConfig(test::testDataPath(name));
        const HoverCheck h = checkHover(c);
        CHECK_TEXT(h.feasible, name);
        STRCMP_EQUAL("", hoverProblem(h).c_str());
        requireHover(c);  // does not throw
    }
}

// Section 3.3's four-vehicle example is a pinwheel: every tilt's horizontal
// thrust sits on a 1 m lever the same way round, so hovering level takes a yaw
// torque of -sum_i l_i sin(tilt_i) T_i with sin(tilt_i) >= sin(0.05) on each,
// at least sin(0.05) m g (sum T_i cos(tilt_i) = m g, cos <= 1). Rotor drag
// gives each vehicle at most k (2 t_max - 2 t_min) of yaw. What is left cannot
// be allocated, and the bounded allocator's priority leaves it on yaw: roll,
// pitch and the collective thrust are kept.
TEST(HoverCheck, SectionThreeThreesFourVehicleExampleCannotHover) {
    const BoardConfig c = loadBoardConfig(test::testDataPath("board/paper-x4.toml"));
    const HoverCheck h = checkHover(c);
    CHECK_FALSE(h.feasible);
    const double weight = h.weight;
    const double drag =
        4 * c.rotors.yaw_moment_per_thrust * (2 * h.max_rotor_thrust - 2 * h.min_rotor_thrust);
    const double yaw_needed_low = std::sin(0.05) * weight;
    CHECK(std::abs(h.unallocated(5)) >= yaw_needed_low - drag);
    CHECK(std::abs(h.unallocated(5)) <= std::sin(0.1) * weight / std::cos(0.1));
    CHECK(std::abs(h.unallocated(2)) <= 1e-3 * weight);  // collective kept
    CHECK(std::abs(h.unallocated(3)) <= 1e-3);           // roll and pitch kept
    CHECK(std::abs(h.unallocated(4)) <= 1e-3);
    const std::string problem = hoverProblem(h);
    CHECK(problem.find("cannot hover level") != std::string::npos);
    CHECK(problem.find("yaw torque") != std::string::npos);
    CHECK(problem.find("[0.232, 6.5] N") != std::string::npos);
    CHECK(problem.find("roll torque") == std::string::npos);
    try {
        requireHover(c);
        FAIL("paper-x4 was accepted for flight");
    } catch (const ConfigError& e) {
        STRCMP_EQUAL("hover", e.key().c_str());
        CHECK(e.file().find("paper-x4.toml") != std::string::npos);
    }
}

// Too little thrust: with max_thrust 12 N the pair lifts at most
// sum_i cos(roll_i) 12 N (Section 2's take-off check) below its weight; the
// collective force short is exactly the difference (every rotor at t_max).
TEST(HoverCheck, ATeamThatCannotLiftItselfIsShortOnTheCollectiveThrust) {
    const BoardConfig c =
        parseBoardConfig(test::boardWith("max_thrust = 26.0", "max_thrust = 12.0"), "unit.toml");
    const HoverCheck h = checkHover(c);
    CHECK_FALSE(h.feasible);
    const control::TeamModel model = control::buildTeamModel(c.team);
    const double lift = 12.0 * (std::cos(0.102) + std::cos(0.107));
    DOUBLES_EQUAL(model.mass * 9.81 - lift, h.unallocated(2), 1e-3 * model.mass * 9.81);
    CHECK(control::liftMargin(c.team, model) < 1.0);
    CHECK(hoverProblem(h).find("body-z force") != std::string::npos);
}

// A saved or tuned set is checked too (checkParameterSet, off the real-time
// thread). With t_min = 4 N the pair's eight rotors at their least give
// 4 x 4 (cos 0.102 + cos 0.107) = 31.8 N up against its 26.4 N weight: it
// could not descend, so the set is refused, named by the limit it moved.
TEST(HoverCheck, AParameterSetWhoseLeastThrustLiftsTheTeamIsRefused) {
    BoardConfig c = parseBoardConfig(test::kValidBoard, "unit.toml");
    CHECK_FALSE(checkParameterSet(c).has_value());
    c.gains.min_rotor_thrust = 4.0;  // below max_thrust / 4 = 6.5 N: in range alone
    const HoverCheck h = checkHover(c);
    const double weight = h.weight;
    const double least = 4 * 4.0 * (std::cos(0.102) + std::cos(0.107));
    DOUBLES_EQUAL(weight - least, h.unallocated(2), 1e-3 * weight);
    const auto problem = checkParameterSet(c);
    CHECK(problem.has_value());
    STRCMP_EQUAL("control.min_rotor_thrust", problem->key.c_str());
    CHECK(problem->reason.find("body-z force") != std::string::npos);
}

// All four rotors on one azimuth: the mixer has rank 1 and no allocator can
// be built. That is not "feasible" (the allocator answers nothing at all),
// and the message says the check could not tell.
TEST(HoverCheck, ASetUpTheAllocatorCannotSolveIsNotCalledFeasible) {
    const BoardConfig c = parseBoardConfig(
        test::boardWith("thrust_model_factor = 0.3",
                        "thrust_model_factor = 0.3\nrotor_azimuth = [0.5, 0.5, 0.5, 0.5]"),
        "unit.toml");
    const HoverCheck h = checkHover(c);
    CHECK_FALSE(h.feasible);
    CHECK(hoverProblem(h).find("cannot tell whether the team can hover") != std::string::npos);
}

// One vehicle at the team's CoM: no lever but its own arms. The torque
// tolerance still has a scale (arm_length), so round-off is not a shortfall.
TEST(HoverCheck, OneVehicleAtTheCentreHovers) {
    std::string text = test::kValidBoard;
    text = text.substr(0, text.rfind("[[vehicle]]"));
    const auto at = text.find("position = [0.022, 0.56, -0.001]");
    text.replace(at, 32, "position = [0.0, 0.0, 0.0]");
    const auto att = text.find("attitude = [-0.102, 0.0, 0.0]");
    text.replace(att, 29, "attitude = [0.0, 0.0, 0.0]");
    const BoardConfig c = parseBoardConfig(text, "single.toml");
    CHECK_EQUAL(1, c.vehicle_count);
    const HoverCheck h = checkHover(c);
    CHECK_TEXT(h.feasible, hoverProblem(h).c_str());
}
