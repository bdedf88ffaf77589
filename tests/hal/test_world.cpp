// The simulated world: eqs. 1-4 with rotors, ground, and the IMU truth.
#include <cmath>

#include "control/team_model.hpp"
#include "hal/host/world.hpp"
#include "world_fixtures.hpp"

// CppUTest last: its leak detector redefines `new` for everything after it.
#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::hal;
using namespace rigidlift::hal::host;
using control::TeamDescription;

namespace {

constexpr double kG = 9.81;

using test::pairTeam;

// Same thrust on all 8 rotors (kf = 0: thrust = 10 N * c).
void allRotors(World& w, double rotor_thrust, bool armed = true) {
    const double c = rotor_thrust / 10.0;
    for (int i = 0; i < w.vehicleCount(); ++i) w.setRotorCommands(i, {c, c, c, c}, armed);
}

double orthonormalityError(const Mat3& r) {
    return (r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff();
}

}  // namespace

TEST_GROUP(World){};

TEST(World, MassPropertiesMatchHandComputationAndTheControlModel) {
    const MassProperties p = massProperties(pairTeam());
    DOUBLES_EQUAL(3.0, p.mass, 1e-15);
    DOUBLES_EQUAL(0.0, p.com_design.norm(), 1e-15);
    const Mat3 expected = Vec3(0.62, 0.12, 0.74).asDiagonal();
    DOUBLES_EQUAL(0.0, (p.inertia - expected).cwiseAbs().maxCoeff(), 1e-15);

    // Two independent codes of Appendix A must agree on a tilted, offset team.
    TeamDescription t = pairTeam();
    t.payload_center = Vec3(0.03, -0.02, 0.1);
    t.vehicles[0].rotation = control::rotationFromRollPitchYaw(0.1, -0.2, 0.7);
    t.vehicles[1].rotation = control::rotationFromRollPitchYaw(-0.3, 0.05, -1.0);
    const MassProperties q = massProperties(t);
    const control::TeamModel m = control::buildTeamModel(t);
    DOUBLES_EQUAL(0.0, (q.com_design - m.com_design).norm(), 1e-15);
    DOUBLES_EQUAL(0.0, (q.inertia - m.inertia).cwiseAbs().maxCoeff(), 1e-14);
    DOUBLES_EQUAL(0.0, (q.offsets[1] - m.offsets[1]).norm(), 1e-15);
}

TEST(World, TrueTeamAppliesTheDefaultErrors) {
    const TeamDescription nominal = pairTeam();
    const SimParams params;
    const TeamDescription t = trueTeam(nominal, params, 7);
    const MassProperties pn = massProperties(nominal);
    const MassProperties pt = massProperties(t);
    DOUBLES_EQUAL(1.02 * pn.mass, pt.mass, 1e-12);
    // The total CoM moves 3 mm along (1, 1, 0)/sqrt(2).
    const Vec3 shift = pt.com_design - pn.com_design;
    DOUBLES_EQUAL(0.003, shift.norm(), 1e-12);
    DOUBLES_EQUAL(shift.x(), shift.y(), 1e-15);
    // Each mounting is off by exactly +-0.005 rad in roll, pitch and yaw.
    for (int i = 0; i < 2; ++i) {
        const Vec3 rpy = control::rollPitchYawFromRotation(
            nominal.vehicles[i].rotation.transpose() * t.vehicles[i].rotation);
        for (int k = 0; k < 3; ++k) DOUBLES_EQUAL(0.005, std::abs(rpy[k]), 1e-12);
    }
}

TEST(World, RotorThrustCurveIsPx4ThrustModel) {
    // (max/4)((1 - kf) c + kf c^2) with max/4 = 6.5 N.
    DOUBLES_EQUAL(6.5 * 0.5, rotorThrust(0.5, 6.5, 0.0), 1e-15);
    DOUBLES_EQUAL(6.5 * (0.5 * 0.5 + 0.5 * 0.25), rotorThrust(0.5, 6.5, 0.5), 1e-15);
    DOUBLES_EQUAL(6.5 * 0.25, rotorThrust(0.5, 6.5, 1.0), 1e-15);
    DOUBLES_EQUAL(6.5, rotorThrust(1.7, 6.5, 0.3), 1e-15);  // the per-rotor limit
    DOUBLES_EQUAL(0.0, rotorThrust(-0.2, 6.5, 0.3), 0.0);
    DOUBLES_EQUAL(0.0, rotorThrust(std::nan(""), 6.5, 0.3), 0.0);
}

TEST(World, HoverThrustKeepsTheTeamStill) {
    World w(pairTeam(), SimParams{}, Vec3(1.0, 2.0, 0.0), 0.3);
    w.setState(Vec3(1.0, 2.0, 1.5), Vec3::Zero(), control::rotationFromRollPitchYaw(0, 0, 0.3),
               Vec3::Zero());
    allRotors(w, 3.0 * kG / 8.0);
    w.settleMotors();
    for (int k = 0; k < 10000; ++k) w.step();
    // With the lag settled the symmetric thrusts balance m g exactly and give
    // no torque (quad-X: roll/pitch arms cancel, two CCW against two CW), so
    // only round-off acts: |a| <~ 10 ulp g = 2e-14 m/s^2, i.e. over T = 10 s
    // a drift of a T^2 / 2 ~ 1e-12 m and rates ~ 1e-13 rad/s. 1e-9 bounds it.
    CHECK(!w.onGround());
    DOUBLES_EQUAL(0.0, (w.position() - Vec3(1.0, 2.0, 1.5)).norm(), 1e-9);
    DOUBLES_EQUAL(0.0, w.velocity().norm(), 1e-9);
    DOUBLES_EQUAL(0.0, w.angularVelocity().norm(), 1e-9);
    DOUBLES_EQUAL(0.3, w.yaw(), 1e-9);
}

TEST(World, HoverFromRestWithTheLagLiftsOffWhenThrustPassesWeight) {
    // A command for 1.2 m g from rest: T(t) = 1.2 m g (1 - e^{-t/tau}) passes
    // m g at t* = tau ln 6 = 0.03584 s (tau = 0.02 s).
    World w(pairTeam(), SimParams{}, Vec3::Zero(), 0.0);
    allRotors(w, 1.2 * 3.0 * kG / 8.0);
    const double t_star = 0.02 * std::log(6.0);
    bool seen_ground_before = false;
    bool seen_air_after = false;
    for (int k = 0; k < 100; ++k) {
        w.step();
        if (w.time() < t_star - 0.001) seen_ground_before = w.onGround();
        if (w.time() > t_star + 0.001) seen_air_after = !w.onGround();
        if (w.time() < t_star - 0.001) CHECK(w.onGround());
        if (w.time() > t_star + 0.001) CHECK(!w.onGround());
    }
    CHECK(seen_ground_before);
    CHECK(seen_air_after);
}

TEST(World, RestingTeamCannotFallThroughTheGround) {
    TeamDescription t = pairTeam();
    t.vehicles[0].rotation = control::rotationFromRollPitchYaw(0.1, 0.0, 0.0);
    World w(t, SimParams{}, Vec3(0.5, -0.5, 0.2), 1.0);
    const Mat3 r0 = w.rotation();
    for (int k = 0; k < 1000; ++k) w.step();  // zero thrust: nothing moves
    allRotors(w, 0.99 * 3.0 * kG / 8.0);      // just under the weight
    for (int k = 0; k < 1000; ++k) w.step();
    CHECK(w.onGround());
    CHECK(!w.crashed());
    DOUBLES_EQUAL(0.0, (w.position() - Vec3(0.5, -0.5, 0.2)).norm(), 0.0);
    DOUBLES_EQUAL(0.0, w.velocity().norm(), 0.0);
    DOUBLES_EQUAL(0.0, (w.rotation() - r0).norm(), 0.0);
    // On the ground the IMU feels the normal force: +g along world z, seen
    // through R^T and R_i^T: vehicle 0 rolled 0.1 reads (0, g sin 0.1, g cos 0.1).
    const ImuTruth imu = w.imuTruth(0);
    DOUBLES_EQUAL(0.0, imu.accel.x(), 1e-12);
    DOUBLES_EQUAL(kG * std::sin(0.1), imu.accel.y(), 1e-12);
    DOUBLES_EQUAL(kG * std::cos(0.1), imu.accel.z(), 1e-12);
    DOUBLES_EQUAL(0.0, imu.gyro.norm(), 0.0);
}

TEST(World, LiftOffAcceleratesAtNetForceOverMass) {
    World w(pairTeam(), SimParams{}, Vec3::Zero(), 0.0);
    allRotors(w, 1.25 * 3.0 * kG / 8.0);
    w.settleMotors();
    for (int k = 0; k < 1000; ++k) w.step();
    // a = (T - m g)/m = 0.25 g, constant: the scheme integrates a constant
    // force exactly, so z = a t^2 / 2 and v = a t to round-off at t = 1 s.
    const double a = (1.25 * 3.0 * kG - 3.0 * kG) / 3.0;
    CHECK(!w.onGround());
    DOUBLES_EQUAL(0.5 * a, w.position().z(), 1e-10);
    DOUBLES_EQUAL(a, w.velocity().z(), 1e-10);
    DOUBLES_EQUAL(a, w.acceleration().z(), 1e-12);
    DOUBLES_EQUAL(0.0, w.position().head<2>().norm(), 1e-12);
}

TEST(World, RotorThrustDifferencesGiveJInverseTau) {
    // Vehicle 0 (at y = +0.5): front rotors 1, 3 at +dT, rear 2, 4 at -dT.
    // Hubs at x = +-d, d = 0.15/sqrt(2); tau_y = sum(-x_k T_k) = -4 d dT; the
    // roll arms (y = -d, +d, +d, -d) and the spin-weighted yaw terms cancel.
    // J is diagonal (see pairTeam), Omega = 0, so Omega-dot = J^-1 tau:
    // -4 * 0.1060660 * 0.5 / 0.12 = -1.767767 rad/s^2 about y.
    World w(pairTeam(), SimParams{}, Vec3::Zero(), 0.0);
    w.setState(Vec3(0, 0, 5), Vec3::Zero(), Mat3::Identity(), Vec3::Zero());
    const double hover = 3.0 * kG / 8.0, dt = 0.5;
    allRotors(w, hover);
    w.setRotorCommands(
        0, {(hover + dt) / 10, (hover - dt) / 10, (hover + dt) / 10, (hover - dt) / 10}, true);
    w.settleMotors();
    const double d = 0.15 / std::sqrt(2.0);
    const double expected = -4.0 * d * dt / 0.12;
    DOUBLES_EQUAL(expected, w.angularAcceleration().y(), 1e-12);
    DOUBLES_EQUAL(0.0, w.angularAcceleration().x(), 1e-12);
    DOUBLES_EQUAL(0.0, w.angularAcceleration().z(), 1e-12);
    // About a principal axis Omega x J Omega = 0: the rate grows linearly.
    for (int k = 0; k < 100; ++k) w.step();
    DOUBLES_EQUAL(expected * 0.1, w.angularVelocity().y(), 1e-12);

    // Yaw: CW rotors 3, 4 at +dT, CCW 1, 2 at -dT. tau_z = -sum spin k T
    // = 4 k dT = 4 * 0.016 * 0.5 = 0.032 N m, positive (yaw left, z up).
    World y(pairTeam(), SimParams{}, Vec3::Zero(), 0.0);
    y.setState(Vec3(0, 0, 5), Vec3::Zero(), Mat3::Identity(), Vec3::Zero());
    allRotors(y, hover);
    y.setRotorCommands(
        1, {(hover - dt) / 10, (hover - dt) / 10, (hover + dt) / 10, (hover + dt) / 10}, true);
    y.settleMotors();
    DOUBLES_EQUAL(4.0 * 0.016 * dt / 0.74, y.angularAcceleration().z(), 1e-12);
    DOUBLES_EQUAL(0.0, y.angularAcceleration().head<2>().norm(), 1e-12);
}

TEST(World, EqualThrustsTorqueAboutTheTrueCom) {
    // Payload moved to x = 0.1: C = (0.1/3, 0, 0). Equal thrust T on all
    // rotors pushes at vehicle CoMs 1/30 m behind C:
    // tau_y = -x F_z = (1/30)(8 T). With r_p = (1/15, 0, 0), r_i = (-1/30, +-0.5, 0)
    // (products of inertia cancel): Jyy = 0.1 + 1/225 + 2 (0.01 + 1/900) = 0.12 + 6/900.
    TeamDescription t = pairTeam();
    t.payload_center = Vec3(0.1, 0.0, 0.0);
    World w(t, SimParams{}, Vec3::Zero(), 0.0);
    w.setState(Vec3(0, 0, 5), Vec3::Zero(), Mat3::Identity(), Vec3::Zero());
    allRotors(w, 3.0);
    w.settleMotors();
    const double jyy = 0.12 + 6.0 / 900.0;
    DOUBLES_EQUAL(8.0 * 3.0 / 30.0 / jyy, w.angularAcceleration().y(), 1e-12);
    DOUBLES_EQUAL(0.0, w.angularAcceleration().x(), 1e-12);
}

TEST(World, MotorLagStepReaches63PercentAtTau) {
    // Exact discretisation: T(n dt) = T* (1 - e^{-n dt/tau}) for any dt, so
    // with 1 ms steps or 0.25 ms substeps T(tau) = (1 - 1/e) T* to round-off.
    for (int substeps : {1, 4}) {
        SimParams p;
        p.physics_substeps = substeps;
        World w(pairTeam(), p, Vec3::Zero(), 0.0);
        w.setRotorCommands(0, {0.6, 0.6, 0.6, 0.6}, true);
        for (int k = 0; k < 20; ++k) w.step();  // tau = 0.02 s
        DOUBLES_EQUAL(6.0 * (1.0 - std::exp(-1.0)), w.rotorThrustState(0, 2), 1e-12);
        DOUBLES_EQUAL(0.0, w.rotorThrustState(1, 2), 0.0);  // vehicle 1 untouched
        // Disarm spins down through the lag; kill stops at once.
        w.setRotorCommands(0, {0.6, 0.6, 0.6, 0.6}, false);
        w.step();
        const double expect = 6.0 * (1.0 - std::exp(-1.0)) * std::exp(-0.05);
        DOUBLES_EQUAL(expect, w.rotorThrustState(0, 0), 1e-12);
        w.kill(0);
        DOUBLES_EQUAL(0.0, w.rotorThrustState(0, 0), 0.0);
    }
}

TEST(World, HundredSecondsOfTumblingStayOnSo3AndConserveEnergyAndMomentum) {
    // Torque-free, gravity-free tumbling of an asymmetric J with products of
    // inertia (tilted vehicle, offset payload), |Omega| = 2.3 rad/s.
    TeamDescription t = pairTeam(0.0);
    t.payload_center = Vec3(0.05, 0.02, 0.1);
    t.vehicles[0].rotation = control::rotationFromRollPitchYaw(0.3, 0.1, 0.2);
    World w(t, SimParams{}, Vec3::Zero(), 0.0);
    const Vec3 w0(1.0, 0.5, -2.0);
    w.setState(Vec3(0, 0, 1), Vec3::Zero(), Mat3::Identity(), w0);
    const Mat3 j = w.mass().inertia;
    const double e0 = 0.5 * w0.dot(j * w0);
    const Vec3 l0 = j * w0;  // world-frame angular momentum, R = I at start
    double worst = 0.0;
    for (int k = 0; k < 100000; ++k) {  // 100 s at 1 kHz
        w.step();
        worst = std::max(worst, orthonormalityError(w.rotation()));
    }
    // The unit quaternion is renormalised every substep: R^T R = I to round-off.
    CHECK(worst < 1e-12);
    DOUBLES_EQUAL(1.0, w.rotation().determinant(), 1e-12);
    // Bounds from the integrators' orders, with w = 5 rad/s above every
    // frequency of this motion (|Omega| and the nutation rate), h = 1 ms,
    // T = 100 s: RK4 on eq. 4 (global order 4): T w (h w)^4 = 3e-7 relative.
    // The attitude step (Simpson + Hermite mid-rate + coning term, local
    // order >= 4, global >= 3): T w (h w)^3 = 6e-5. A first-order method
    // would miss both by T w (h w) = 2.5.
    const Vec3 om = w.angularVelocity();
    DOUBLES_EQUAL(1.0, 0.5 * om.dot(j * om) / e0, 3e-7);
    const Vec3 l = w.rotation() * (j * om);
    CHECK((l - l0).norm() / l0.norm() < 6e-5);
    CHECK(!w.crashed());
}

TEST(World, LeverArmSpecificForceWhileSpinning) {
    // Free fall (rotors off) spinning at 2 rad/s about z: at C the specific
    // force is zero; vehicle 0 at r = (0, 0.5, 0) feels the centripetal
    // Omega x (Omega x r) = -w^2 r = (0, -2, 0) m/s^2. Vehicle 1 at (0, -0.5, 0)
    // is yawed 90 deg: (0, +2, 0) in xyz reads as R_i^T (0, 2, 0) = (2, 0, 0).
    TeamDescription t = pairTeam();
    t.vehicles[1].rotation = control::rotationFromRollPitchYaw(0.0, 0.0, M_PI_2);
    World w(t, SimParams{}, Vec3::Zero(), 0.0);
    w.setState(Vec3(0, 0, 100), Vec3::Zero(), Mat3::Identity(), Vec3(0.0, 0.0, 2.0));
    for (int k = 0; k < 500; ++k) {
        w.step();
        const ImuTruth a = w.imuTruth(0);
        const ImuTruth b = w.imuTruth(1);
        DOUBLES_EQUAL(0.0, (a.accel - Vec3(0.0, -2.0, 0.0)).norm(), 1e-12);
        DOUBLES_EQUAL(0.0, (b.accel - Vec3(2.0, 0.0, 0.0)).norm(), 1e-12);
        DOUBLES_EQUAL(0.0, (a.gyro - Vec3(0.0, 0.0, 2.0)).norm(), 1e-12);
    }
}

TEST(World, GentleLandingIsRecordedAndHardOneIsACrash) {
    // Dropped from h above the ground: v = sqrt(2 g h) at contact, recorded at
    // the end of the crossing step, so up to g dt = 0.01 m/s more.
    World soft(pairTeam(), SimParams{}, Vec3::Zero(), 0.4);
    soft.setState(Vec3(0, 0, 0.2), Vec3::Zero(), control::rotationFromRollPitchYaw(0.1, 0, 0.4),
                  Vec3::Zero());
    for (int k = 0; k < 1000; ++k) soft.step();
    CHECK(soft.onGround());
    CHECK(!soft.crashed());
    CHECK_EQUAL(1, soft.touchdownCount());
    DOUBLES_EQUAL(std::sqrt(2 * kG * 0.2), soft.lastTouchdown().vertical_speed, kG * 0.001);
    DOUBLES_EQUAL(0.1, soft.lastTouchdown().tilt, 1e-12);
    DOUBLES_EQUAL(0.0, soft.tilt(), 1e-12);  // settled level, yaw kept
    DOUBLES_EQUAL(0.4, soft.yaw(), 1e-12);
    DOUBLES_EQUAL(0.0, soft.position().z(), 0.0);

    World hard(pairTeam(), SimParams{}, Vec3::Zero(), 0.0);  // 1 m: 4.43 m/s > 3
    hard.setState(Vec3(0, 0, 1.0), Vec3::Zero(), Mat3::Identity(), Vec3::Zero());
    for (int k = 0; k < 1000; ++k) hard.step();
    CHECK(hard.crashReason() == CrashReason::kHardLanding);

    World tilted(pairTeam(), SimParams{}, Vec3::Zero(), 0.0);  // 1.0 rad > 0.8
    tilted.setState(Vec3(0, 0, 0.05), Vec3::Zero(), control::rotationFromRollPitchYaw(1.0, 0, 0),
                    Vec3::Zero());
    for (int k = 0; k < 1000; ++k) tilted.step();
    CHECK(tilted.crashReason() == CrashReason::kTiltedLanding);
}

TEST(World, ASlopedGroundHoldsTheTeamOnItsTiltAtTheStartAndAfterATouchDown) {
    SimParams p;
    p.ground_roll = 0.05;
    p.ground_pitch = -0.03;
    World w(pairTeam(), p, Vec3::Zero(), 0.7);
    const Mat3 ground = control::rotationFromRollPitchYaw(0.0, -0.03, 0.0) *
                        control::rotationFromRollPitchYaw(0.05, 0.0, 0.0);
    const Mat3 rest = ground * control::rotationFromRollPitchYaw(0.0, 0.0, 0.7);
    CHECK((w.rotation() - rest).norm() < 1e-12);
    // The normal force, seen from the body: R^T g z_I (vehicle 1 of the fixture is mounted level).
    allRotors(w, 0.5 * 3.0 * kG / 8.0);  // half the weight: still resting
    for (int k = 0; k < 500; ++k) w.step();
    CHECK(w.onGround());
    CHECK((w.rotation() - rest).norm() < 1e-12);
    const Vec3 expected = rest.transpose() * Vec3(0, 0, kG);
    const ImuTruth imu = w.imuTruth(1);
    CHECK((w.mounting(1) * imu.accel - expected).norm() < 1e-9);
    // Dropped from 0.2 m level: it lands back on the slope, its yaw kept to
    // second order in the tilt (0.05 x 0.03 rad).
    allRotors(w, 0.0);
    w.setState(Vec3(0, 0, 0.2), Vec3::Zero(), control::rotationFromRollPitchYaw(0, 0, 0.7),
               Vec3::Zero());
    for (int k = 0; k < 1000; ++k) w.step();
    CHECK(w.onGround());
    CHECK(!w.crashed());
    DOUBLES_EQUAL(std::acos(std::cos(0.05) * std::cos(0.03)), w.tilt(), 1e-9);
    DOUBLES_EQUAL(0.7, w.yaw(), 2e-3);
}

TEST(World, FlippingInTheAirIsACrash) {
    // Rolled 80 deg, rolling on at 3 rad/s: past 90 deg after ~0.06 s.
    World w(pairTeam(), SimParams{}, Vec3::Zero(), 0.0);
    w.setState(Vec3(0, 0, 50), Vec3::Zero(), control::rotationFromRollPitchYaw(1.4, 0, 0),
               Vec3(3.0, 0.0, 0.0));
    for (int k = 0; k < 50; ++k) w.step();
    CHECK(!w.crashed());
    for (int k = 0; k < 50; ++k) w.step();
    CHECK(w.crashReason() == CrashReason::kFlipped);
}

TEST(World, DisturbanceForceAcceleratesTheCom) {
    World w(pairTeam(), SimParams{}, Vec3::Zero(), 0.0);
    w.setState(Vec3(0, 0, 1), Vec3::Zero(), Mat3::Identity(), Vec3::Zero());
    allRotors(w, 3.0 * kG / 8.0);
    w.settleMotors();
    w.setDisturbance(Vec3(0.6, 0.0, 0.0), Vec3(0.0, 0.0, 0.074));
    for (int k = 0; k < 1000; ++k) w.step();
    // a = F/m = 0.2 m/s^2 along x; the z torque about a principal axis gives
    // Omega_z = (0.074 / 0.74) t = 0.1 rad/s; both exact for constant loads.
    DOUBLES_EQUAL(0.2, w.velocity().x(), 1e-12);
    DOUBLES_EQUAL(0.1, w.position().x(), 1e-12);
    DOUBLES_EQUAL(0.1, w.angularVelocity().z(), 1e-12);
}

TEST(World, AWeakRotorGivesItsShareOfThrustAndReactionTorqueThroughTheLag) {
    // pairTeam: C at the origin, vehicle 0 at y = +0.5, quad-X at 0.15 m, k =
    // 0.016 m. Rotor 1 (front-right, CCW) sits at hub (0.15/sqrt2, 0.5 -
    // 0.15/sqrt2, 0); per newton it pushes +z and torques hub x z - k z =
    // (hub_y, -hub_x, -k). At 3 N every rotor, scale 0.5 removes 1.5 N of it.
    World healthy(pairTeam(), SimParams{}, Vec3::Zero(), 0.0);
    World weak(pairTeam(), SimParams{}, Vec3::Zero(), 0.0);
    for (World* w : {&healthy, &weak}) {
        w->setState(Vec3(0, 0, 5), Vec3::Zero(), Mat3::Identity(), Vec3::Zero());
        allRotors(*w, 3.0);
        w->settleMotors();
    }
    // Set after the command: the command already given is scaled, through the lag.
    weak.setRotorThrustScale(0, 0, 0.5);
    DOUBLES_EQUAL(3.0, weak.rotorThrustState(0, 0), 1e-12);
    for (int k = 0; k < 20; ++k) weak.step();  // one time constant, 0.02 s
    DOUBLES_EQUAL(1.5 + 1.5 * std::exp(-1.0), weak.rotorThrustState(0, 0), 1e-12);
    weak.settleMotors();
    healthy.settleMotors();
    DOUBLES_EQUAL(1.5, weak.rotorThrustState(0, 0), 1e-12);
    DOUBLES_EQUAL(3.0, weak.rotorThrustState(0, 1), 1e-12);  // the others untouched
    DOUBLES_EQUAL(3.0, weak.rotorThrustState(1, 0), 1e-12);
    Vec3 fh, th, fw, tw;
    healthy.rotorWrench(fh, th);
    weak.rotorWrench(fw, tw);
    const double a = 0.15 / std::sqrt(2.0);
    const Vec3 unit_torque(0.5 - a, -a, -0.016);
    DOUBLES_EQUAL(-1.5, (fw - fh).z(), 1e-12);
    DOUBLES_EQUAL(0.0, (fw - fh).head<2>().norm(), 1e-12);
    CHECK(((tw - th) - (-1.5 * unit_torque)).norm() < 1e-12);
    // Later commands are scaled too; 1 is the healthy rotor again, and a
    // scale outside [0, 1] is held to it.
    weak.setRotorCommands(0, {0.4, 0.4, 0.4, 0.4}, true);
    weak.settleMotors();
    DOUBLES_EQUAL(2.0, weak.rotorThrustState(0, 0), 1e-12);
    weak.setRotorThrustScale(0, 0, 1.0);
    weak.settleMotors();
    DOUBLES_EQUAL(4.0, weak.rotorThrustState(0, 0), 1e-12);
    weak.setRotorThrustScale(0, 0, 7.0);
    DOUBLES_EQUAL(1.0, weak.rotorThrustScale(0, 0), 0.0);
    weak.setRotorThrustScale(0, 0, -1.0);
    DOUBLES_EQUAL(0.0, weak.rotorThrustScale(0, 0), 0.0);
}
