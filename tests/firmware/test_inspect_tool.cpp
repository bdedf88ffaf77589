// rigidlift-inspect as a real process: JSON on stdout with exit 0 for the
// shipped boards; a message on stderr with exit 2 for a bad one.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "board_text.hpp"
#include "firmware/config/team_report.hpp"

#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

namespace {

struct Run {
    int status = -1;
    std::string out, err;
};

std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

Run inspect(const std::string& board) {
    const std::string dir =
        std::string("/tmp/rigidlift-inspect-test-") + std::to_string(::getpid());
    std::system(("mkdir -p " + dir).c_str());
    const std::string cmd = rigidlift::test::testProgramCommand("rigidlift-inspect") + "'" + board +
                            "' >" + dir + "/out 2>" + dir + "/err";
    const int raw = std::system(cmd.c_str());
    Run r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = slurp(dir + "/out");
    r.err = slurp(dir + "/err");
    std::system(("rm -rf " + dir).c_str());
    return r;
}

}  // namespace

TEST_GROUP(InspectTool){};

TEST(InspectTool, QdronePairReport) {
    const Run r = inspect(rigidlift::test::testDataPath("board/qdrone-pair.toml"));
    CHECK_EQUAL(0, r.status);
    const nlohmann::json j = nlohmann::json::parse(r.out);
    CHECK_EQUAL(2, j["vehicles"].get<int>());
    DOUBLES_EQUAL(2.695, j["mass"].get<double>(), 1e-12);  // 0.453 + 2 * 1.121 (Table 1)
    CHECK_EQUAL(3u, j["com"].size());
    CHECK_EQUAL(3u, j["inertia"].size());
    CHECK_EQUAL(6u, j["effectiveness"].size());
    CHECK_EQUAL(8u, j["effectiveness"][0].size());
    CHECK_EQUAL(8u, j["allocation"].size());
    CHECK_EQUAL(6u, j["allocation"][0].size());
    CHECK_EQUAL(5, j["gram_rank"].get<int>());  // body x force unreachable (Section 4)
    STRCMP_EQUAL("damped", j["allocation_mode"].get<std::string>().c_str());
    CHECK(j["gram_det"].get<double>() < 1e-6);
    CHECK(j["direct_force_axes"] == nlohmann::json::array({"y", "z"}));
    // Section 2's check: (cos 0.102 + cos 0.107) 26 / (2.695 * 9.81) = 1.95613.
    DOUBLES_EQUAL(1.956134, j["lift_margin"].get<double>(), 1e-6);
    // Hover: the two thrusts carry m g through their cosines, each about half.
    const auto& u = j["hover_u"];
    CHECK_EQUAL(8u, u.size());
    const double lift = u[0].get<double>() * std::cos(0.102) + u[4].get<double>() * std::cos(0.107);
    DOUBLES_EQUAL(2.695 * 9.81, lift, 1e-6);
    DOUBLES_EQUAL(2.695 * 9.81 / 2, u[0].get<double>(), 0.5);
}

TEST(InspectTool, QdronePairStabilityReport) {
    const Run r = inspect(rigidlift::test::testDataPath("board/qdrone-pair.toml"));
    CHECK_EQUAL(0, r.status);
    const nlohmann::json j = nlohmann::json::parse(r.out);
    // Eq. 14 with Table 2 and m = 2.695 kg; roots of s^3 + (Kd/m) s^2 + ((Kp+Ki)/m) s + Ki/m
    // computed independently (numpy.roots): x slowest -0.074521, z fastest -6.518313.
    CHECK_EQUAL(3u, j["position_poles"].size());
    CHECK_EQUAL(3u, j["position_poles"][0].size());
    DOUBLES_EQUAL(-0.074521, j["position_poles"][0][2][0].get<double>(), 1e-6);
    DOUBLES_EQUAL(0.0, j["position_poles"][0][2][1].get<double>(), 1e-12);
    DOUBLES_EQUAL(-6.518313, j["position_poles"][2][0][0].get<double>(), 1e-6);
    CHECK(j["position_stable"].get<bool>());
    CHECK(j["hover_feasible"].get<bool>());
    CHECK_FALSE(j.contains("hover_problem"));
    DOUBLES_EQUAL(1.0 / 0.074521, j["position_time_constant_s"].get<double>(), 1e-3);
    DOUBLES_EQUAL(1.0 / 1.5, j["eso_time_constant_s"].get<double>(), 1e-12);
    DOUBLES_EQUAL(2000.0, j["disturbance_observer_time_constant_s"].get<double>(), 1e-9);
    // The shipped board scales eq. 19 by 2.5 on roll (docs/robustness.md, cause
    // 11): Theorem 8 is proved for scalar gains, so no mu range is claimed.
    CHECK(j["attitude_mu_range"].is_null());
    // Slowest attitude mode: lambda_max s^2 + k_O s + 2 k_R, Re = -k_O / (2 lambda_max), with
    // lambda_max = 0.789735 the yaw moment, which the roll scale leaves alone (roll's moment
    // becomes 0.78019 / 2.5 in J' = S^-1/2 J S^-1/2: poles -2.08 +- 4.54j, faster).
    DOUBLES_EQUAL(2 * 0.789735 / 1.3, j["attitude_time_constant_s"].get<double>(), 1e-4);
}

TEST(InspectTool, TableTwoAttitudeGainsKeepTheoremEightsRange) {
    // The shipped board with eq. 19 exactly (its roll scale removed): Table 2's gains.
    const std::string shipped = slurp(rigidlift::test::testDataPath("board/qdrone-pair.toml"));
    const std::string scale = "attitude_axis_scale = [2.5, 1.0, 1.0]";
    const auto at = shipped.find(scale);
    CHECK(at != std::string::npos);
    const std::string path = "/tmp/rigidlift-table2-board-" + std::to_string(::getpid()) + ".toml";
    {
        std::ofstream f(path);
        f << std::string(shipped).replace(at, scale.size(), "");
    }
    const Run r = inspect(path);
    std::remove(path.c_str());
    CHECK_EQUAL(0, r.status);
    const nlohmann::json j = nlohmann::json::parse(r.out);
    // Theorem 8 for k_R = 3.9, k_Omega = 1.3 and the pair's J (lambda 0.016689, 0.789735):
    // det(eq. 20) > 0 gives mu < 4 k_R k_O / lmax / (8 k_R / lmax + k_O^2 / lmin^2) = 0.0042045,
    // below sqrt(k_R lmin / 2) = 0.1804 (tests/control/test_attitude_loop.cpp derives both).
    DOUBLES_EQUAL(0.0, j["attitude_mu_range"][0].get<double>(), 0.0);
    DOUBLES_EQUAL(0.0042045, j["attitude_mu_range"][1].get<double>(), 2e-7);
    DOUBLES_EQUAL(2 * 0.789735 / 1.3, j["attitude_time_constant_s"].get<double>(), 1e-4);
}

TEST(InspectTool, PaperFourReport) {
    const Run r = inspect(rigidlift::test::testDataPath("board/paper-x4.toml"));
    CHECK_EQUAL(0, r.status);
    const nlohmann::json j = nlohmann::json::parse(r.out);
    CHECK_EQUAL(4, j["vehicles"].get<int>());
    STRCMP_EQUAL("exact", j["allocation_mode"].get<std::string>().c_str());
    CHECK_EQUAL(6, j["gram_rank"].get<int>());
    DOUBLES_EQUAL(0.0374148, j["gram_det"].get<double>(), 1e-6);  // see test_allocation.cpp
    CHECK(j["direct_force_axes"] == nlohmann::json::array({"x", "y", "z"}));
    CHECK_EQUAL(16u, j["hover_u"].size());
    // Full rank is not enough: the example cannot hover level (a pinwheel;
    // hover_check.hpp), which the report says and the flight tools refuse.
    CHECK_FALSE(j["hover_feasible"].get<bool>());
    CHECK(j["hover_problem"].get<std::string>().find("yaw torque") != std::string::npos);
}

TEST(InspectTool, BadBoardExitsTwoWithTheKeyNamed) {
    const std::string path = "/tmp/rigidlift-bad-board-" + std::to_string(::getpid()) + ".toml";
    {
        std::ofstream f(path);
        f << rigidlift::test::boardWith("weight = [0.5, 10.0, 1.0, 1.0]",
                                        "weight = [0.5, -10.0, 1.0, 1.0]");
    }
    const Run r = inspect(path);
    std::remove(path.c_str());
    CHECK_EQUAL(2, r.status);
    CHECK(r.out.empty());
    CHECK_TEXT(r.err.find(path + ":" + std::to_string(rigidlift::test::lineOf("weight = [0.5")) +
                          ":") != std::string::npos,
               r.err.c_str());
    CHECK_TEXT(
        r.err.find("vehicle[1].weight[1]: must be in [0.001, 1000] (got -10)") != std::string::npos,
        r.err.c_str());
}

TEST(InspectTool, MissingArgumentExitsTwo) {
    const int raw = std::system(
        (rigidlift::test::testProgramCommand("rigidlift-inspect") + ">/dev/null 2>&1").c_str());
    CHECK_EQUAL(2, WEXITSTATUS(raw));
}

// Issue 15: control.delta = 1e-320 gave an allocation of NaN that the tool
// printed as 56 nulls with exit 0. The loader now refuses such values; the
// report's own check refuses any that remain, naming the value and its keys.
TEST(InspectTool, ANonFiniteReportValueIsNamedWithItsKeys) {
    nlohmann::json report;
    report["mass"] = 2.695;
    report["allocation"] = nlohmann::json::array(
        {nlohmann::json::array({1.0, 2.0}), nlohmann::json::array({3.0, std::nan("")})});
    STRCMP_EQUAL(
        "allocation[1][1] is not finite (it comes from control.delta, control.epsilon, "
        "vehicleK.weight)",
        rigidlift::firmware::nonFiniteReportValue(report).c_str());
    report["allocation"][1][1] = 4.0;
    report["eso_time_constant_s"] = HUGE_VAL;
    STRCMP_EQUAL("eso_time_constant_s is not finite (it comes from control.w0)",
                 rigidlift::firmware::nonFiniteReportValue(report).c_str());
    report["eso_time_constant_s"] = 0.667;
    STRCMP_EQUAL("", rigidlift::firmware::nonFiniteReportValue(report).c_str());
}

TEST(InspectTool, ADeltaOfADenormalIsRefusedNotPrintedAsNulls) {
    const std::string path = "/tmp/rigidlift-inspect-delta-" + std::to_string(::getpid()) + ".toml";
    std::ofstream(path) << rigidlift::test::boardWith("delta = 1e-9", "delta = 1e-320");
    const Run r = inspect(path);
    std::remove(path.c_str());
    CHECK_EQUAL(2, r.status);
    STRCMP_EQUAL("", r.out.c_str());
    CHECK_TEXT(r.err.find("control.delta: must be in [1e-12, 0.01]") != std::string::npos,
               r.err.c_str());
}
