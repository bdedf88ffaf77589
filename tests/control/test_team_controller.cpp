// The team controller as one step function (control/team_controller.hpp):
// at rest on its reference it asks exactly for the team's weight with a level
// attitude, its allocation is eq. 27's (both allocators, inside the rotor
// bounds), the open-loop descent is the frozen-ESO formula, and on the
// ground it commands idle or nothing.
#include <cmath>

#include "control/mixer.hpp"
#include "control/team_controller.hpp"
#include "team_fixtures.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::control;

namespace {

// The paper's pair with Table 2's gains (board/qdrone-pair.toml).
TeamControllerParams pairParams(AllocatorKind allocator) {
    TeamControllerParams p;
    const TeamDescription team = rigidlift::test::qdronePair();
    p.model = buildTeamModel(team);
    p.weights = rigidlift::test::stackedWeights(team);
    p.allocation = computeAllocation(p.model.effectiveness, p.weights, 2, AllocationParams{});
    p.allocator = allocator;
    p.position.mass = p.model.mass;
    p.position.gravity = team.gravity;
    p.position.dt = 0.01;
    p.position.w0 = 1.5;
    p.position.kp = Vec3(6.9, 5.56, 35.0);
    p.position.ki = Vec3(0.492, 0.588, 2.8);
    p.position.kd = Vec3(10.8, 7.87, 23.3);
    p.position.integral_limit = 10.0;
    p.position.disturbance_limit = 0.25 * p.model.mass * team.gravity;
    p.position.max_force = 0.9 * 2 * 26.0;
    p.reference.max_tilt = 0.5;
    p.reference.min_force = 0.05 * p.model.mass * team.gravity;
    p.attitude.inertia = p.model.inertia;
    p.attitude.k_r = 6.0;
    p.attitude.k_omega = 1.6;
    p.attitude.gamma = 0.0005;
    p.attitude.dt = 0.001;
    p.bounded.min_rotor_thrust = 0.1;
    p.bounded.max_rotor_thrust = 26.0 / 4;
    return p;
}

Mat4 rotorMatrix() {
    return Mixer(MixerParams{}).effectiveness();
}

ReferenceSample hoverAt(const Vec3& r, double yaw) {
    ReferenceSample s;
    s.position = r;
    s.yaw = yaw;
    return s;
}

}  // namespace

TEST_GROUP(TeamController){};

TEST(TeamController, PositionReferenceCarriesEveryFieldOfTheSample) {
    ReferenceSample s;
    s.position = Vec3(1, 2, 3);
    s.velocity = Vec3(4, 5, 6);
    s.acceleration = Vec3(7, 8, 9);
    s.jerk = Vec3(10, 11, 12);
    s.yaw = 0.3;
    s.yaw_rate = -0.1;
    const PositionReference r = positionReference(s);
    CHECK(r.position == s.position && r.velocity == s.velocity);
    CHECK(r.acceleration == s.acceleration && r.jerk == s.jerk);
    CHECK(r.snap == Vec3::Zero());
    DOUBLES_EQUAL(0.3, r.yaw, 0.0);
    DOUBLES_EQUAL(-0.1, r.yaw_rate, 0.0);
}

TEST(TeamController, AtRestOnItsReferenceItAsksForTheWeightLevelAtTheReferenceYaw) {
    const TeamControllerParams p = pairParams(AllocatorKind::kPaper);
    TeamController c(p, rotorMatrix());
    const Vec3 r(0.2, -0.1, 0.6);
    c.resetForTakeoff(r, Vec3::Zero(), Mat3::Identity());
    TeamPositionInput in;
    in.reference = hoverAt(r, 0.4);
    in.mocap_fresh = true;
    in.measured_position = r;
    c.positionStep(in);
    // eq. 13 with zero error and zero disturbance: f_d = m g z_I.
    const double weight = p.model.mass * 9.81;
    CHECK((c.position().force - Vec3(0, 0, weight)).norm() < 1e-9 * weight);
    // eq. 15: R_d level with the reference yaw.
    CHECK((c.setpoint().rotation - rotationFromRollPitchYaw(0, 0, 0.4)).norm() < 1e-12);
    // At R = R_d, Omega = 0: no torque, and f = R^T f_d is the weight along body z.
    c.attitudeStep(c.setpoint().rotation, Vec3::Zero());
    CHECK(c.attitude().torque.norm() < 1e-12);
    CHECK((c.wrench().head<3>() - Vec3(0, 0, weight)).norm() < 1e-9 * weight);
}

// Level take-off (ground_tilt_limit): a team on level ground whose estimate
// reads a tilt (here 10 mrad of roll, the doubled world's leader mounting
// error) asks at the take-off command for no attitude change and no
// body-lateral force. With the paper's start (limit 0) R_d is level, so
// f = R^T f_d asks for m g sin(0.01) = 0.26 N of body-y force, the pair's
// whole body-y reach (docs/robustness.md, "The pair in numbers").
TEST(TeamController, LevelTakeOffAsksNoBodyLateralForceForTheGroundTiltItReads) {
    const Mat3 ground = rotationFromRollPitchYaw(0.01, 0.0, 0.3);
    const Vec3 r(0.2, -0.1, 0.0);
    for (double limit : {0.0, 0.05}) {
        TeamControllerParams p = pairParams(AllocatorKind::kBounded);
        p.position.ground_tilt_limit = limit;
        TeamController c(p, rotorMatrix());
        c.resetForTakeoff(r, Vec3::Zero(), ground);
        TeamPositionInput in;
        in.reference = hoverAt(r, 0.3);
        in.mocap_fresh = true;
        in.measured_position = r;
        c.positionStep(in);
        c.attitudeStep(ground, Vec3::Zero());
        const double weight = p.model.mass * 9.81;
        const Vec3 body = c.wrench().head<3>();
        if (limit > 0.0) {
            CHECK((c.setpoint().rotation.col(2) - ground.col(2)).norm() < 1e-12);
            CHECK(std::hypot(body.x(), body.y()) < 1e-9 * weight);
            CHECK(c.attitude().torque.norm() < 1e-9);
        } else {
            DOUBLES_EQUAL(weight * std::sin(0.01), body.y(), 1e-6 * weight);
        }
    }
}

// On the pair only body y has a body-lateral force channel: a ground pitch
// reading (body x, dropped by the allocation) is not started from, the
// paper's zero start is kept there.
TEST(TeamController, LevelTakeOffStartsOnlyFromTheTiltOnAChannelsAxis) {
    TeamControllerParams p = pairParams(AllocatorKind::kBounded);
    p.position.ground_tilt_limit = 0.05;
    CHECK_EQUAL(0b010u, directForceAxes(p.allocation) & 0b011u);
    TeamController c(p, rotorMatrix());
    const Vec3 r(0.0, 0.0, 0.0);
    c.resetForTakeoff(r, Vec3::Zero(), rotationFromRollPitchYaw(0.01, 0.012, 0.3));
    TeamPositionInput in;
    in.reference = hoverAt(r, 0.3);
    in.mocap_fresh = true;
    in.measured_position = r;
    c.positionStep(in);
    DOUBLES_EQUAL(0.01, c.setpoint().roll, 1e-9);
    DOUBLES_EQUAL(0.0, c.setpoint().pitch, 1e-12);
    // levelTakeoffAttitude keeps each angle on its channel's axis only.
    const Vec3 both = rollPitchYawFromRotation(
        levelTakeoffAttitude(rotationFromRollPitchYaw(0.01, 0.012, 0.3), 0b011u));
    CHECK((both - Vec3(0.01, 0.012, 0.3)).norm() < 1e-12);
    const Vec3 none = rollPitchYawFromRotation(
        levelTakeoffAttitude(rotationFromRollPitchYaw(0.01, 0.012, 0.3), 0u));
    CHECK((none - Vec3(0.0, 0.0, 0.3)).norm() < 1e-12);
}

TEST(TeamController, PaperAllocatorIsEquation27) {
    TeamController c(pairParams(AllocatorKind::kPaper), rotorMatrix());
    c.resetForTakeoff(Vec3(0, 0, 0.6), Vec3::Zero(), Mat3::Identity());
    TeamPositionInput in;
    in.reference = hoverAt(Vec3(0.1, 0.05, 0.7), 0.0);  // an error, so f_d tilts
    in.mocap_fresh = true;
    in.measured_position = Vec3(0, 0, 0.6);
    c.positionStep(in);
    const Mat3 R = rotationFromRollPitchYaw(0.02, -0.01, 0.0);
    c.attitudeStep(R, Vec3(0.01, 0.0, -0.02));
    const InputVector want = c.params().allocation.matrix * c.wrench();  // u = K [f; tau]
    CHECK((c.u().head<8>() - want.head<8>()).norm() < 1e-12);
    CHECK_FALSE(c.allocationSaturated());
}

TEST(TeamController, BoundedAllocatorGivesEquation27InsideTheRotorBounds) {
    TeamController paper(pairParams(AllocatorKind::kPaper), rotorMatrix());
    TeamController bounded(pairParams(AllocatorKind::kBounded), rotorMatrix());
    for (TeamController* c : {&paper, &bounded}) {
        c->resetForTakeoff(Vec3(0, 0, 0.6), Vec3::Zero(), Mat3::Identity());
        TeamPositionInput in;
        in.reference = hoverAt(Vec3(0, 0, 0.6), 0.0);
        in.mocap_fresh = true;
        in.measured_position = Vec3(0.01, 0, 0.6);
        c->positionStep(in);
        c->attitudeStep(rotationFromRollPitchYaw(0.01, 0, 0), Vec3::Zero());
    }
    // Hover thrust is about 6.2 N a vehicle, 1.6 N a rotor: well inside [0.1, 6.5].
    CHECK((paper.u().head<8>() - bounded.u().head<8>()).norm() < 1e-9);
    CHECK_FALSE(bounded.allocationSaturated());
}

TEST(TeamController, WithoutMotionCaptureTheDescentIsOpenLoopWithTheFrozenDisturbance) {
    const TeamControllerParams p = pairParams(AllocatorKind::kBounded);
    TeamController c(p, rotorMatrix());
    const Vec3 r(0, 0, 0.6);
    c.resetForTakeoff(r, Vec3::Zero(), Mat3::Identity());
    TeamPositionInput in;
    in.reference = hoverAt(r, 0.0);
    in.mocap_fresh = true;
    in.measured_position = r;
    // A constant push builds up a disturbance estimate.
    for (int k = 0; k < 300; ++k) {
        in.measured_position.z() = 0.6 + 0.02 * std::min(1.0, k / 50.0);
        c.positionStep(in);
    }
    const Vec3 q3 = c.position().disturbance_estimate;
    CHECK(std::abs(q3.z()) > 1e-3);
    in.mocap_fresh = false;
    in.open_loop_descent_acceleration = 0.5;
    c.positionStep(in);
    const double m = p.model.mass;
    DOUBLES_EQUAL(m * (9.81 - 0.5) - m * q3.z(), c.position().force.z(), 1e-12);
    DOUBLES_EQUAL(0.0, c.position().force.x(), 0.0);
    DOUBLES_EQUAL(0.0, c.position().force.y(), 0.0);
    CHECK(c.position().force_rate == Vec3::Zero());
}

TEST(TeamController, OnTheGroundIdleWhenArmedAndNothingOtherwise) {
    TeamController c(pairParams(AllocatorKind::kBounded), rotorMatrix());
    const Vec4 idle(0.8, 0, 0, 0);
    c.groundStep(true, idle);
    CHECK(c.u().segment<4>(0) == idle && c.u().segment<4>(4) == idle);
    CHECK(c.u().segment<4>(8) == Vec4::Zero());  // no third vehicle
    CHECK(c.wrench() == Wrench::Zero());
    c.groundStep(false, idle);
    CHECK(c.u() == InputVector::Zero());
    c.holdLevel(0.25);
    CHECK((c.setpoint().rotation - rotationFromRollPitchYaw(0, 0, 0.25)).norm() < 1e-15);
}

TEST(TeamController, TheAppliedWrenchFeedsTheDisturbanceObserver) {
    // eq. 16 predicts Omega from the applied torque. Held at R = R_d with
    // Omega measured 0: recording no torque leaves d2-hat at exactly 0; a
    // recorded +x roll torque that did not turn the body is a disturbance of
    // the opposite sign, about x. Gamma = 10 (not Table 2's 5e-4) so the
    // observer moves within the test's 2 s.
    TeamControllerParams p = pairParams(AllocatorKind::kPaper);
    p.attitude.gamma = 10.0;
    TeamController none(p, rotorMatrix()), roll(p, rotorMatrix());
    Wrench w = Wrench::Zero();
    w(3) = 0.3;  // N m about system x
    const InputVector u_roll = p.allocation.matrix * w;
    for (TeamController* c : {&none, &roll}) {
        c->resetForTakeoff(Vec3(0, 0, 0.6), Vec3::Zero(), Mat3::Identity());
        c->holdLevel(0.0);
    }
    for (int k = 0; k < 2000; ++k) {
        none.recordApplied(InputVector::Zero(), Mat3::Identity());
        roll.recordApplied(u_roll, Mat3::Identity());
        none.attitudeStep(Mat3::Identity(), Vec3::Zero());
        roll.attitudeStep(Mat3::Identity(), Vec3::Zero());
    }
    CHECK(none.attitude().disturbance_estimate == Vec3::Zero());
    // As a torque (J d2-hat): J is not diagonal for this pair, so compare there.
    const Vec3 d = roll.attitude().disturbance_torque;
    CHECK(d.x() < 0.0);
    CHECK(std::abs(d.y()) < 0.1 * std::abs(d.x()));
    CHECK(std::abs(d.z()) < 0.1 * std::abs(d.x()));
}

TEST(TeamController, NewWeightsSwapInTheirAllocationWholeForBothAllocators) {
    // w_1's roll weight 10 -> 0.1: the controller given the new gains holds
    // the new K and allocates exactly as one built on the new weights (eq. 27
    // for the paper, the bounded allocator inside the bounds).
    for (const AllocatorKind kind : {AllocatorKind::kPaper, AllocatorKind::kBounded}) {
        const TeamControllerParams old_params = pairParams(kind);
        TeamControllerParams new_params = old_params;
        new_params.weights(1) = 0.1;
        new_params.allocation = computeAllocation(new_params.model.effectiveness,
                                                  new_params.weights, 2, AllocationParams{});
        TeamController swapped(old_params, rotorMatrix());
        swapped.setGains(TeamControllerGains(new_params, rotorMatrix()));
        TeamController fresh(new_params, rotorMatrix());
        for (TeamController* c : {&swapped, &fresh}) {
            c->resetForTakeoff(Vec3(0, 0, 0.6), Vec3::Zero(), Mat3::Identity());
            TeamPositionInput in;
            in.reference = hoverAt(Vec3(0.1, 0.05, 0.7), 0.0);
            in.mocap_fresh = true;
            in.measured_position = Vec3(0, 0, 0.6);
            c->positionStep(in);
            c->attitudeStep(rotationFromRollPitchYaw(0.1, -0.01, 0.0), Vec3(0.01, 0.0, -0.02));
        }
        CHECK((swapped.u().head<8>() - fresh.u().head<8>()).norm() < 1e-12);
        // The new K (eq. 27 for the new W) is the one in force, and it is not the old one.
        CHECK((swapped.params().allocation.matrix - new_params.allocation.matrix).norm() == 0.0);
        CHECK((new_params.allocation.matrix - old_params.allocation.matrix).norm() > 1e-3);
        CHECK(swapped.params().weights(1) == 0.1);
    }
}

// A dead rotor is the airframe's state, not a gain: new weights swap in a new
// bounded allocator, and the rotor stays out (held at 0) across the swap.
TEST(TeamController, RotorsOutSurviveNewWeights) {
    const TeamControllerParams old_params = pairParams(AllocatorKind::kBounded);
    TeamControllerParams new_params = old_params;
    new_params.weights(1) = 0.1;
    new_params.allocation = computeAllocation(new_params.model.effectiveness, new_params.weights, 2,
                                              AllocationParams{});
    TeamController c(old_params, rotorMatrix());
    RotorsOut out{};
    out[1] = 1 << 2;
    c.setRotorsOut(out);
    c.setGains(TeamControllerGains(new_params, rotorMatrix()));
    CHECK(c.rotorsOut() == out);
    c.resetForTakeoff(Vec3(0, 0, 0.6), Vec3::Zero(), Mat3::Identity());
    TeamPositionInput in;
    in.reference = hoverAt(Vec3(0, 0, 0.6), 0.0);
    in.mocap_fresh = true;
    in.measured_position = Vec3(0, 0, 0.6);
    c.positionStep(in);
    c.attitudeStep(Mat3::Identity(), Vec3::Zero());
    const Vec4 thrusts = rotorMatrix().inverse() * c.u().segment<4>(4);
    DOUBLES_EQUAL(0.0, thrusts(2), 1e-9);
}

// Motion capture back after a blind stretch (the open-loop descent): the ESO
// starts again at the returning fix, with the velocity the descent gave (the
// last estimate, plus its disturbance estimate sideways for 1 s, less
// 0.5 m/s^2 for 0.6 s = 0.3 m/s down), its disturbance estimate kept. Without the resync its first
// step predicted 10 ms from the state of a second before and folded the whole 0.3 m drift in at
// once.
TEST(TeamController, ReturningFixesResyncTheObserverToTheFixAndTheDescent) {
    const TeamControllerParams p = pairParams(AllocatorKind::kBounded);
    TeamController c(p, rotorMatrix());
    const Vec3 r(0.1, -0.2, 0.6);
    c.resetForTakeoff(r, Vec3::Zero(), Mat3::Identity());
    TeamPositionInput in;
    in.reference = hoverAt(r, 0.0);
    in.mocap_fresh = true;
    for (int k = 0; k < 200; ++k) {  // a slow drift in x, so the velocity estimate is not 0
        in.measured_position = r + Vec3(0.0005 * k, 0.0, 0.0);
        c.positionStep(in);
    }
    const Vec3 v_lost = c.position().velocity_estimate;
    const Vec3 q3_lost = c.position().disturbance_estimate;
    CHECK(std::abs(v_lost.x()) > 0.01);
    CHECK(std::abs(q3_lost.x()) > 0.01);  // m/s^2: the sideways part is exercised too
    in.mocap_fresh = false;
    for (int k = 0; k < 100; ++k) {  // 1 s blind: 0.6 s at 0.5 m/s^2 down, then steady
        in.open_loop_descent_acceleration = k < 60 ? 0.5 : 0.0;
        c.positionStep(in);
    }
    in.mocap_fresh = true;
    in.open_loop_descent_acceleration = 0.0;
    in.measured_position = Vec3(0.3, -0.25, 0.33);
    c.positionStep(in);
    CHECK((c.position().position_estimate - in.measured_position).norm() < 1e-12);
    // eq. 9's model through 1 s of open loop: level, no horizontal force, so
    // q3-hat's horizontal part acts for 1 s; vertically -0.5 m/s^2 for 0.6 s.
    const Vec3 v_expected = v_lost + Vec3(q3_lost.x(), q3_lost.y(), -0.5 * 0.6);
    CHECK((c.position().velocity_estimate - v_expected).norm() < 1e-9);
    CHECK((c.position().disturbance_estimate - q3_lost).norm() < 1e-12);
}

namespace {

// Hovers on its reference (yaw `yaw`) for `seconds` with the attitude set by
// `attitude(c)` each tick (as a torque the loop holds by attitude error would
// hold it), the team producing what the allocation asked for; returns the trim.
template <typename Attitude>
Vec3 trimWhileHolding(TeamController& c, double yaw, double seconds, Attitude attitude) {
    const Vec3 r(0, 0, 0.6);
    c.resetForTakeoff(r, Vec3::Zero(), Mat3::Identity());
    TeamPositionInput in;
    in.reference = hoverAt(r, yaw);
    in.mocap_fresh = true;
    in.measured_position = r;
    const int steps = static_cast<int>(std::lround(seconds / 0.01));
    for (int k = 0; k < steps; ++k) {
        c.positionStep(in);
        for (int j = 0; j < 10; ++j) {
            const Mat3 R = attitude(c);
            c.attitudeStep(R, Vec3::Zero());
            c.recordApplied(c.u(), R);
        }
    }
    return c.tiltTrim();
}

Vec3 trimAfterHoldingAttitude(TeamController& c, const Mat3& R, double seconds) {
    return trimWhileHolding(c, 0.0, seconds, [&](const TeamController&) { return R; });
}

TeamControllerParams trimmedPair(double rate) {
    TeamControllerParams p = pairParams(AllocatorKind::kBounded);
    p.reference.tilt_trim_rate = rate;
    return p;
}

}  // namespace

TEST(TeamController, TiltTrimTurnsTheUnreachableBodyXForceIntoPitch) {
    // The pair cannot push along body x (Section 4). Pitched by alpha with
    // f_d = m g z_I (no error, no disturbance), f = R^T f_d asks for
    // -|f_d| sin(alpha) along body x and gets none, so each 100 Hz step adds
    // k dt rho_y with rho_y = deficit_x / |f_d| = -sin(alpha); the first step
    // after take-off has no deficit recorded yet. After T seconds the trim is
    // -k (T - dt) sin(alpha) about y, to round-off: it tilts R_d the way that
    // brings the thrust axis back along f_d.
    TeamController c(trimmedPair(1.0), rotorMatrix());
    const double alpha = 0.01, T = 1.0, dt = 0.01;
    const Vec3 trim = trimAfterHoldingAttitude(c, rotationFromRollPitchYaw(0, alpha, 0), T);
    const double want = -1.0 * (T - dt) * std::sin(alpha);
    DOUBLES_EQUAL(want, trim.y(), 1e-9 * std::abs(want));
    DOUBLES_EQUAL(0.0, trim.x(), 0.0);
    DOUBLES_EQUAL(0.0, trim.z(), 0.0);
    // The attitude loop tracks the trimmed R_d: at R = R_d exp(trim^x) its
    // e_R (eq. 19) is zero.
    const Mat3 tracked = c.setpoint().rotation * Mat3(Eigen::AngleAxisd(trim.y(), Vec3::UnitY()));
    CHECK((c.trackedRotation() - tracked).norm() < 1e-12);
    c.attitudeStep(tracked, Vec3::Zero());
    CHECK(c.attitude().rotation_error.norm() < 1e-12);
}

TEST(TeamController, TiltTrimSettlesWhereTheThrustAxisLiesAlongTheForce) {
    // The closed loop: the attitude loop holds the body theta_e off what it
    // tracks (a CoM torque against k_R), R = R_d exp(trim^x) R_y(theta_e), so
    // the deficit is -|f_d| sin(trim_y + theta_e) and the trim follows
    // trim <- trim - k dt sin(trim + theta_e): it settles at -theta_e, where
    // R's thrust axis is f_d's and nothing is asked of body x.
    const double k = 1.0, dt = 0.01, theta_e = 0.018, T = 6.0;
    TeamController c(trimmedPair(k), rotorMatrix());
    const Vec3 trim = trimWhileHolding(c, 0.0, T, [&](const TeamController& tc) {
        return Mat3(tc.trackedRotation() * rotationFromRollPitchYaw(0, theta_e, 0));
    });
    double want = 0.0;
    for (int n = 1; n < static_cast<int>(std::lround(T / dt)); ++n) {
        want -= k * dt * std::sin(want + theta_e);
    }
    DOUBLES_EQUAL(want, trim.y(), 1e-9);
    // Six time constants: within e^-6 of the equilibrium, 0.25 % of theta_e.
    DOUBLES_EQUAL(-theta_e, trim.y(), 0.0025 * theta_e);
}

TEST(TeamController, TiltTrimIsInTheDesiredFrameSoItTurnsWithYaw) {
    // A CoM offset is fixed in the body: at yaw 1 rad the same body pitch
    // gives the same trim about R_d's own y, and the tracked attitude is
    // Rz(1) Ry(trim), not Ry(trim) Rz(1).
    TeamController c(trimmedPair(1.0), rotorMatrix());
    const double alpha = 0.01, yaw = 1.0;
    const Mat3 R = rotationFromRollPitchYaw(0, alpha, yaw);
    const Vec3 trim = trimWhileHolding(c, yaw, 1.0, [&](const TeamController&) { return R; });
    const double want = -0.99 * std::sin(alpha);
    DOUBLES_EQUAL(want, trim.y(), 1e-6 * std::abs(want));
    CHECK(std::abs(trim.x()) < 1e-9);
    const Mat3 tracked =
        rotationFromRollPitchYaw(0, 0, yaw) * Mat3(Eigen::AngleAxisd(trim.y(), Vec3::UnitY()));
    CHECK((c.trackedRotation() - tracked).norm() < 1e-9);
}

TEST(TeamController, TiltTrimLeavesTheReachableBodyYToItsForceChannel) {
    // The pair's body-y force is reachable (the rolled vehicles): a roll is
    // the force channel's to fill, and its saturation is left to the
    // allocator's priority (docs/robustness.md, cause 6), so no roll trim.
    // 0.02 rad of roll asks 0.53 N of body y, beyond the pair's 0.27 N, so
    // the deficit is there (the allocation is saturated) and is not trimmed.
    TeamController c(trimmedPair(1.0), rotorMatrix());
    const Vec3 trim = trimAfterHoldingAttitude(c, rotationFromRollPitchYaw(0.02, 0, 0), 1.0);
    CHECK(c.allocationSaturated());
    CHECK(std::abs(c.wrench()(1) - (c.params().model.effectiveness * c.u())(1)) > 0.1);
    CHECK(trim == Vec3::Zero());
    CHECK_EQUAL(0b01u, tiltTrimAxes(c.params().allocation));
}

TEST(TeamController, TiltTrimHoldsAtTheTiltLimit) {
    // f_d beyond max_tilt: R_d is clamped and cannot lie along f_d, so the
    // deficit it leaves is by design and the trim does not grow (it would
    // take R_d past max_tilt).
    TeamControllerParams p = trimmedPair(1.0);
    p.reference.max_tilt = 0.05;
    TeamController c(p, rotorMatrix());
    const Vec3 r(0, 0, 0.6);
    c.resetForTakeoff(r, Vec3::Zero(), Mat3::Identity());
    TeamPositionInput in;
    in.reference = hoverAt(Vec3(2.0, 0, 0.6), 0.0);  // 2 m off: f_dx = 13.8 N, 0.5 rad
    in.mocap_fresh = true;
    in.measured_position = r;
    for (int k = 0; k < 50; ++k) {
        c.positionStep(in);
        CHECK(c.setpoint().tilt_limited);
        for (int j = 0; j < 10; ++j) {
            const Mat3 R = c.trackedRotation();
            c.attitudeStep(R, Vec3::Zero());
            c.recordApplied(c.u(), R);
        }
    }
    CHECK(c.tiltTrim() == Vec3::Zero());
}

TEST(TeamController, TiltTrimIsBoundedClearedAtTakeoffAndOffByDefault) {
    TeamController c(trimmedPair(1.0), rotorMatrix());
    // 0.2 rad for 1 s would integrate to 0.2 rad: held at the bound.
    const Vec3 trim = trimAfterHoldingAttitude(c, rotationFromRollPitchYaw(0, 0.2, 0), 1.0);
    DOUBLES_EQUAL(kMaxTiltTrim, trim.norm(), 1e-12);
    // Take-off clears the trim and the rotation it was flown with: at R = R_d
    // e_R is zero again.
    c.resetForTakeoff(Vec3(0, 0, 0.6), Vec3::Zero(), Mat3::Identity());
    CHECK(c.tiltTrim() == Vec3::Zero());
    CHECK((c.trackedRotation() - c.setpoint().rotation).norm() == 0.0);
    c.attitudeStep(c.setpoint().rotation, Vec3::Zero());
    CHECK(c.attitude().rotation_error.norm() < 1e-12);
    // Rate 0 (the paper's R_d): nothing integrates.
    TeamController paper(pairParams(AllocatorKind::kBounded), rotorMatrix());
    CHECK(trimAfterHoldingAttitude(paper, rotationFromRollPitchYaw(0, 0.05, 0), 1.0) ==
          Vec3::Zero());
}

TEST(TeamController, TakeoffObserverWindowEndsItsTimeAfterLiftoff) {
    // The window opens at the take-off command (resetForTakeoff) and ends
    // takeoff_time (0.5 s = 500 ticks at 1 kHz) after lift-off: the first
    // fresh fix kLiftoffHeight (2 cm) above where the team rested. Once per
    // take-off.
    TeamControllerParams p = pairParams(AllocatorKind::kBounded);
    p.attitude.takeoff_gamma = 10.0;
    p.attitude.takeoff_time = 0.5;
    TeamController c(p, rotorMatrix());
    const Vec3 rest(0.3, -0.2, 0.1);
    c.resetForTakeoff(rest, Vec3::Zero(), Mat3::Identity());
    TeamPositionInput in;
    in.mocap_fresh = true;
    in.reference = hoverAt(rest + Vec3(0, 0, 0.6), 0.0);
    const auto stepAt = [&](double z) {
        in.measured_position = Vec3(rest.x(), rest.y(), z);
        c.positionStep(in);
        for (int k = 0; k < 10; ++k) c.attitudeStep(Mat3::Identity(), Vec3::Zero());
    };
    for (int slot = 0; slot < 100; ++slot) stepAt(rest.z() + 0.019);  // 1 s on the ground
    CHECK_FALSE(c.liftedOff());
    CHECK(c.takeoffObserverActive());
    in.mocap_fresh = false;  // a stale fix says nothing about lift-off
    stepAt(rest.z() + 0.1);
    CHECK_FALSE(c.liftedOff());
    in.mocap_fresh = true;
    stepAt(rest.z() + 0.021);
    CHECK(c.liftedOff());  // and its slot's 10 ticks ran in the window
    for (int slot = 0; slot < 48; ++slot) stepAt(rest.z() + 0.1);  // 490 ticks
    CHECK(c.takeoffObserverActive());
    stepAt(rest.z() + 0.1);  // 500
    CHECK_FALSE(c.takeoffObserverActive());
    // Going below and back above the line in flight does not reopen it.
    stepAt(rest.z());
    stepAt(rest.z() + 0.1);
    CHECK_FALSE(c.takeoffObserverActive());
    // The next take-off does, measured from where that one starts: 0.5 m
    // higher, 0.51 m is not a lift-off and 0.53 m is.
    const Vec3 shelf = rest + Vec3(0, 0, 0.5);
    c.resetForTakeoff(shelf, Vec3::Zero(), Mat3::Identity());
    CHECK_FALSE(c.liftedOff());
    CHECK(c.takeoffObserverActive());
    stepAt(shelf.z() + 0.01);
    CHECK_FALSE(c.liftedOff());
    stepAt(shelf.z() + 0.03);
    CHECK(c.liftedOff());
}
