// The mode machine, exhaustively: every mode x every condition set x every command.
#include "firmware/modes.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::firmware;

namespace {

ModeConditions fromBits(unsigned bits) {
    ModeConditions c;
    c.imu_healthy = bits & 1u;
    c.mocap_fresh = bits & 2u;
    c.estimator_converged = bits & 4u;
    c.followers_ok = bits & 8u;
    c.landed = bits & 16u;
    c.escs_ok = bits & 32u;
    c.followers_configured = bits & 64u;
    return c;
}

constexpr Mode kModes[] = {Mode::kDisarmed, Mode::kArmed, Mode::kFlying, Mode::kLanding,
                           Mode::kFailsafe};
constexpr GroundCommandKind kCommands[] = {GroundCommandKind::kNone,    GroundCommandKind::kArm,
                                           GroundCommandKind::kTakeoff, GroundCommandKind::kLand,
                                           GroundCommandKind::kDisarm,  GroundCommandKind::kKill};

}  // namespace

TEST_GROUP(Modes){};

TEST(Modes, EveryCombinationObeysTheSafetyRules) {
    int cases = 0;
    for (Mode m : kModes) {
        for (unsigned bits = 0; bits < 128; ++bits) {
            const ModeConditions c = fromBits(bits);
            const bool all_ok = c.imu_healthy && c.mocap_fresh && c.estimator_converged &&
                                c.followers_ok && c.escs_ok && c.followers_configured;
            const bool flight_ok = c.imu_healthy && c.mocap_fresh && c.followers_ok && c.escs_ok;
            for (GroundCommandKind cmd : kCommands) {
                const Mode next = nextMode(m, c, cmd);
                ++cases;
                // Kill always stops the motors.
                if (cmd == GroundCommandKind::kKill) CHECK(next == Mode::kDisarmed);
                // Motors start only by an arm command with every pre-arm check passing.
                if (m == Mode::kDisarmed && next != Mode::kDisarmed) {
                    CHECK(cmd == GroundCommandKind::kArm && all_ok && next == Mode::kArmed);
                }
                // Take-off only from armed, by command.
                if (next == Mode::kFlying && m != Mode::kFlying) {
                    CHECK(m == Mode::kArmed && cmd == GroundCommandKind::kTakeoff && all_ok);
                }
                // In the air a failed condition always leads to failsafe (or disarmed when on the
                // ground / killed).
                if ((m == Mode::kFlying || m == Mode::kLanding) && !flight_ok &&
                    cmd != GroundCommandKind::kKill) {
                    CHECK(next == Mode::kFailsafe ||
                          (m == Mode::kLanding && c.landed && next == Mode::kDisarmed));
                }
                // Failsafe is latched until landed or killed.
                if (m == Mode::kFailsafe && cmd != GroundCommandKind::kKill) {
                    CHECK(next == (c.landed ? Mode::kDisarmed : Mode::kFailsafe));
                }
                // A disarm command never stops the motors in the air.
                if (airborneMode(m) && cmd == GroundCommandKind::kDisarm)
                    CHECK(next != Mode::kDisarmed || c.landed);
                // The followers' parameters are a pre-arm check only: in the air
                // their state never changes the next mode.
                if (airborneMode(m)) {
                    ModeConditions other = c;
                    other.followers_configured = !c.followers_configured;
                    CHECK(nextMode(m, other, cmd) == next);
                    CHECK_EQUAL(0, inFlightFailures(c) & kFailParams);
                }
            }
        }
    }
    CHECK_EQUAL(5 * 128 * 6, cases);
}

TEST(Modes, NominalMissionSequence) {
    ModeConditions ok = fromBits(15 | 32 | 64);
    Mode m = Mode::kDisarmed;
    m = nextMode(m, ok, GroundCommandKind::kArm);
    CHECK(m == Mode::kArmed);
    m = nextMode(m, ok, GroundCommandKind::kNone);
    CHECK(m == Mode::kArmed);
    m = nextMode(m, ok, GroundCommandKind::kTakeoff);
    CHECK(m == Mode::kFlying);
    m = nextMode(m, ok, GroundCommandKind::kLand);
    CHECK(m == Mode::kLanding);
    m = nextMode(m, ok, GroundCommandKind::kNone);
    CHECK(m == Mode::kLanding);
    ok.landed = true;
    m = nextMode(m, ok, GroundCommandKind::kNone);
    CHECK(m == Mode::kDisarmed);
}

TEST(Modes, PreArmFailuresNameTheCause) {
    ModeConditions c = fromBits(15 | 32 | 64);
    CHECK_EQUAL(0, preArmFailures(c));
    c.mocap_fresh = false;
    CHECK_EQUAL(kFailMocap, preArmFailures(c));
    c.estimator_converged = false;
    CHECK_EQUAL(kFailMocap | kFailEstimator, preArmFailures(c));
    CHECK_EQUAL(kFailMocap, inFlightFailures(c));  // convergence is a pre-arm check only
    CHECK(nextMode(Mode::kDisarmed, c, GroundCommandKind::kArm) == Mode::kDisarmed);
    c.mocap_fresh = c.estimator_converged = true;
    c.escs_ok = false;  // an ESC fault: refused on the ground, failsafe in the air
    CHECK_EQUAL(kFailEsc, preArmFailures(c));
    CHECK_EQUAL(kFailEsc, inFlightFailures(c));
    CHECK(nextMode(Mode::kDisarmed, c, GroundCommandKind::kArm) == Mode::kDisarmed);
    CHECK(nextMode(Mode::kFlying, c, GroundCommandKind::kNone) == Mode::kFailsafe);
    c.escs_ok = true;
    c.followers_configured = false;  // a follower has not confirmed the pushed parameters
    CHECK_EQUAL(kFailParams, preArmFailures(c));
    CHECK_EQUAL(0, inFlightFailures(c));  // never a failsafe in the air
    CHECK(nextMode(Mode::kDisarmed, c, GroundCommandKind::kArm) == Mode::kDisarmed);
    CHECK(nextMode(Mode::kFlying, c, GroundCommandKind::kNone) == Mode::kFlying);
    CHECK(nextMode(Mode::kLanding, c, GroundCommandKind::kNone) == Mode::kLanding);
    CHECK_EQUAL(0x3F, kAllFailureBits);
    STRCMP_EQUAL("failsafe", modeName(Mode::kFailsafe));
    STRCMP_EQUAL("disarmed", modeName(Mode::kDisarmed));
}
