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
