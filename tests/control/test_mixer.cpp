// Per-vehicle X-quadrotor mixer: thrust model, geometry and saturation priority.
#include <cmath>

#include "control/mixer.hpp"

// CppUTest last: its leak detector redefines `new` for everything after it.
#include <CppUTest/TestHarness.h>

using namespace rigidlift::control;

namespace {

// One QDrone: 26 N in total (Table 1), 6.5 N per rotor; arm 0.17 m, so each
// rotor sits at x0 = y0 = 0.17 / sqrt(2) = 0.1202082 m from the axes; k = 0.016 m.
MixerParams qdrone(double thrust_model_factor = 0.5) {
    MixerParams p;
    p.max_thrust = 26.0;
    p.arm_length = 0.17;
    p.yaw_moment_per_thrust = 0.016;
    p.thrust_model_factor = thrust_model_factor;
    return p;
}

constexpr double kY0 = 0.12020815;   // 0.17 sin(45 deg), m
constexpr double kHover = 10.99701;  // m_q g = 1.121 * 9.81, N

double thrustFromCommand(const MixerParams& p, double c) {
    const double k = p.thrust_model_factor;
    return p.max_thrust / 4 * ((1 - k) * c + k * c * c);
}

MixerOutput mix(Mixer& m, double f, double tx, double ty, double tz) {
    MixerInput in;
    in.u << f, tx, ty, tz;
    return m.step(in);
}

}  // namespace

TEST_GROUP(Mixer){};

TEST(Mixer, HoverRoundTripThroughTheCommands) {
    // Pure hover: each rotor carries m_q g / 4 = 2.7492525 N, t = T / 6.5 =
    // 0.4229619; with k = 0.5, 0.5 c^2 + 0.5 c = t gives c = -0.5 + sqrt(0.25 + 2t)
    // = 0.5468638 (by hand).
    const MixerParams p = qdrone();
    Mixer m(p);
    CHECK(m.paramsValid());
    MixerOutput out = mix(m, kHover, 0.0, 0.0, 0.0);
    for (int i = 0; i < 4; ++i) {
        DOUBLES_EQUAL(2.7492525, out.thrust(i), 1e-9);
        DOUBLES_EQUAL(0.5468638, out.command(i), 1e-7);
    }
    CHECK(!out.saturated);

    // With small torques: commands -> thrust model -> A gives back u_i to
    // round-off (1e-12: sums of four terms of a few N).
    const Vec4 u(kHover, 0.03, -0.05, 0.004);
    out = mix(m, u(0), u(1), u(2), u(3));
    CHECK(!out.saturated);
    Vec4 thrust_back;
    for (int i = 0; i < 4; ++i) thrust_back(i) = thrustFromCommand(p, out.command(i));
    DOUBLES_EQUAL(0.0, (m.effectiveness() * thrust_back - u).norm(), 1e-12);
    DOUBLES_EQUAL(0.0, (out.achieved - u).norm(), 1e-12);
    DOUBLES_EQUAL(0.0, out.unallocated.norm(), 1e-12);
}

TEST(Mixer, DefaultLayoutIsPx4QuadX) {
    // Body z up, x forward, y left. Rotor 1 front-right CCW, 2 rear-left CCW,
    // 3 front-left CW, 4 rear-right CW. A positive roll torque (about +x) lifts
    // the left side (2, 3); positive pitch (about +y, left) lifts the rear
    // (2, 4), since tau_y = -x T; positive yaw (about +z up, counter-clockwise)
    // needs the CW rotors' reaction torque (3, 4).
    Mixer m(qdrone());
    const Vec4 base = Vec4::Constant(kHover / 4);
    const Vec4 roll = mix(m, kHover, 0.1, 0, 0).thrust - base;
    const Vec4 pitch = mix(m, kHover, 0, 0.1, 0).thrust - base;
    const Vec4 yaw = mix(m, kHover, 0, 0, 0.01).thrust - base;
    // Each is tau / (4 lever): 0.1 / (4 * 0.1202082) = 0.2079726 N; 0.01 / (4 * 0.016) = 0.15625 N.
    const double r = 0.1 / (4 * kY0), z = 0.01 / (4 * 0.016);
    const Vec4 roll_expected(-r, r, r, -r), pitch_expected(-r, r, -r, r),
        yaw_expected(-z, -z, z, z);
    DOUBLES_EQUAL(0.0, (roll - roll_expected).norm(), 1e-7);
    DOUBLES_EQUAL(0.0, (pitch - pitch_expected).norm(), 1e-7);
    DOUBLES_EQUAL(0.0, (yaw - yaw_expected).norm(), 1e-9);
}

TEST(Mixer, YawGivesFirst) {
    // Hover with tau_x = 0.1 N m and tau_z = 0.5 N m. Roll moves the left rotors
    // up and the right ones down by 0.2079726 N. Yaw adds -+tau_z / (4k) to the
    // CCW / CW pair; rotor 1 (right, CCW) is the first to hit zero, so the yaw
    // that fits is 4k (f/4 - tau_x / (4 y0)) = k (f - tau_x / y0)
    // = 0.016 (10.99701 - 0.8318903) = 0.1626419 N m (by hand).
    Mixer m(qdrone());
    const MixerOutput out = mix(m, kHover, 0.1, 0.0, 0.5);
    CHECK(out.saturated);
    CHECK(out.yaw_saturated);
    CHECK(!out.roll_pitch_saturated);
    CHECK(!out.thrust_saturated);
    DOUBLES_EQUAL(kHover, out.achieved(0), 1e-12);
    DOUBLES_EQUAL(0.1, out.achieved(1), 1e-12);
    DOUBLES_EQUAL(0.0, out.achieved(2), 1e-12);
    DOUBLES_EQUAL(0.1626419, out.achieved(3), 1e-7);
    DOUBLES_EQUAL(0.5 - 0.1626419, out.unallocated(3), 1e-7);
    DOUBLES_EQUAL(0.1626419 / 0.5, out.yaw_scale, 1e-7);
    DOUBLES_EQUAL(0.0, out.thrust(0), 1e-12);
}

TEST(Mixer, RollBeyondCapacityKeepsThrustAndDirection) {
    // tau = [5, 1, 0.3] N m at hover. The rotor that both roll and pitch push
    // down is 1 (front-right): f/4 - tau_x/(4 y0) - tau_y/(4 x0) hits 0 at
    // lambda = f y0 / (|tau_x| + |tau_y|) = 10.99701 * 0.1202082 / 6 = 0.2203217.
    // Thrust is kept exactly, roll and pitch scale together, and yaw has no
    // room left (rotor 1 sits at zero), so it is dropped entirely.
    Mixer m(qdrone());
    const MixerOutput out = mix(m, kHover, 5.0, 1.0, 0.3);
    const double lambda = 0.2203217;
    CHECK(out.roll_pitch_saturated);
    CHECK(out.yaw_saturated);
    CHECK(!out.thrust_saturated);
    DOUBLES_EQUAL(lambda, out.roll_pitch_scale, 1e-7);
    DOUBLES_EQUAL(kHover, out.achieved(0), 1e-12);
    DOUBLES_EQUAL(5.0 * lambda, out.achieved(1), 1e-6);
    DOUBLES_EQUAL(1.0 * lambda, out.achieved(2), 1e-6);
    DOUBLES_EQUAL(out.achieved(1) / 5.0, out.achieved(2) / 1.0, 1e-12);  // direction kept
    DOUBLES_EQUAL(0.0, out.yaw_scale, 1e-12);
    DOUBLES_EQUAL(0.3, out.unallocated(3), 1e-12);
    CHECK(out.thrust.minCoeff() >= 0.0 && out.thrust.maxCoeff() <= 6.5);
}

TEST(Mixer, ThrustAboveCapacityIsClampedAndReported) {
    // 40 N asked, 26 N possible: all four rotors at 6.5 N, no torque room.
    Mixer m(qdrone());
    const MixerOutput out = mix(m, 40.0, 0.2, 0.0, 0.0);
    CHECK(out.thrust_saturated);
    CHECK(out.roll_pitch_saturated);
    DOUBLES_EQUAL(26.0, out.achieved(0), 1e-12);
    DOUBLES_EQUAL(14.0, out.unallocated(0), 1e-12);
    DOUBLES_EQUAL(0.2, out.unallocated(1), 1e-12);
    for (int i = 0; i < 4; ++i) DOUBLES_EQUAL(1.0, out.command(i), 1e-12);
    // A negative thrust demand gives zero thrust: rotors cannot push down.
    const MixerOutput down = mix(m, -3.0, 0.0, 0.0, 0.0);
    CHECK(down.thrust_saturated);
    DOUBLES_EQUAL(0.0, down.thrust.norm(), 0.0);
}

TEST(Mixer, ThrustModelInversion) {
    // Hand values: k = 0: c = t. k = 0.5, t = 0.5: 0.5 c^2 + 0.5 c = 0.5, i.e.
    // c^2 + c - 1 = 0, c = (sqrt 5 - 1) / 2 = 0.6180340. k = 1, t = 0.25: c = 0.5.
    DOUBLES_EQUAL(0.3, Mixer(qdrone(0.0)).commandFromThrust(0.3 * 6.5), 1e-15);
    DOUBLES_EQUAL(0.6180340, Mixer(qdrone(0.5)).commandFromThrust(0.5 * 6.5), 1e-7);
    DOUBLES_EQUAL(0.5, Mixer(qdrone(1.0)).commandFromThrust(0.25 * 6.5), 1e-15);
    // Round trip over [0, 1] for the three models; the conjugate form has no
    // cancellation, so 1e-14. Out of range thrusts clamp to [0, 1].
    for (const double k : {0.0, 0.5, 1.0}) {
        const MixerParams p = qdrone(k);
        const Mixer m(p);
        for (int j = 0; j <= 100; ++j) {
            const double c = j / 100.0;
            DOUBLES_EQUAL(c, m.commandFromThrust(thrustFromCommand(p, c)), 1e-14);
        }
        DOUBLES_EQUAL(0.0, m.commandFromThrust(-1.0), 0.0);
        DOUBLES_EQUAL(1.0, m.commandFromThrust(100.0), 0.0);
    }
}

TEST(Mixer, InvalidParamsAndNonFiniteInputFault) {
    Mixer m(qdrone());
    const MixerOutput good = mix(m, kHover, 0.01, 0.0, 0.0);
    const MixerOutput bad = mix(m, NAN, 0.0, 0.0, 0.0);
    CHECK(bad.fault);
    DOUBLES_EQUAL(0.0, (bad.thrust - good.thrust).norm(), 0.0);
    MixerParams p = qdrone();
    p.thrust_model_factor = 1.5;
    CHECK(!Mixer(p).paramsValid());
    p = qdrone();
    p.rotor_spin = {1, 1, 1, 1};  // no yaw authority: singular
    CHECK(!Mixer(p).paramsValid());
    p = qdrone();
    // Front rotors (1, 3) one way, rear (2, 4) the other: the yaw row (-s k) is
    // then parallel to the pitch row (-x), so the layout is singular.
    p.rotor_spin = {1, -1, 1, -1};
    CHECK(!Mixer(p).paramsValid());
}

TEST(Mixer, ExactWhenFeasibleReproducesThrustsTheSequentialPriorityWouldScale) {
    // Rotor thrusts within [0, 6.5 N] whose roll/pitch part alone would push a
    // rotor past its limit, and whose yaw part brings it back: the sequential
    // priority scales roll/pitch, the exact path returns the thrusts as sent.
    MixerParams p = qdrone(0.0);
    Mixer sequential(p);
    p.exact_when_feasible = true;
    Mixer exact(p);
    // One rotor high, three low: roll/pitch alone would scale by 0.6 (worked
    // through M^-1 by hand: base 1.825 N each, roll/pitch +-3.05 N on rotors 1 and 2, yaw the
    // rest).
    const Vec4 thrusts(6.4, 0.3, 0.3, 0.3);
    MixerInput in;
    in.u = exact.effectiveness() * thrusts;
    const MixerOutput a = exact.step(in);
    CHECK((a.thrust - thrusts).cwiseAbs().maxCoeff() < 1e-12);
    CHECK_FALSE(a.saturated);
    const MixerOutput b = sequential.step(in);
    CHECK(b.saturated);  // the sequential path scaled what it did not need to
    // Outside the bounds the exact path falls back to the priority.
    in.u(1) = 10.0;
    CHECK(exact.step(in).saturated);
}
