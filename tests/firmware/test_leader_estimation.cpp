// The leader's estimation on its own: alignment from the averaged
// accelerometer and the mocap yaw, IMU health counted in ticks, and the
// motion-capture acceleration of C (the input-free ESO's q3) against a
// trajectory whose acceleration is known.
#include <algorithm>
#include <cmath>
#include <complex>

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

namespace {

// The largest |roll| and |pitch| of the system estimate over the last 10 s of
// a 30 s flight held exactly level at `yaw` while C accelerates with
// a(t) = amplitude sin(w (t - 1)) (world frame, from t = 1 s, after
// alignment). A level team's IMU reads R_1^T R^T (a + g z) and its gyro reads
// zero, so every radian the estimate tilts is error.
struct TiltLeak {
    double roll = 0.0;
    double pitch = 0.0;
};

TiltLeak leakUnderLateralAcceleration(const Vec3& accel_match, const Vec3& amplitude, double omega,
                                      double yaw) {
    // The paper's leader is rolled -0.102 rad; turning it 0.6 rad in yaw as
    // well makes its own x and y axes differ from the system's, so a mix made
    // in the leader's axes instead of the system's fails below.
    const Mat3 mounting = control::rotationFromRollPitchYaw(-0.102, 0.0, 0.6);
    const Mat3 system = control::rotationFromRollPitchYaw(0.0, 0.0, yaw);
    LeaderEstimationParams p = params(mounting, 12.0);
    p.accel_match = accel_match;
    LeaderEstimation e(p);
    TiltLeak leak;
    for (int k = 0; k <= 30'000; ++k) {
        const double t = 0.001 * k;
        const double tau = std::max(0.0, t - 1.0);
        const Vec3 a = t > 1.0 ? Vec3(amplitude * std::sin(omega * tau)) : Vec3::Zero();
        // r'' = a with r(1) = r'(1) = 0.
        const Vec3 r = amplitude * (tau / omega - std::sin(omega * tau) / (omega * omega));
        if (k % 10 == 0) {
            e.noteMocap();
            e.motionCaptureSlot(true, r + Vec3(0, 0, 0.6), t > 1.0);
        }
        hal::ImuSample s;
        s.time = k * kMs;
        s.accel = mounting.transpose() * (system.transpose() * (a + Vec3(0, 0, kG)));
        e.imuTick(&s, yaw);
        if (t >= 20.0) {
            const Mat3& R = e.estimate().rotation;
            leak.roll = std::max(leak.roll, std::abs(std::atan2(R(2, 1), R(2, 2))));
            leak.pitch = std::max(leak.pitch, std::abs(std::asin(-R(2, 0))));
        }
    }
    return leak;
}

}  // namespace

TEST(LeaderEstimation, DelayMatchingRemovesTheTiltLeakOnTheMatchedBodyAxesOnly) {
    // docs/robustness.md, cause 2: the motion-capture acceleration reaches
    // the estimator as H a, H = w^3 / (s + w)^3, while the accelerometer reads
    // a at once. Compared raw, the Mahony filter (C = k_acc + k_acc_bias / s)
    // tilts by e = C (1 - H) / (s + C) a_b / g, a_b the acceleration along the
    // body axis: body y turns roll, body x pitch. Matched on an axis, both
    // sides carry H and that axis's tilt error vanishes. The selection is in
    // the system's body axes: not the leader's (mounted rolled and turned),
    // nor the world's (the team flies turned in yaw in the last case). Body z
    // is not checked: along the estimate's own vertical a mismatch only
    // scales the specific force and turns nothing.
    const double omega = 3.0, w = 12.0;
    const std::complex<double> s(0.0, omega);
    const std::complex<double> c = 1.0 + 0.25 / s;  // params(): k_acc 1, k_acc_bias 0.25
    const std::complex<double> h = std::pow(w / (s + w), 3);
    const double leak_per_g = std::abs(c * (1.0 - h) / (s + c)) / kG;  // rad per m/s^2
    // The discrete 100 Hz observer and the held mocap sample shift H's phase by
    // about omega * 5 ms = 0.015 rad: |1 - H| (0.69 here) moves by about 2 %,
    // so each raw leak is checked to 5 %. Matched, what is left is second
    // order (the world-frame filter turned by a slowly moving estimate): under
    // 2 % of the raw leak.
    const auto expectRaw = [&](double measured, double body_amplitude) {
        DOUBLES_EQUAL(leak_per_g * body_amplitude, measured, 0.05 * leak_per_g * body_amplitude);
    };
    const auto expectMatched = [&](double measured, double reference_amplitude) {
        CHECK(measured < 0.02 * leak_per_g * reference_amplitude);
    };

    // Level at yaw 0, 0.5 m/s^2 on world x and y (= body x and y): 0.0115 rad.
    const Vec3 both(0.5, 0.5, 0.0);
    const TiltLeak none = leakUnderLateralAcceleration(Vec3(0, 0, 0), both, omega, 0.0);
    expectRaw(none.roll, 0.5);
    expectRaw(none.pitch, 0.5);
    const TiltLeak all = leakUnderLateralAcceleration(Vec3(1, 1, 1), both, omega, 0.0);
    expectMatched(all.roll, 0.5);
    expectMatched(all.pitch, 0.5);
    // Table 2's board: roll matched, pitch keeps its lagged comparison.
    const TiltLeak roll_only = leakUnderLateralAcceleration(Vec3(0, 1, 1), both, omega, 0.0);
    expectMatched(roll_only.roll, 0.5);
    expectRaw(roll_only.pitch, 0.5);

    // Turned 1 rad in yaw, 0.5 m/s^2 on world x only: body x gets 0.5 cos 1,
    // body y 0.5 sin 1. A mix in the world's axes would leave roll its leak.
    const double yaw = 1.0;
    const TiltLeak turned =
        leakUnderLateralAcceleration(Vec3(0, 1, 1), Vec3(0.5, 0, 0), omega, yaw);
    expectMatched(turned.roll, 0.5 * std::sin(yaw));
    expectRaw(turned.pitch, 0.5 * std::cos(yaw));
}
