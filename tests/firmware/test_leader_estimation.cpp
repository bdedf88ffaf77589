// The leader's estimation on its own: alignment from the averaged
// accelerometer and the mocap yaw, IMU health counted in ticks, and the
// motion-capture acceleration of C (the input-free ESO's q3) against a
// trajectory whose acceleration is known.
#include <cmath>

#include "control/math.hpp"
#include "firmware/leader_estimation.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
using control::Mat3;
using control::Vec3;

namespace {

constexpr hal::Nanoseconds kMs = 1'000'000;
constexpr double kG = 9.81;

LeaderEstimationParams params(const Mat3& mounting, double w0) {
    LeaderEstimationParams p;
    p.mounting = mounting;
    p.estimator.leader_mounting = mounting;
    p.estimator.gravity = kG;
    p.gravity = kG;
    p.accel_filter_w0 = w0;
    p.imu_tick_limit = 10;
    return p;
}

// What a still IMU reads when the system's attitude is R: the specific force
// R^T g z_I in the system frame, turned into the leader's own frame.
hal::ImuSample still(const Mat3& mounting, const Mat3& system, hal::Nanoseconds t) {
    hal::ImuSample s;
    s.time = t;
    s.accel = mounting.transpose() * (system.transpose() * Vec3(0, 0, kG));
    return s;
}

}  // namespace

TEST_GROUP(LeaderEstimation){};

TEST(LeaderEstimation, AlignsAfterATenthOfASecondFromGravityAndTheMocapYaw) {
    // The leader is mounted rolled by -0.102 rad (Table 1's vehicle 1); the
    // team sits tilted by roll 0.03, pitch -0.02, yaw 0.8.
    const Mat3 mounting = control::rotationFromRollPitchYaw(-0.102, 0, 0);
    const Mat3 system = control::rotationFromRollPitchYaw(0.03, -0.02, 0.8);
    LeaderEstimation e(params(mounting, 0.0));
    // Without motion capture it cannot know yaw: no alignment.
    for (int k = 0; k < 200; ++k) e.imuTick(nullptr, 0.0);
    hal::ImuSample s = still(mounting, system, 0);
    for (int k = 0; k < 200; ++k) {
        s.time = k * kMs;
        e.imuTick(&s, 0.8);
    }
    CHECK_FALSE(e.aligned());
    e.noteMocap();
    for (int k = 0; k < 99; ++k) {
        s.time += kMs;
        e.imuTick(&s, 0.8);
    }
    CHECK_FALSE(e.aligned());  // 99 of the 100 samples
    s.time += kMs;
    e.imuTick(&s, 0.8);
    CHECK(e.aligned());
    const Vec3 rpy = control::rollPitchYawFromRotation(e.estimate().rotation);
    DOUBLES_EQUAL(0.03, rpy.x(), 1e-6);
    DOUBLES_EQUAL(-0.02, rpy.y(), 1e-6);
    DOUBLES_EQUAL(0.8, rpy.z(), 1e-6);
}

TEST(LeaderEstimation, ImuHealthIsCountedInTicksWithoutASample) {
    const Mat3 I = Mat3::Identity();
    LeaderEstimation e(params(I, 0.0));
    e.noteMocap();
    hal::ImuSample s = still(I, I, 0);
    for (int k = 0; k < 100; ++k) {
        s.time = k * kMs;
        e.imuTick(&s, 0.0);
    }
    CHECK(e.imuHealthy());
    for (int k = 0; k < 10; ++k) e.imuTick(nullptr, 0.0);
    CHECK(e.imuHealthy());  // exactly imu_tick_limit missed: still healthy
    e.imuTick(nullptr, 0.0);
    CHECK_FALSE(e.imuHealthy());
    s.time += 20 * kMs;
    e.imuTick(&s, 0.0);
    CHECK(e.imuHealthy());
}

TEST(LeaderEstimation, MotionCaptureAccelerationTracksAConstantAcceleration) {
    // r(t) = a t^2 / 2 sampled at 100 Hz. The input-free ESO's disturbance
    // state converges to r'' = a; its error obeys (s + w0)^3 (a triple pole),
    // so after 3 s at w0 = 8 (24 time constants) it is far below 1e-4 of a.
    LeaderEstimation e(params(Mat3::Identity(), 8.0));
    const Vec3 a(0.4, -0.3, 0.2);
    for (int k = 0; k <= 300; ++k) {
        const double t = 0.01 * k;
        e.motionCaptureSlot(true, 0.5 * a * t * t, true);
    }
    CHECK((e.inertialAcceleration() - a).norm() < 1e-4 * a.norm());
    // On the ground the team cannot accelerate: zero whatever the mocap says.
    e.motionCaptureSlot(true, 0.5 * a * 9.0, false);
    CHECK(e.inertialAcceleration() == Vec3::Zero());
    // Stale motion capture: no acceleration is claimed.
    e.motionCaptureSlot(false, Vec3::Zero(), true);
    CHECK(e.inertialAcceleration() == Vec3::Zero());
}

TEST(LeaderEstimation, WithoutTheFilterNoAccelerationIsEverClaimed) {
    LeaderEstimation e(params(Mat3::Identity(), 0.0));
    for (int k = 0; k < 100; ++k) e.motionCaptureSlot(true, Vec3(0.001 * k * k, 0, 0), true);
    CHECK(e.inertialAcceleration() == Vec3::Zero());
}
