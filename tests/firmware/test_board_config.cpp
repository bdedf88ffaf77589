// Board (team) file loading: the shipped boards load, and every bad input of
// the foundation issue is rejected with a message naming file, key and reason.
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "base/time.hpp"
#include "board_text.hpp"
#include "control/allocation.hpp"
#include "control/team_model.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/role_params.hpp"

#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

// Parses `text` and returns the ConfigError's message ("" when it loaded).
std::string errorOf(const std::string& text) {
    try {
        parseBoardConfig(text, "unit.toml");
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "";
}

void expectRejected(const std::string& text, const std::string& key, const std::string& reason) {
    const std::string message = errorOf(text);
    const std::string context = "message was: '" + message + "'";
    CHECK_TEXT(message.rfind("unit.toml:", 0) == 0, context.c_str());  // names the file (and line)
    CHECK_TEXT(message.find(" " + key + ": ") != std::string::npos, context.c_str());
    CHECK_TEXT(message.find(reason) != std::string::npos, context.c_str());
}

}  // namespace

TEST_GROUP(BoardConfig){};

TEST(BoardConfig, ValidTextLoadsEveryKey) {
    const BoardConfig c = parseBoardConfig(test::kValidBoard, "unit.toml");
    STRCMP_EQUAL("unit", c.name.c_str());
    CHECK_EQUAL(2, c.vehicle_count);
    CHECK_EQUAL(0, c.leader_index);
    CHECK(c.vehicles[1].role == Role::kFollower);
    CHECK_EQUAL(2, c.vehicles[1].id);
    DOUBLES_EQUAL(0.453, c.team.payload_mass, 0.0);
    DOUBLES_EQUAL(0.00006, c.team.payload_inertia(1, 1), 0.0);
    DOUBLES_EQUAL(26.0, c.team.max_thrust, 0.0);
    DOUBLES_EQUAL(1e-9, c.allocation.delta, 0.0);
    DOUBLES_EQUAL(10.0, c.vehicles[0].weight(1), 0.0);
    // R_i from roll -0.102: its thrust axis is (0, sin 0.102, cos 0.102).
    DOUBLES_EQUAL(std::sin(0.102), c.team.vehicles[0].rotation(1, 2), 1e-15);
    CHECK(c.findVehicle(2) == &c.vehicles[1]);
    CHECK(c.findVehicle(3) == nullptr);
}

TEST(BoardConfig, ShippedBoardsLoad) {
    const BoardConfig pair =
        loadBoardConfig(rigidlift::test::testDataPath("board/qdrone-pair.toml"));
    CHECK_EQUAL(2, pair.vehicle_count);
    const BoardConfig four = loadBoardConfig(rigidlift::test::testDataPath("board/paper-x4.toml"));
    CHECK_EQUAL(4, four.vehicle_count);
}

TEST(BoardConfig, OptionalKeysTakeTheirDocumentedDefaults) {
    std::string text = test::boardWith("[environment]\ngravity = 9.81\n", "");
    text = text.replace(text.find("center = [0.0, 0.0, 0.0]\n"), 25, "");
    const BoardConfig c = parseBoardConfig(text, "unit.toml");
    DOUBLES_EQUAL(9.81, c.team.gravity, 0.0);
    DOUBLES_EQUAL(0.0, c.team.payload_center.norm(), 0.0);
}

TEST(BoardConfig, InertiaAcceptsFullSymmetricMatrix) {
    const BoardConfig c = parseBoardConfig(
        test::boardWith("inertia = [0.0561, 0.00006, 0.0561]",
                        "inertia = [[0.0561, 0.001, 0.0], [0.001, 0.0561, 0.0], [0.0, 0.0, 0.06]]"),
        "unit.toml");
    DOUBLES_EQUAL(0.001, c.team.payload_inertia(0, 1), 0.0);
    DOUBLES_EQUAL(0.06, c.team.payload_inertia(2, 2), 0.0);
}

TEST(BoardConfig, UnknownKeysAreRejected) {
    expectRejected(test::boardWith("name = \"unit\"", "name = \"unit\"\ncolour = \"red\""),
                   "colour", "unknown key");
    expectRejected(test::boardWith("max_thrust = 26.0", "max_thrust = 26.0\nmax_thrust_typo = 1"),
                   "airframe.max_thrust_typo", "unknown key");
    expectRejected(test::boardWith("weight = [0.5, 10.0, 1.0, 1.0]\n[[vehicle]]",
                                   "weight = [0.5, 10.0, 1.0, 1.0]\nwieght = 1\n[[vehicle]]"),
                   "vehicle[1].wieght", "unknown key");
    // A misspelt table is missing under its real name; the message points at the typo.
    expectRejected(test::boardWith("[control]", "[controls]"), "control",
                   "missing required key (found \"controls\": misspelt?)");
}

TEST(BoardConfig, WrongTypesAreRejected) {
    expectRejected(test::boardWith("mass = 0.453", "mass = \"heavy\""), "payload.mass",
                   "expected a number, got a string");
    expectRejected(test::boardWith("id = 2", "id = 2.5"), "vehicle[2].id", "expected an integer");
    expectRejected(test::boardWith("role = \"follower\"", "role = \"wingman\""), "vehicle[2].role",
                   "must be one of \"leader\", \"follower\"");
    expectRejected(test::boardWith("name = \"unit\"", "name = 3"), "name",
                   "expected a string, got an integer");
    const std::string no_env_table = test::boardWith("[environment]\ngravity = 9.81\n", "");
    expectRejected(no_env_table.substr(0, no_env_table.find("[payload]")) + "environment = 1\n" +
                       no_env_table.substr(no_env_table.find("[payload]")),
                   "environment", "expected a table, got an integer");
    expectRejected(test::boardWith("position = [-0.022, -0.56, 0.001]", "position = \"here\""),
                   "vehicle[2].position", "expected an array of 3 numbers, got a string");
}

TEST(BoardConfig, WrongArrayLengthsAreRejected) {
    expectRejected(test::boardWith("weight = [0.5, 10.0, 1.0, 1.0]", "weight = [0.5, 10.0, 1.0]"),
                   "vehicle[1].weight", "expected an array of 4 numbers, got 3 elements");
    expectRejected(test::boardWith("center = [0.0, 0.0, 0.0]", "center = [0.0, 0.0]"),
                   "payload.center", "expected an array of 3 numbers, got 2 elements");
    expectRejected(test::boardWith("inertia = [0.01, 0.0082, 0.0148]", "inertia = [0.01, 0.0082]"),
                   "airframe.inertia",
                   "expected 3 numbers (diagonal) or a 3x3 matrix, got 2 elements");
    expectRejected(test::boardWith("inertia = [0.01, 0.0082, 0.0148]",
                                   "inertia = [[0.01, 0, 0], [0, 0.0082], [0, 0, 0.0148]]"),
                   "airframe.inertia[1]", "expected a row of 3 numbers");
}

TEST(BoardConfig, NonFiniteNumbersAreRejected) {
    expectRejected(test::boardWith("mass = 1.121", "mass = nan"), "airframe.mass",
                   "must be finite");
    expectRejected(
        test::boardWith("position = [0.022, 0.56, -0.001]", "position = [0.022, inf, -0.001]"),
        "vehicle[1].position[1]", "must be finite");
    expectRejected(test::boardWith("gravity = 9.81", "gravity = -inf"), "environment.gravity",
                   "must be finite");
}

TEST(BoardConfig, NonPositiveMassesAndWeightsAreRejected) {
    expectRejected(test::boardWith("mass = 0.453", "mass = 0.0"), "payload.mass",
                   "must be in [0.001, 10000] (got 0)");
    expectRejected(test::boardWith("mass = 1.121", "mass = -1.121"), "airframe.mass",
                   "must be in [0.001, 10000] (got -1.121)");
    expectRejected(test::boardWith("max_thrust = 26.0", "max_thrust = 0"), "airframe.max_thrust",
                   "must be in (0, 1e+300] (got 0)");
    expectRejected(
        test::boardWith("weight = [0.5, 10.0, 1.0, 1.0]", "weight = [0.5, 0.0, 1.0, 1.0]"),
        "vehicle[1].weight[1]", "must be in [0.001, 1000] (got 0)");
    expectRejected(test::boardWith("delta = 1e-9", "delta = -1e-9"), "control.delta",
                   "must be in [1e-12, 0.01] (got -1e-09)");
}

TEST(BoardConfig, InertiaMustBeSymmetricPositiveDefinite) {
    expectRejected(
        test::boardWith("inertia = [0.0561, 0.00006, 0.0561]",
                        "inertia = [[0.0561, 0.001, 0.0], [0.0, 0.0561, 0.0], [0.0, 0.0, 0.06]]"),
        "payload.inertia", "not symmetric");
    expectRejected(test::boardWith("inertia = [0.0561, 0.00006, 0.0561]",
                                   "inertia = [0.0561, -0.00006, 0.0561]"),
                   "payload.inertia", "not positive definite");
    // Symmetric but indefinite: eigenvalues of [[1,2],[2,1]] are 3 and -1.
    expectRejected(test::boardWith("inertia = [0.01, 0.0082, 0.0148]",
                                   "inertia = [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]"),
                   "airframe.inertia", "not positive definite");
}

TEST(BoardConfig, VehicleIdsAndRolesAreChecked) {
    expectRejected(test::boardWith("id = 2", "id = 1"), "vehicle[2].id", "duplicate vehicle id 1");
    expectRejected(test::boardWith("id = 2", "id = 0"), "vehicle[2].id",
                   "must be in [1, 65535] (got 0)");
    expectRejected(test::boardWith("role = \"leader\"", "role = \"follower\""), "vehicle",
                   "no vehicle has role \"leader\"");
    expectRejected(test::boardWith("role = \"follower\"", "role = \"leader\""), "vehicle[2].role",
                   "more than one vehicle has role \"leader\"");
}

TEST(BoardConfig, VehicleCountIsBetweenOneAndTheCompileTimeMaximum) {
    const std::string header = std::string(test::kValidBoard)
                                   .substr(0, std::string(test::kValidBoard).find("[[vehicle]]"));
    expectRejected(header, "vehicle", "at least 1 [[vehicle]]");
    std::string nine = header + test::vehicleBlock(1, "leader");
    for (int id = 2; id <= control::kMaxVehicles + 1; ++id)
        nine += test::vehicleBlock(id, "follower");
    expectRejected(nine, "vehicle", "at most 8 vehicles are supported (got 9)");
    std::string eight = header + test::vehicleBlock(1, "leader");
    for (int id = 2; id <= control::kMaxVehicles; ++id) eight += test::vehicleBlock(id, "follower");
    CHECK_EQUAL(control::kMaxVehicles, parseBoardConfig(eight, "unit.toml").vehicle_count);
}

TEST(BoardConfig, MountingMustLeaveTheThrustAxisUp) {
    expectRejected(test::boardWith("attitude = [-0.102, 0.0, 0.0]", "attitude = [1.6, 0.0, 0.0]"),
                   "vehicle[1].attitude", "roll and pitch must be inside (-pi/2, pi/2)");
}

TEST(BoardConfig, MissingKeysSchemaAndSyntaxAreReported) {
    expectRejected(test::boardWith("max_thrust = 26.0\n", ""), "airframe.max_thrust",
                   "missing required key");
    expectRejected(test::boardWith("schema = 1", "schema = 2"), "schema", "unsupported schema 2");
    const std::string syntax = errorOf(test::boardWith("mass = 0.453", "mass = = 0.453"));
    CHECK_TEXT(syntax.rfind("unit.toml:6:", 0) == 0, syntax.c_str());  // line 6 of the text
    CHECK_TEXT(syntax.find("TOML syntax error") != std::string::npos, syntax.c_str());
    try {
        loadBoardConfig("/nonexistent/board.toml");
        FAIL("a missing file must be rejected");
    } catch (const ConfigError& e) {
        STRCMP_EQUAL("/nonexistent/board.toml: cannot open file: No such file or directory",
                     e.what());
    }
}

TEST(BoardConfig, ErrorsCarryTheSourceLine) {
    // The bad weight's line in kValidBoard (1-based), column 10 where the array starts.
    const std::string m =
        errorOf(test::boardWith("weight = [0.5, 10.0, 1.0, 1.0]", "weight = [0.5, 10.0, 1.0]"));
    const std::string where =
        "unit.toml:" + std::to_string(test::lineOf("weight = [0.5")) + ":10: vehicle[1].weight: ";
    CHECK_TEXT(m.rfind(where, 0) == 0, m.c_str());
}

TEST(BoardConfig, ParametersOfTheSettingsTableAreRead) {
    const BoardConfig c = parseBoardConfig(test::kValidBoard, "unit.toml");
    DOUBLES_EQUAL(1.5, c.gains.w0, 0.0);  // Table 2
    DOUBLES_EQUAL(5.56, c.gains.kp.y(), 0.0);
    DOUBLES_EQUAL(2.8, c.gains.ki.z(), 0.0);
    DOUBLES_EQUAL(23.3, c.gains.kd.z(), 0.0);
    DOUBLES_EQUAL(0.0005, c.gains.gamma, 0.0);
    DOUBLES_EQUAL(3.9, c.gains.k_r, 0.0);
    DOUBLES_EQUAL(1.3, c.gains.k_omega, 0.0);
    DOUBLES_EQUAL(0.9 * 2 * 26.0, c.gains.max_force, 1e-12);   // documented default
    DOUBLES_EQUAL(-M_PI / 4, c.rotors.rotor_azimuth(0), 0.0);  // PX4 quad-X: rotor 1 front-right
    DOUBLES_EQUAL(-1.0, c.rotors.rotor_spin(2), 0.0);          // rotor 3 clockwise
    DOUBLES_EQUAL(0.02, c.timeouts.command, 0.0);
}

TEST(BoardConfig, ParameterRangesAndShapesAreChecked) {
    expectRejected(test::boardWith("w0 = 1.5", "w0 = 0"), "control.w0",
                   "must be in [0.001, 100] (got 0)");
    expectRejected(test::boardWith("kp = [6.9, 5.56, 35.0]", "kp = [6.9, 5.56]"), "control.kp",
                   "expected an array of 3 numbers, got 2 elements");
    expectRejected(test::boardWith("max_tilt = 0.6", "max_tilt = 2.0"), "control.max_tilt",
                   "must be in (0, 1.5708)");
    expectRejected(test::boardWith("thrust_model_factor = 0.3", "thrust_model_factor = 1.5"),
                   "airframe.thrust_model_factor", "must be in [0, 1]");
    expectRejected(test::boardWith("gamma = 0.0005\n", ""), "control.gamma",
                   "missing required key");
    expectRejected(test::boardWith("k_r = 3.9", "k_r = nan"), "control.k_r", "must be finite");
    expectRejected(test::boardWith("thrust_model_factor = 0.3",
                                   "thrust_model_factor = 0.3\nrotor_spin = [1, 1, 1, -1]"),
                   "airframe.rotor_spin", "two rotors of each direction");
    expectRejected(test::boardWith("thrust_model_factor = 0.3",
                                   "thrust_model_factor = 0.3\nrotor_spin = [1, 0.5, -1, -1]"),
                   "airframe.rotor_spin[1]", "must be +1 (counter-clockwise) or -1 (clockwise)");
    expectRejected(test::boardWith("[[vehicle]]", "[timeouts]\nmocap = -1\n[[vehicle]]"),
                   "timeouts.mocap", "must be in [0.001, 1] (got -1)");
    expectRejected(test::boardWith("[[vehicle]]", "[timeouts]\nmocapp = 1\n[[vehicle]]"),
                   "timeouts.mocapp", "unknown key");
}

TEST(BoardConfig, ReadmeDocumentsEveryParameter) {
    std::ifstream in(rigidlift::test::testDataPath("README.md"));
    std::stringstream readme;
    readme << in.rdbuf();
    for (const ParamSpec& p : parameterTable()) {
        const std::string key = std::string("`") + p.table + "." + p.key + "`";
        CHECK_TEXT(readme.str().find(key) != std::string::npos,
                   (key + " is missing from README.md").c_str());
    }
}

TEST(BoardConfig, AllocatorKeysOfIssue10) {
    // Absent: the bounded allocator, its t_min the idle command's thrust,
    // (26 / 4) ((1 - 0.3) 0.05 + 0.3 0.05^2) = 0.232375 N for the unit board.
    const BoardConfig c = parseBoardConfig(test::kValidBoard, "unit.toml");
    CHECK(c.allocator == AllocatorKind::kBounded);
    DOUBLES_EQUAL(6.5 * (0.7 * 0.05 + 0.3 * 0.0025), c.gains.min_rotor_thrust, 1e-12);
    DOUBLES_EQUAL(0.0, c.gains.reference_bandwidth, 0.0);  // off: the paper's reference
    DOUBLES_EQUAL(20.0, c.gains.accel_filter_w0, 0.0);
    const BoardConfig paper = parseBoardConfig(
        test::boardWith("delta = 1e-9", "delta = 1e-9\nallocator = \"paper\""), "unit.toml");
    CHECK(paper.allocator == AllocatorKind::kPaper);
    const BoardConfig set = parseBoardConfig(
        test::boardWith("delta = 1e-9",
                        "delta = 1e-9\nmin_rotor_thrust = 0.5\nreference_bandwidth = 2"),
        "unit.toml");
    DOUBLES_EQUAL(0.5, set.gains.min_rotor_thrust, 0.0);
    DOUBLES_EQUAL(2.0, set.gains.reference_bandwidth, 0.0);
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1e-9\nallocator = \"pseudo\""),
                   "control.allocator", "paper");
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1e-9\nmin_rotor_thrust = 6.5"),
                   "control.min_rotor_thrust", "below airframe.max_thrust / 4");
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1e-9\nmin_rotor_thrust = -1"),
                   "control.min_rotor_thrust", "must be in [0, 1e+300]");
}

TEST(BoardConfig, AccelMatchIsZeroOrOneOnEachAxisAndReachesTheEstimation) {
    const BoardConfig off =
        parseBoardConfig(test::boardWith("delta = 1e-9", "delta = 1e-9"), "unit.toml");
    CHECK(off.gains.accel_match == control::Vec3::Zero());
    const BoardConfig c = parseBoardConfig(
        test::boardWith("delta = 1e-9", "delta = 1e-9\naccel_match = [0, 1, 1]"), "unit.toml");
    CHECK(c.gains.accel_match == control::Vec3(0, 1, 1));
    CHECK(makeLeaderParams(c).estimation.accel_match == control::Vec3(0, 1, 1));
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1e-9\naccel_match = [0, 0.5, 1]"),
                   "control.accel_match", "must be 0 or 1 on each axis (got 0.5 on y)");
    // A team file written while the key was one scalar keeps its meaning.
    const BoardConfig scalar = parseBoardConfig(
        test::boardWith("delta = 1e-9", "delta = 1e-9\naccel_match = 1"), "unit.toml");
    CHECK(scalar.gains.accel_match == control::Vec3(1, 1, 1));
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1e-9\naccel_match = 0.5"),
                   "control.accel_match", "must be 0 or 1 on each axis (got 0.5 on x)");
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1e-9\naccel_match = [0, 1]"),
                   "control.accel_match", "expected an array of 3 numbers, got 2 elements");
}

TEST(BoardConfig, GroundTiltLimitIsInRangeAndReachesThePositionLoop) {
    const BoardConfig off =
        parseBoardConfig(test::boardWith("delta = 1e-9", "delta = 1e-9"), "unit.toml");
    DOUBLES_EQUAL(0.0, makeLeaderParams(off).control.position.ground_tilt_limit, 0.0);
    const BoardConfig c = parseBoardConfig(
        test::boardWith("delta = 1e-9", "delta = 1e-9\nground_tilt_limit = 0.05"), "unit.toml");
    DOUBLES_EQUAL(0.05, makeLeaderParams(c).control.position.ground_tilt_limit, 0.0);
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1e-9\nground_tilt_limit = 0.2"),
                   "control.ground_tilt_limit", "must be in [0, 0.1] (got 0.2)");
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1e-9\nground_tilt_limit = -0.01"),
                   "control.ground_tilt_limit", "must be in [0, 0.1] (got -0.01)");
}

TEST(BoardConfig, EsoAppliedForceIsZeroOrOneAndReachesThePositionLoop) {
    const BoardConfig c = parseBoardConfig(
        test::boardWith("delta = 1e-9", "delta = 1e-9\neso_applied_force = 1"), "unit.toml");
    DOUBLES_EQUAL(1.0, c.gains.eso_applied_force, 0.0);
    CHECK(makeLeaderParams(c).control.position.predict_with_applied_force);
    // Absent: eq. 9 as the paper writes it.
    CHECK_FALSE(makeLeaderParams(
                    parseBoardConfig(test::boardWith("delta = 1e-9", "delta = 1e-9"), "unit.toml"))
                    .control.position.predict_with_applied_force);
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1e-9\neso_applied_force = 0.5"),
                   "control.eso_applied_force", "must be 0 or 1");
}

TEST(BoardConfig, AttitudeAxisScaleDefaultsToEquationNineteenAndReachesTheLoop) {
    const BoardConfig plain =
        parseBoardConfig(test::boardWith("delta = 1e-9", "delta = 1e-9"), "unit.toml");
    // Absent: (1, 1, 1), eq. 19 with scalar gains.
    DOUBLES_EQUAL(
        0.0, (makeLeaderParams(plain).control.attitude.axis_scale - control::Vec3::Ones()).norm(),
        0.0);
    const BoardConfig c = parseBoardConfig(
        test::boardWith("delta = 1e-9", "delta = 1e-9\nattitude_axis_scale = [1, 0.3, 1]"),
        "unit.toml");
    const control::Vec3 s = makeLeaderParams(c).control.attitude.axis_scale;
    DOUBLES_EQUAL(1.0, s.x(), 0.0);
    DOUBLES_EQUAL(0.3, s.y(), 0.0);
    DOUBLES_EQUAL(1.0, s.z(), 0.0);
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1e-9\nattitude_axis_scale = [1, 0, 1]"),
                   "control.attitude_axis_scale[1]", "must be in [0.01, 100] (got 0)");
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1e-9\nattitude_axis_scale = 0.5"),
                   "control.attitude_axis_scale", "expected an array of 3 numbers, got a number");
}

TEST(BoardConfig, TakeoffObserverIsOffByDefaultAndReachesTheAttitudeLoop) {
    const BoardConfig plain =
        parseBoardConfig(test::boardWith("delta = 1e-9", "delta = 1e-9"), "unit.toml");
    // Absent: eq. 16 with gamma throughout (no window after take-off).
    const control::AttitudeLoopGains off(makeLeaderParams(plain).control.attitude);
    CHECK(off.valid);
    LONGS_EQUAL(0, off.takeoff_ticks);
    const BoardConfig c = parseBoardConfig(
        test::boardWith("delta = 1e-9", "delta = 1e-9\ntakeoff_gamma = 10\ntakeoff_gamma_time = 3"),
        "unit.toml");
    const control::AttitudeLoopParams a = makeLeaderParams(c).control.attitude;
    DOUBLES_EQUAL(10.0, a.takeoff_gamma, 0.0);
    DOUBLES_EQUAL(3.0, a.takeoff_time, 0.0);
    LONGS_EQUAL(3000, control::AttitudeLoopGains(a).takeoff_ticks);  // 3 s at 1 kHz
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1e-9\ntakeoff_gamma_time = 31"),
                   "control.takeoff_gamma_time", "must be in [0, 30] (got 31)");
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1e-9\ntakeoff_gamma = -1"),
                   "control.takeoff_gamma", "must be in [0, 1000] (got -1)");
}

namespace {
// kValidBoard with `tables` inserted before the first [[vehicle]].
std::string boardWithDevices(const std::string& tables) {
    return test::boardWith("[[vehicle]]", tables + "\n[[vehicle]]");
}
}  // namespace

TEST(BoardConfig, DeviceTablesDefaultToTheDocumentedSetup) {
    const BoardConfig c = parseBoardConfig(test::kValidBoard, "unit.toml");
    STRCMP_EQUAL("/dev/spidev3.0", c.devices.imu.device.c_str());
    LONGS_EQUAL(16, c.devices.imu.accel_range);
    LONGS_EQUAL(2000, c.devices.imu.gyro_range);
    LONGS_EQUAL(1600, c.devices.imu.rate);
    CHECK(c.devices.imu.sensor_to_body.isIdentity(0.0));
    STRCMP_EQUAL("can0", c.devices.esc.interface.c_str());
    LONGS_EQUAL(1'000'000, c.devices.esc.bitrate);
    LONGS_EQUAL(100, c.devices.esc.restart_ms);
    for (int k = 0; k < 4; ++k) LONGS_EQUAL(k, c.devices.esc.index[k]);
}

TEST(BoardConfig, ImuAxesMapSensorAxesIntoTheBodyFrame) {
    // A chip mounted upside down, x forward: body y = -sensor y, body z = -sensor z
    // (a rotation by pi about x, det +1).
    const BoardConfig c = parseBoardConfig(
        boardWithDevices("[imu]\naxes = [\"x\", \"-y\", \"-z\"]\nrate = 800"), "unit.toml");
    const control::Vec3 sensor(1.0, 2.0, 3.0);
    const control::Vec3 body = c.devices.imu.sensor_to_body * sensor;
    DOUBLES_EQUAL(1.0, body.x(), 0.0);
    DOUBLES_EQUAL(-2.0, body.y(), 0.0);
    DOUBLES_EQUAL(-3.0, body.z(), 0.0);
    LONGS_EQUAL(800, c.devices.imu.rate);
    // Rotated 90 deg about z: body x = sensor y, body y = -sensor x.
    const BoardConfig r =
        parseBoardConfig(boardWithDevices("[imu]\naxes = [\"y\", \"-x\", \"z\"]"), "unit.toml");
    DOUBLES_EQUAL(1.0, r.devices.imu.sensor_to_body.determinant(), 1e-12);
    DOUBLES_EQUAL(2.0, (r.devices.imu.sensor_to_body * sensor).x(), 0.0);
    DOUBLES_EQUAL(-1.0, (r.devices.imu.sensor_to_body * sensor).y(), 0.0);
}

TEST(BoardConfig, DeviceKeysAreChecked) {
    expectRejected(boardWithDevices("[imu]\naxes = [\"x\", \"y\", \"-z\"]"), "imu.axes",
                   "reflection");
    expectRejected(boardWithDevices("[imu]\naxes = [\"x\", \"x\", \"z\"]"), "imu.axes",
                   "used twice");
    expectRejected(boardWithDevices("[imu]\naxes = [\"x\", \"w\", \"z\"]"), "imu.axes",
                   "not a sensor axis");
    expectRejected(boardWithDevices("[imu]\nrate = 1000"), "imu.rate",
                   "must be one of 800, 1600 Hz");
    expectRejected(boardWithDevices("[imu]\naccel_range = 3"), "imu.accel_range", "must be one of");
    expectRejected(boardWithDevices("[imu]\ndevice = \"spidev3.0\""), "imu.device", "absolute");
    expectRejected(boardWithDevices("[esc]\nindex = [0, 1, 1, 3]"), "esc.index",
                   "rotors 1 and 2 both drive ESC index 1");
    expectRejected(boardWithDevices("[esc]\nindex = [0, 1, 2, 4]"), "esc.index[3]",
                   "must be in [0, 3]");
    expectRejected(boardWithDevices("[esc]\nbitrate = 800000"), "esc.bitrate", "must be one of");
    expectRejected(boardWithDevices("[esc]\nnode_id = 0"), "esc.node_id", "must be in [1, 127]");
    // 50 Hz Status: 20 ms a frame, so 30 ms would call an ESC missing after one late frame.
    expectRejected(boardWithDevices("[esc]\nstatus_timeout = 0.03"), "esc.status_timeout",
                   "two Status periods");
    expectRejected(boardWithDevices("[esc]\ninterfce = \"can0\""), "esc.interfce", "unknown key");
    // 1 kHz RawCommand: 1.2 (67 + 64) = 157 bits a frame, 157 kbit/s; four
    // ESCs' Status at 50 Hz: 4 x 50 x 1.2 (131 + 131 + 91) = 85 kbit/s. 242 kbit/s
    // is 97 % of 250 kbit/s (refused), 48 % of 500 kbit/s (accepted).
    expectRejected(boardWithDevices("[esc]\nbitrate = 250000"), "esc.bitrate", "to 97 %");
    CHECK_EQUAL(500000, parseBoardConfig(boardWithDevices("[esc]\nbitrate = 500000"), "unit.toml")
                            .devices.esc.bitrate);
    // At 1 Mbit/s the Status rate may reach (700 - 157) / 1.696 = 320 Hz.
    expectRejected(boardWithDevices("[esc]\nstatus_rate = 400"), "esc.status_rate", "under 70 %");
}

TEST(BoardConfig, ConsoleTable) {
    const BoardConfig absent = parseBoardConfig(test::kValidBoard, "unit.toml");
    LONGS_EQUAL(115200, absent.console.baud);
    CHECK_FALSE(absent.console.allow_flight_commands);
    const BoardConfig set = parseBoardConfig(
        test::boardWith("[[vehicle]]",
                        "[console]\nbaud = 921600\nallow_flight_commands = true\n[[vehicle]]"),
        "unit.toml");
    LONGS_EQUAL(921600, set.console.baud);
    CHECK(set.console.allow_flight_commands);
    expectRejected(test::boardWith("[[vehicle]]", "[console]\nbaud = 12345\n[[vehicle]]"),
                   "console.baud", "must be a standard rate");
    expectRejected(
        test::boardWith("[[vehicle]]", "[console]\nallow_flight_commands = 1\n[[vehicle]]"),
        "console.allow_flight_commands", "");
    expectRejected(test::boardWith("[[vehicle]]", "[console]\nbaudrate = 9600\n[[vehicle]]"),
                   "console.baudrate", "unknown key");
}

// Issue 15, hostile numbers in the team file: every duration has a cap in
// seconds, so the conversion to nanoseconds is exact, and the message states
// the whole range. Before, timeouts.* of 9.3e9 s loaded and converted to
// LLONG_MIN: the team never armed, or the follower never obeyed.
TEST(BoardConfig, TimeoutsAreCappedAndTheMessageStatesTheRange) {
    const char* const keys[] = {"mocap", "imu", "follower", "command"};
    for (const char* key : keys) {
        const std::string line = std::string(key) + " = 9.3e9";
        expectRejected(test::boardWith("[[vehicle]]", "[timeouts]\n" + line + "\n[[vehicle]]"),
                       std::string("timeouts.") + key, "must be in [0.001, 1] (got 9.3e+09)");
    }
    expectRejected(test::boardWith("[[vehicle]]", "[timeouts]\ncommand_hold = 61\n[[vehicle]]"),
                   "timeouts.command_hold", "must be in [0.001, 60] (got 61)");
    expectRejected(
        test::boardWith("[[vehicle]]", "[timeouts]\nshutdown_landing = 1e10\n[[vehicle]]"),
        "timeouts.shutdown_landing", "must be in [0.001, 600] (got 1e+10)");
    expectRejected(test::boardWith("[[vehicle]]", "[timeouts]\ncommand = 1e-320\n[[vehicle]]"),
                   "timeouts.command", "must be in [0.001, 1]");
}

TEST(BoardConfig, TimeoutsAtTheirCapsConvertExactly) {
    const BoardConfig c = parseBoardConfig(
        test::boardWith("[[vehicle]]",
                        "[timeouts]\nmocap = 1.0\nimu = 1.0\nfollower = 1.0\ncommand = 1.0\n"
                        "command_hold = 60.0\nshutdown_landing = 600.0\n[[vehicle]]"),
        "unit.toml");
    const FollowerTunables f = makeFollowerTunables(c);
    CHECK_EQUAL(1'000'000'000, f.machine.command_timeout);
    DOUBLES_EQUAL(60.0, f.machine.command_hold, 0.0);
    const LeaderParams p = makeLeaderParams(c);
    CHECK_EQUAL(1'000'000'000, p.tunables.mocap_timeout);
    CHECK_EQUAL(1'000'000'000, p.tunables.follower_timeout);
    CHECK_EQUAL(600'000'000'000, base::toNanoseconds(c.timeouts.shutdown_landing));
    // And at the lower end, one 1 kHz tick.
    const BoardConfig low = parseBoardConfig(
        test::boardWith("[[vehicle]]", "[timeouts]\ncommand = 0.001\n[[vehicle]]"), "unit.toml");
    CHECK_EQUAL(1'000'000, makeFollowerTunables(low).machine.command_timeout);
}

// control.delta = 1e-320 made 1/delta inf in eq. 27's damped branch and the
// allocation NaN; the bound keeps delta where u stays finite and right.
TEST(BoardConfig, DeltaAndWeightsExcludeDenormals) {
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1e-320"), "control.delta",
                   "must be in [1e-12, 0.01]");
    expectRejected(test::boardWith("delta = 1e-9", "delta = 1"), "control.delta",
                   "must be in [1e-12, 0.01] (got 1)");
    expectRejected(
        test::boardWith("weight = [0.5, 10.0, 1.0, 1.0]", "weight = [1e-320, 10.0, 1.0, 1.0]"),
        "vehicle[1].weight[0]", "must be in [0.001, 1000]");
    expectRejected(test::boardWith("w0 = 1.5", "w0 = 1e-320"), "control.w0",
                   "must be in [0.001, 100]");
    expectRejected(test::boardWith("gamma = 0.0005", "gamma = 1e-320"), "control.gamma",
                   "must be in [1e-09, 1000]");
    expectRejected(test::boardWith("mass = 0.453", "mass = 1e-320"), "payload.mass",
                   "must be in [0.001, 10000]");
    // At the lower cap the damped allocation (the pair cannot push sideways,
    // so G is singular and eq. 27 damps) still reproduces the hover wrench:
    // the null-space round-off times 1/delta is ~1e-16 / 1e-12 per newton.
    const BoardConfig c =
        parseBoardConfig(test::boardWith("delta = 1e-9", "delta = 1e-12"), "unit.toml");
    const control::TeamModel model = control::buildTeamModel(c.team);
    const control::Allocation alloc = control::computeAllocation(
        model.effectiveness, allocationWeights(c), model.vehicle_count, c.allocation);
    CHECK(alloc.mode == control::AllocationMode::kDamped);
    CHECK(alloc.matrix.allFinite());
    control::Wrench hover = control::Wrench::Zero();
    hover(2) = model.mass * c.team.gravity;
    control::InputVector u;
    control::allocate(alloc, hover, u);
    CHECK(u.allFinite());
    const double residual = (model.effectiveness * u - hover).norm();
    CHECK_TEXT(residual < 1e-4 * hover.norm(), std::to_string(residual).c_str());
}

// 1e308 was refused with "must be > 0": the message now states the cap too.
TEST(BoardConfig, RangeMessagesStateBothEnds) {
    expectRejected(test::boardWith("kp = [6.9, 5.56, 35.0]", "kp = [1e308, 5.56, 35.0]"),
                   "control.kp[0]", "must be in (0, 1e+300] (got 1e+308)");
    expectRejected(test::boardWith("epsilon = 1e-6", "epsilon = 1e308"), "control.epsilon",
                   "must be in (0, 1e+300] (got 1e+308)");
}

// A directory as the team file reported "schema: missing required key".
TEST(BoardConfig, APathThatIsNotAFileIsNamedWithTheReason) {
    try {
        loadBoardConfig("/tmp");
        FAIL("a directory must be rejected");
    } catch (const ConfigError& e) {
        STRCMP_EQUAL("/tmp: is a directory, not a file", e.what());
    }
    try {
        loadBoardConfig("/dev/null");
        FAIL("a character device must be rejected");
    } catch (const ConfigError& e) {
        STRCMP_EQUAL("/dev/null: is not a regular file", e.what());
    }
}
