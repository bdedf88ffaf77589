// Reference trajectories: the shapes of the scenario files.
#include <cmath>

#include "control/trajectory.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::control;

TEST_GROUP(Trajectory){};

TEST(Trajectory, MinJerkIsRestToRestWithKnownPeaks) {
    Trajectory tr(Vec3(0, 0, 0), 0.0);
    CHECK(tr.add({4.0, Vec3(0, 0, 0.6), 0.5, SetpointShape::kMinJerk}));
    // Midpoint: half way, peak velocity 15/8 * D / T (s'(1/2) = 1.875).
    const ReferenceSample mid = tr.sample(2.0);
    DOUBLES_EQUAL(0.3, mid.position.z(), 1e-12);
    DOUBLES_EQUAL(1.875 * 0.6 / 4.0, mid.velocity.z(), 1e-12);
    DOUBLES_EQUAL(0.0, mid.acceleration.z(), 1e-12);  // inflection
    DOUBLES_EQUAL(0.25, mid.yaw, 1e-12);
    DOUBLES_EQUAL(1.875 * 0.5 / 4.0, mid.yaw_rate, 1e-12);
    // Ends: at rest, zero acceleration; jerk 60 D / T^3 at the start.
    const ReferenceSample begin = tr.sample(0.0);
    DOUBLES_EQUAL(0.0, begin.velocity.norm() + begin.acceleration.norm(), 1e-12);
    DOUBLES_EQUAL(60 * 0.6 / 64.0, begin.jerk.z(), 1e-12);
    const ReferenceSample end = tr.sample(4.0);
    DOUBLES_EQUAL(0.6, end.position.z(), 1e-12);
    DOUBLES_EQUAL(0.0, end.velocity.norm() + end.acceleration.norm() + end.jerk.norm(), 1e-12);
}

TEST(Trajectory, DerivativesAgreeWithFiniteDifferences) {
    Trajectory tr(Vec3(1, -1, 0), 0.0);
    tr.add({3.0, Vec3(2, 1, 0.5), 1.0, SetpointShape::kMinJerk});
    // Central differences, error O(h^2 * next derivative) ~ 1e-8 * 100.
    const double h = 1e-4;
    for (double t = 0.2; t < 2.9; t += 0.37) {
        const ReferenceSample a = tr.sample(t - h), b = tr.sample(t + h), c = tr.sample(t);
        DOUBLES_EQUAL(0.0, ((b.position - a.position) / (2 * h) - c.velocity).norm(), 1e-6);
        DOUBLES_EQUAL(0.0, ((b.velocity - a.velocity) / (2 * h) - c.acceleration).norm(), 1e-6);
        DOUBLES_EQUAL(0.0, ((b.acceleration - a.acceleration) / (2 * h) - c.jerk).norm(), 1e-5);
    }
}

TEST(Trajectory, StepAndLinearShapes) {
    Trajectory tr(Vec3(0, 0, 0.6), 0.0);
    CHECK(tr.add({8.4, Vec3(0.1, 0, 0.6), 0.0, SetpointShape::kStep}));
    CHECK(tr.add({10.4, Vec3(0.5, 0, 0.6), 0.0, SetpointShape::kLinear}));
    DOUBLES_EQUAL(0.0, tr.sample(8.39).position.x(), 0.0);  // a step waits for its time
    DOUBLES_EQUAL(0.1, tr.sample(8.4).position.x(), 0.0);
    DOUBLES_EQUAL(0.3, tr.sample(9.4).position.x(), 1e-12);  // linear: half way
    DOUBLES_EQUAL(0.2, tr.sample(9.4).velocity.x(), 1e-12);  // 0.4 m in 2 s
    DOUBLES_EQUAL(0.5, tr.sample(100.0).position.x(), 0.0);  // holds the last one
    DOUBLES_EQUAL(0.0, tr.sample(100.0).velocity.x(), 0.0);
}

TEST(Trajectory, RejectsTimesThatDoNotIncreaseAndOverflow) {
    Trajectory tr(Vec3::Zero(), 0.0);
    CHECK_FALSE(tr.add({0.0, Vec3::Zero(), 0.0, SetpointShape::kStep}));
    CHECK(tr.add({1.0, Vec3::Zero(), 0.0, SetpointShape::kStep}));
    CHECK_FALSE(tr.add({1.0, Vec3::Zero(), 0.0, SetpointShape::kStep}));
    for (int k = 1; k < kMaxSetpoints; ++k)
        CHECK(tr.add({1.0 + k, Vec3::Zero(), 0.0, SetpointShape::kStep}));
    CHECK_FALSE(tr.add({1000.0, Vec3::Zero(), 0.0, SetpointShape::kStep}));
    CHECK_EQUAL(kMaxSetpoints, tr.size());
}

// Corner blending (Trajectory::setCornerBlend). The paper-y-linear plan: at
// rest at 0.6 m until 7.4 s, then 1.8 m along y in 10 s (0.18 m/s), then rest.
// Expected values from the blend's definition: the unit ramp max(s, 0)
// convolved with k(s) = 30 u^2 (1 - u)^2 / (2T), u = (s + T) / (2T).
TEST_GROUP(TrajectoryCornerBlend) {
    static constexpr double kT = 1.75;  // s, the half-width
    static constexpr double kV = 0.18;  // m/s, the ramp's rate
    Trajectory plan{Vec3(0, 0, 0), 0.0};
    void setup() override {
        CHECK(plan.add({5.0, Vec3(0, 0, 0.6), 0.0, SetpointShape::kMinJerk}));
        CHECK(plan.add({7.4, Vec3(0, 0, 0.6), 0.0, SetpointShape::kStep}));
        CHECK(plan.add({17.4, Vec3(0, 1.8, 0.6), 0.0, SetpointShape::kLinear}));
    }
};

TEST(TrajectoryCornerBlend, OffItIsTheSetpointsExactly) {
    for (double t = 0.0; t < 20.0; t += 0.013) {
        const ReferenceSample a = plan.sample(t), b = plan.sampleRaw(t);
        DOUBLES_EQUAL(0.0, (a.position - b.position).norm() + (a.velocity - b.velocity).norm(),
                      0.0);
    }
}

TEST(TrajectoryCornerBlend, AwayFromCornersItIsTheSetpointsExactly) {
    plan.setCornerBlend(kT);
    for (double t : {0.0, 2.5, 5.0, 7.4 - kT, 7.4 + kT, 12.4, 17.4 - kT, 17.4 + kT, 25.0}) {
        const ReferenceSample a = plan.sample(t), b = plan.sampleRaw(t);
        DOUBLES_EQUAL(0.0, (a.position - b.position).norm(), 1e-12);
        DOUBLES_EQUAL(0.0, (a.velocity - b.velocity).norm(), 1e-12);
        DOUBLES_EQUAL(0.0, a.acceleration.norm(), 1e-12);  // on the ramp and at rest
    }
}

TEST(TrajectoryCornerBlend, AtTheCornerItPassesInsideByFiveThirtySecondsOfDvT) {
    plan.setCornerBlend(kT);
    // Start of the ramp (dv = +0.18): the blended unit ramp at s = 0 is
    // 2T (5/2 u^4 - 3 u^5 + u^6) at u = 1/2 = (5/32) T, ahead of the plan;
    // its rate is half the jump, its acceleration k(0) = (15/16) / T.
    const ReferenceSample start = plan.sample(7.4);
    DOUBLES_EQUAL(5.0 / 32.0 * kV * kT, start.position.y(), 1e-12);
    DOUBLES_EQUAL(kV / 2.0, start.velocity.y(), 1e-12);
    DOUBLES_EQUAL(15.0 / 16.0 * kV / kT, start.acceleration.y(), 1e-12);
    DOUBLES_EQUAL(0.0, start.jerk.y(), 1e-12);  // k'(0) = 0: the bump's top
    // End of the ramp (dv = -0.18): short of 1.8 m by the same amount.
    const ReferenceSample end = plan.sample(17.4);
    DOUBLES_EQUAL(1.8 - 5.0 / 32.0 * kV * kT, end.position.y(), 1e-12);
    DOUBLES_EQUAL(kV / 2.0, end.velocity.y(), 1e-12);
    DOUBLES_EQUAL(-15.0 / 16.0 * kV / kT, end.acceleration.y(), 1e-12);
    // No other axis moves.
    DOUBLES_EQUAL(0.6, start.position.z(), 1e-12);
    DOUBLES_EQUAL(0.0, start.position.x() + end.velocity.x() + end.velocity.z(), 1e-12);
}

TEST(TrajectoryCornerBlend, TheDeviationNeverExceedsTheCornerValueAndTheJerkBound) {
    plan.setCornerBlend(kT);
    double worst_deviation = 0.0, worst_acceleration = 0.0, worst_jerk = 0.0;
    for (double t = 5.0; t < 20.0; t += 0.001) {
        worst_deviation = std::max(worst_deviation, std::abs(plan.sample(t).position.y() -
                                                             plan.sampleRaw(t).position.y()));
        worst_acceleration =
            std::max(worst_acceleration, std::abs(plan.sample(t).acceleration.y()));
        worst_jerk = std::max(worst_jerk, std::abs(plan.sample(t).jerk.y()));
    }
    DOUBLES_EQUAL(5.0 / 32.0 * kV * kT, worst_deviation, 1e-9);
    DOUBLES_EQUAL(15.0 / 16.0 * kV / kT, worst_acceleration, 1e-9);
    // max |k'| = (60 / (2T)^2) u (1 - u)(1 - 2u) at u = (3 - sqrt 3) / 6 = 1.443 / T^2.
    const double u = (3.0 - std::sqrt(3.0)) / 6.0;
    const double jerk_bound = 60.0 * u * (1 - u) * (1 - 2 * u) / (4.0 * kT * kT) * kV;
    DOUBLES_EQUAL(jerk_bound, worst_jerk, 1e-6 * jerk_bound);
}

TEST(TrajectoryCornerBlend, DerivativesAgreeWithFiniteDifferencesAndAreContinuous) {
    plan.setCornerBlend(kT);
    // Central differences of a smooth function: error h^2/6 times the next
    // derivative; with h = 1e-4 s and the bounds above that is far under 1e-7.
    const double h = 1e-4;
    for (double t = 7.4 - kT - 0.2; t < 7.4 + kT + 0.2; t += 0.05) {
        const ReferenceSample a = plan.sample(t - h), b = plan.sample(t), c = plan.sample(t + h);
        DOUBLES_EQUAL(b.velocity.y(), (c.position.y() - a.position.y()) / (2 * h), 1e-7);
        DOUBLES_EQUAL(b.acceleration.y(), (c.velocity.y() - a.velocity.y()) / (2 * h), 1e-7);
        DOUBLES_EQUAL(b.jerk.y(), (c.acceleration.y() - a.acceleration.y()) / (2 * h), 1e-5);
    }
    // At the blend's ends value, rate and acceleration meet the plan's.
    for (double edge : {7.4 - kT, 7.4 + kT}) {
        const ReferenceSample in = plan.sample(edge - 1e-9), out = plan.sample(edge + 1e-9);
        DOUBLES_EQUAL(out.position.y(), in.position.y(), 1e-9);
        DOUBLES_EQUAL(out.velocity.y(), in.velocity.y(), 1e-8);
        DOUBLES_EQUAL(out.acceleration.y(), in.acceleration.y(), 1e-7);
    }
}

TEST(TrajectoryCornerBlend, PositionStepsAndYawCornersToo) {
    // A step of position is not a velocity corner: it still jumps. A yaw
    // ramp's corner is rounded like a position's.
    Trajectory tr(Vec3(0, 0, 0), 0.0);
    CHECK(tr.add({2.0, Vec3(1, 0, 0), 0.0, SetpointShape::kStep}));
    CHECK(tr.add({6.0, Vec3(1, 0, 0), 0.4, SetpointShape::kLinear}));  // yaw 0.1 rad/s
    tr.setCornerBlend(1.0);
    DOUBLES_EQUAL(0.0, tr.sample(2.0 - 1e-9).position.x(), 0.0);
    DOUBLES_EQUAL(1.0, tr.sample(2.0).position.x(), 0.0);
    DOUBLES_EQUAL(5.0 / 32.0 * 0.1 * 1.0, tr.sample(2.0).yaw, 1e-12);
    DOUBLES_EQUAL(0.05, tr.sample(2.0).yaw_rate, 1e-12);
    DOUBLES_EQUAL(0.4 - 5.0 / 32.0 * 0.1, tr.sample(6.0).yaw, 1e-12);
}
