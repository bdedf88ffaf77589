// The console's commands over the parameter store, with a recording target
// (the real targets are the board runtime and the lockstep simulator, tested
// through a pseudo-terminal and a scripted flight: tests/live, tests/sil).
// Expected values come from the paper's Table 2 board and eq. 14's
// Routh-Hurwitz condition Kd (Kp + Ki) > m Ki, m = 0.453 + 2 x 1.121 kg.
#include <cmath>
#include <string>

#include "control/team_model.hpp"
#include "firmware/board_text.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/config/role_params.hpp"
#include "firmware/tuning/console_commands.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
using namespace rigidlift::firmware::tuning;

namespace {

constexpr double kTeamMass = 0.453 + 2 * 1.121;

class RecordingTarget : public ConsoleTarget {
  public:
    bool armed() const override { return armed_; }
    bool apply(const LeaderTunables& t, std::string& why) override {
        if (refuse_) {
            why = "the team armed meanwhile";
            return false;
        }
        applied_ = t;
        ++applies_;
        return true;
    }
    std::string status() const override { return "mode disarmed"; }
    bool save(const BoardConfig& c, std::string& message) override {
        saved_kp_ = c.gains.kp.x();
        message = "saved";
        return true;
    }
    bool setLogging(bool on, std::string& message) override {
        logging_ = on;
        message = on ? "logging" : "not logging";
        return true;
    }
    bool command(GroundCommandKind kind, std::string& message) override {
        last_command_ = kind;
        message = "sent";
        return true;
    }

    bool armed_ = false;
    bool refuse_ = false;
    int applies_ = 0;
    LeaderTunables applied_{};
    double saved_kp_ = 0;
    bool logging_ = false;
    GroundCommandKind last_command_ = GroundCommandKind::kNone;
};

bool startsWith(const std::string& s, const char* prefix) {
    return s.rfind(prefix, 0) == 0;
}
bool contains(const std::string& s, const char* part) {
    return s.find(part) != std::string::npos;
}

}  // namespace

TEST_GROUP(ConsoleCommands) {
    BoardConfig board = parseBoardConfig(test::kValidBoard, "unit.toml");
    ParamStore store{board, board};
    RecordingTarget target;
    ConsoleCommands console{store, target, false};
};

TEST(ConsoleCommands, SetAppliesTheWholeDerivedSetAndReportsOldAndNew) {
    const std::string a = console.execute("set control.kp 7 5.56 35 control.k_r 4.5");
    CHECK_TEXT(startsWith(a, "OK revision 2"), a.c_str());
    CHECK(contains(a, "control.kp 6.9 5.56 35 -> 7 5.56 35 (next 100 Hz step)"));
    CHECK(contains(a, "control.k_r 3.9 -> 4.5 (next tick)"));
    LONGS_EQUAL(1, target.applies_);
    LONGS_EQUAL(2, target.applied_.revision);
    LONGS_EQUAL(1, target.applied_.followers.revision);  // no follower value changed
    DOUBLES_EQUAL(7.0, target.applied_.control.position.params.kp.x(), 0.0);
    DOUBLES_EQUAL(4.5, target.applied_.control.attitude.params.k_r, 0.0);
    LONGS_EQUAL(2, target.applied_.changes.count);
    STRCMP_EQUAL("control.kp", target.applied_.changes.changes[0].name.data());
    DOUBLES_EQUAL(6.9, target.applied_.changes.changes[0].old_value[0], 0.0);
    CHECK_FALSE(target.applied_.requires_disarmed);
    DOUBLES_EQUAL(7.0, store.current().gains.kp.x(), 0.0);
    LONGS_EQUAL(2, store.revision());
    STRCMP_EQUAL("OK control.kp = 7 5.56 35", console.execute("get control.kp").c_str());
}

TEST(ConsoleCommands, DerivedValuesAreRecomputedForTheNewGains) {
    // eq. 16's exact discretisation (AttitudeLoop, .cpp): phi_00 = e^-u (1 - u),
    // u = Gamma dt; the ESO's M_0 = 1 - p^3, p = exp(-w0 T) (position_loop.hpp).
    CHECK(startsWith(console.execute("set control.gamma 2 control.w0 3"), "OK"));
    const double u = 2.0 * 0.001;
    DOUBLES_EQUAL(std::exp(-u) * (1 - u), target.applied_.control.attitude.observer.phi[0][0],
                  1e-15);
    const double p = std::exp(-3.0 * 0.01);
    DOUBLES_EQUAL(1 - p * p * p, target.applied_.control.position.eso_gain(0), 1e-15);
    CHECK(target.applied_.requires_disarmed);  // w0 is refused while armed
}

TEST(ConsoleCommands, TheTakeoffObserverKeysAreRefusedWhileArmed) {
    // They act around a take-off only (the window opens at the command), so
    // a change is for the next take-off: the set needs the team disarmed.
    for (const char* line : {"set control.takeoff_gamma 5", "set control.takeoff_gamma_time 2"}) {
        CHECK_TEXT(startsWith(console.execute(line), "OK"), line);
        CHECK_TEXT(target.applied_.requires_disarmed, line);
    }
    CHECK(startsWith(console.execute("set control.gamma 0.001"), "OK"));
    CHECK_FALSE(target.applied_.requires_disarmed);  // Gamma itself may change in flight
}

TEST(ConsoleCommands, TheGroundTiltLimitReachesThePositionLoopForTheNextTakeoff) {
    const std::string a = console.execute("set control.ground_tilt_limit 0.05");
    CHECK_TEXT(startsWith(a, "OK"), a.c_str());
    DOUBLES_EQUAL(0.05, target.applied_.control.position.params.ground_tilt_limit, 0.0);
    CHECK(target.applied_.requires_disarmed);  // it acts at the take-off command
    const std::string b = console.execute("set control.ground_tilt_limit 0.2");
    CHECK_TEXT(startsWith(b, "ERR control.ground_tilt_limit: must be in [0, 0.1] (got 0.2)"),
               b.c_str());
}

TEST(ConsoleCommands, AnUnstablePositionLoopIsRefusedWithItsPole) {
    // x: Kd (Kp + Ki) = 0.15 x 7.392 = 1.11 < m Ki = 2.695 x 0.492 = 1.33.
    CHECK(0.15 * (6.9 + 0.492) < kTeamMass * 0.492);
    const std::string a = console.execute("set control.kd 0.15 7.87 23.3");
    CHECK_TEXT(startsWith(a, "ERR control.kp/ki/kd: eq. 14 is unstable on the x axis: pole at "),
               a.c_str());
    CHECK(contains(a, "Theorem 4"));
    LONGS_EQUAL(0, target.applies_);
    DOUBLES_EQUAL(10.8, store.current().gains.kd.x(), 0.0);
    // Both in one line: the stable pair is reached without the unstable step
    // (0.15 x 7.0 = 1.05 > 2.695 x 0.1 = 0.27).
    const std::string b = console.execute("set control.kd 0.15 7.87 23.3 control.ki 0.1 0.588 2.8");
    CHECK_TEXT(startsWith(b, "OK revision 2"), b.c_str());
    DOUBLES_EQUAL(0.15, store.current().gains.kd.x(), 0.0);
}

TEST(ConsoleCommands, GainsBeyondTheLoopRateAreRefusedByTheSampledCheck) {
    // Hurwitz in continuous time (Kd (Kp + Ki) >> m Ki), but Kd T / m = 1e5 x
    // 0.01 / 2.695 = 371: the 100 Hz loop's pole leaves the unit circle.
    CHECK(1e5 * (1e5 + 0.5) > kTeamMass * 0.5);
    const std::string a =
        console.execute("set control.kp 1e5 1e5 1e5 control.kd 1e5 1e5 1e5 control.ki 0.5 0.5 0.5");
    CHECK_TEXT(startsWith(a,
                          "ERR control.kp/ki/kd: the 100 Hz sampled position loop is unstable "
                          "on the x axis: pole at z = "),
               a.c_str());
    LONGS_EQUAL(0, target.applies_);
}

TEST(ConsoleCommands, AnAttitudeAxisScaleBeyondTheLoopRateIsRefusedByTheSampledCheck) {
    // In the key's range, but Table 2's k_Omega 1.3 times 40 on the pair's
    // pitch moment (0.0167 kg m^2) is a 3100 1/s rate loop: dt k_Omega s / J =
    // 3.1 > 2, outside the unit circle at 1 kHz (control/stability.hpp).
    const std::string a = console.execute("set control.attitude_axis_scale 1 40 1");
    CHECK_TEXT(startsWith(a,
                          "ERR control.k_r/k_omega/attitude_axis_scale: the 1 kHz sampled "
                          "attitude loop is unstable about principal axis 1"),
               a.c_str());
    LONGS_EQUAL(0, target.applies_);
    // The tuned board's 0.3 is taken.
    CHECK(startsWith(console.execute("set control.attitude_axis_scale 1 0.3 1"), "OK"));
}

TEST(ConsoleCommands, BadValuesAreRefusedAndNothingChanges) {
    const char* const bad[] = {
        "set control.kp 7 5.56",
        "set control.kp 7 5.56 35 1",
        "set control.k_r nan",
        "set control.k_r inf",
        "set control.k_r -1",
        "set control.k_r 4x",
        "set control.max_tilt 2",
        "set control.kq 1",
        "set airframe.arm_length 0.2",
        "set control.k_r 4 control.k_r 5",
        "set",
        "frobnicate",
        "get control.nothing",
        "list nothing.",
        "log",
        "set control.accel_match 0 0.5 1",
        "set control.accel_match 1",
        "set control.eso_applied_force 0.5",
        "set control.min_rotor_thrust 6.5",
    };
    for (const char* line : bad) {
        const std::string a = console.execute(line);
        CHECK_TEXT(startsWith(a, "ERR "), (std::string(line) + " -> " + a).c_str());
    }
    LONGS_EQUAL(0, target.applies_);
    LONGS_EQUAL(1, store.revision());
    CHECK(contains(console.execute("set control.k_r nan"), "must be finite"));
    CHECK(contains(console.execute("set control.kp 7 5.56"), "takes 3 values (got 2)"));
    CHECK(contains(console.execute("set airframe.arm_length 0.2"), "boot only"));
    CHECK(contains(console.execute("set control.min_rotor_thrust 6.5"),
                   "below airframe.max_thrust / 4"));
    LONGS_EQUAL(sizeof bad / sizeof bad[0] + 4, console.counters().errors);
}

TEST(ConsoleCommands, TheFollowersRevisionMovesOnlyWithTheirValues) {
    CHECK(startsWith(console.execute("set control.k_r 4"), "OK revision 2"));
    LONGS_EQUAL(1, target.applied_.followers.revision);
    CHECK(startsWith(console.execute("set timeouts.command 0.05"), "OK revision 3"));
    LONGS_EQUAL(3, target.applied_.followers.revision);
    CHECK(target.applied_.followers.machine.command_timeout == 50'000'000);
    CHECK(startsWith(console.execute("set control.k_r 5"), "OK revision 4"));
    LONGS_EQUAL(3, target.applied_.followers.revision);
}

TEST(ConsoleCommands, AWeightChangeRebuildsTheAllocationOffTheRealTimeThread) {
    // w_1 = [0.5, 2, 1, 1]: eq. 27's K for the new W, still an exact right
    // inverse of A (A K = I, Section 3.3), and a different split of the roll
    // torque between the two vehicles than Table 2's [0.5, 10, 1, 1].
    const std::string a = console.execute("set vehicle1.weight 0.5 2 1 1");
    CHECK_TEXT(startsWith(a, "OK revision 2"), a.c_str());
    CHECK(target.applied_.requires_disarmed);
    const control::TeamControllerGains& g = target.applied_.control;
    DOUBLES_EQUAL(2.0, g.weights(1), 0.0);
    DOUBLES_EQUAL(10.0, g.weights(5), 0.0);  // vehicle 2's roll weight unchanged
    // eq. 27 written out for the new W: K = W^-1 A^T (A W^-1 A^T + d I)^-1,
    // d = 0 on the exact branch (det G > epsilon), delta otherwise.
    const control::TeamModel model = control::buildTeamModel(board.team);
    const Eigen::Matrix<double, 6, 8> am = model.effectiveness.leftCols(8);
    const Eigen::Matrix<double, 8, 8> w_inverse = g.weights.head(8).cwiseInverse().asDiagonal();
    const control::Mat6 gram = am * w_inverse * am.transpose();
    const double d = gram.determinant() > board.allocation.epsilon ? 0.0 : board.allocation.delta;
    const Eigen::Matrix<double, 8, 6> expected =
        w_inverse * am.transpose() * (gram + d * control::Mat6::Identity()).inverse();
    CHECK((g.allocation.matrix.topRows(8) - expected).cwiseAbs().maxCoeff() <
          1e-9 * expected.cwiseAbs().maxCoeff());
    const LeaderParams table2 = makeLeaderParams(board);
    CHECK((g.allocation.matrix - table2.control.allocation.matrix).cwiseAbs().maxCoeff() > 1e-3);
    CHECK(g.bounded_allocator.valid());
    // Refused in flight; a vehicle the team does not have is unknown.
    target.armed_ = true;
    CHECK(startsWith(console.execute("set vehicle2.weight 0.5 2 1 1"),
                     "ERR vehicle2.weight: is refused while armed or flying"));
    CHECK(startsWith(console.execute("set vehicle3.weight 1 1 1 1"),
                     "ERR vehicle3.weight: this team has 2 vehicles"));
    CHECK(startsWith(console.execute("get vehicle3.weight"), "ERR vehicle3.weight: unknown"));
    CHECK(console.execute("list vehicle").find("vehicle3") == std::string::npos);
}

TEST(ConsoleCommands, GuardedParametersAreRefusedWhileArmed) {
    target.armed_ = true;
    const std::string a = console.execute("set control.w0 2");
    CHECK_TEXT(startsWith(a, "ERR control.w0: is refused while armed or flying: "), a.c_str());
    CHECK(startsWith(console.execute("set timeouts.command 0.05"), "ERR timeouts.command"));
    // Gains are what one tunes in flight (Remark 6).
    CHECK(startsWith(console.execute("set control.kp 7 5.56 35"), "OK"));
    LONGS_EQUAL(1, target.applies_);
}

TEST(ConsoleCommands, ALeaderThatDidNotTakeTheChangeLeavesTheStoreAsItWas) {
    target.refuse_ = true;
    const std::string a = console.execute("set control.k_r 4");
    STRCMP_EQUAL("ERR not applied: the team armed meanwhile", a.c_str());
    DOUBLES_EQUAL(3.9, store.current().gains.k_r, 0.0);
    LONGS_EQUAL(1, store.revision());
}

TEST(ConsoleCommands, RevertAndDefaults) {
    BoardConfig boot = board;
    boot.gains.k_r = 5.0;  // as if an overlay had set it
    ParamStore overlaid(boot, board);
    ConsoleCommands c(overlaid, target, false);
    CHECK(startsWith(c.execute("set control.kp 7 5.56 35 timeouts.mocap 0.2"), "OK"));
    const std::string r = c.execute("revert");
    CHECK_TEXT(startsWith(r, "OK revision 3"), r.c_str());
    DOUBLES_EQUAL(6.9, overlaid.current().gains.kp.x(), 0.0);
    DOUBLES_EQUAL(0.1, overlaid.current().timeouts.mocap, 0.0);
    DOUBLES_EQUAL(5.0, overlaid.current().gains.k_r, 0.0);
    STRCMP_EQUAL("OK revert: nothing to change", c.execute("revert").c_str());
    CHECK(startsWith(c.execute("defaults"), "OK revision 4"));
    DOUBLES_EQUAL(3.9, overlaid.current().gains.k_r, 0.0);
}

TEST(ConsoleCommands, SettingTheValueInForceIsNoChange) {
    STRCMP_EQUAL("OK no change: every value is already in force",
                 console.execute("set control.k_r 3.9").c_str());
    LONGS_EQUAL(0, target.applies_);
}

TEST(ConsoleCommands, ListGetHelpStatusSaveLog) {
    const std::string l = console.execute("list control.k");
    CHECK_TEXT(startsWith(l, "OK 5 parameters"), l.c_str());  // kp ki kd k_r k_omega
    CHECK(contains(l, "control.k_r = 3.9 N m/rad  (in (0, 1e+300]; next tick)"));
    // 38 team-wide rows (control.ground_tilt_limit made it 38) and the weights of the
    // pair's 2 vehicles.
    CHECK(startsWith(console.execute("list"), "OK 40 parameters"));
    CHECK(startsWith(console.execute("help"), "OK commands"));
    CHECK(startsWith(console.execute("status"), "OK status\nmode disarmed"));
    CHECK(startsWith(console.execute("set control.kp 8 5.56 35"), "OK"));
    STRCMP_EQUAL("OK saved", console.execute("save").c_str());
    DOUBLES_EQUAL(8.0, target.saved_kp_, 0.0);
    STRCMP_EQUAL("OK not logging", console.execute("log stop").c_str());
    CHECK_FALSE(target.logging_);
}

TEST(ConsoleCommands, FlightCommandsOnlyWhereTheBoardFileAllowsThem) {
    CHECK(contains(console.execute("arm"), "console.allow_flight_commands is false"));
    CHECK(target.last_command_ == GroundCommandKind::kNone);
    ConsoleCommands allowed(store, target, true);
    STRCMP_EQUAL("OK sent", allowed.execute("kill").c_str());
    CHECK(target.last_command_ == GroundCommandKind::kKill);
}
