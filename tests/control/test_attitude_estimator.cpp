// Leader attitude estimator: Mahony filter with bias, mocap yaw, mounting R_1.
#include <cmath>

#include "control/attitude_estimator.hpp"

// CppUTest last: its leak detector redefines `new` for everything after it.
#include <CppUTest/TestHarness.h>

using namespace rigidlift::control;

namespace {

constexpr double kDt = 0.001;
constexpr double kG = 9.81;
constexpr double kDeg = M_PI / 180.0;

Mat3 expSo3(const Vec3& w) {
    const double a = w.norm();
    if (a < 1e-300) return Mat3::Identity();
    return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

double angleBetween(const Mat3& a, const Mat3& b) {
    return Eigen::AngleAxisd(Mat3(a.transpose() * b)).angle();
}

double tiltBetween(const Mat3& a, const Mat3& b) {
    const Vec3 ua = a.transpose() * Vec3::UnitZ(), ub = b.transpose() * Vec3::UnitZ();
    return std::atan2(ua.cross(ub).norm(), ua.dot(ub));
}

double yawOf(const Mat3& r) {
    return std::atan2(r(1, 0), r(0, 0));
}

// Analytic truth: the system turns at a constant body rate, so
// R(t) = R0 exp(Omega t) exactly; the leader is R R_1 and turns at R_1^T Omega.
struct Truth {
    Mat3 r1 = Mat3::Identity();
    Mat3 r0 = Mat3::Identity();
    Vec3 omega = Vec3::Zero();           // system body rate
    Vec3 bias = Vec3::Zero();            // gyro bias, leader frame
    Vec3 accel_inertial = Vec3::Zero();  // CoM acceleration, inertial
    Mat3 system(double t) const { return r0 * expSo3(omega * t); }
    AttitudeEstimatorInput input(long k, bool mocap) const {
        const double t = static_cast<double>(k) * kDt;
        const Mat3 r_leader = system(t) * r1;
        AttitudeEstimatorInput in;
        in.dt = kDt;
        in.gyro = r1.transpose() * omega + bias;
        // Specific force: a - gravity = a + g z_I (z up), in the leader frame.
        in.specific_force = r_leader.transpose() * (accel_inertial + kG * Vec3::UnitZ());
        // Mocap at 100 Hz.
        in.mocap_valid = mocap && k % 10 == 0;
        in.mocap_yaw = yawOf(system(t));
        return in;
    }
};

AttitudeEstimatorParams paramsFor(const Mat3& r1) {
    AttitudeEstimatorParams p;
    p.leader_mounting = r1;
    p.gravity = kG;
    return p;
}

}  // namespace

TEST_GROUP(AttitudeEstimator){};

TEST(AttitudeEstimator, ConvergesFrom30DegreesOff) {
    // Linearised, each error component (two tilt axes from the accelerometer,
    // yaw from mocap) and its bias error obey s^2 + k s + k_b = 0 with k = 1,
    // k_b = 0.25: a double pole at a = -0.5 1/s. From an angle x0 with no bias
    // error, x(t) = x0 (1 - a t) e^{-a t}: at 10 s 0.52 * 4 e^-5 = 0.014 rad,
    // at 40 s 0.52 * 19 e^-20 = 2e-8 rad. The first seconds are nonlinear
    // (sin 30 deg = 0.48 rad of innovation for 0.52 rad of error), so allow a
    // factor 2 at 10 s and 500 at 40 s: assert 0.03 rad and 1e-5 rad.
    Truth truth;
    truth.r0 = rotationFromRollPitchYaw(0.0, 0.0, 0.3);
    truth.omega = Vec3(0.0, 0.0, 0.1);
    AttitudeEstimator est(paramsFor(truth.r1));
    est.reset(truth.r0 * expSo3(30.0 * kDeg * Vec3(1, 1, 1).normalized()));
    AttitudeEstimatorOutput out;
    for (long k = 1; k <= 40000; ++k) {
        out = est.step(truth.input(k, true));
        if (k == 1) {
            DOUBLES_EQUAL(30.0 * kDeg, angleBetween(out.rotation, truth.system(kDt)), 1e-3);
            CHECK(!out.converged);
        }
        if (k == 10000) CHECK(angleBetween(out.rotation, truth.system(10.0)) < 0.03);
    }
    CHECK(angleBetween(out.rotation, truth.system(40.0)) < 1e-5);
    CHECK(out.converged);
    CHECK(!out.yaw_stale);
}

TEST(AttitudeEstimator, RecoversAConstantGyroBias) {
    // 0.1 deg/s = 1.745e-3 rad/s on each leader axis, leader mounted rolled
    // -0.102 rad, system yawing at 0.1 rad/s; the estimate starts on the true
    // attitude with zero bias. The bias error decays as (1 + a t) e^{-a t},
    // a = 0.5 1/s: after 60 s, 31 e^-30 = 3e-12 of the bias (5e-15 rad/s)
    // remains. The two components across the vertical come from the
    // accelerometer, the vertical one from the mocap yaw. Assert 1e-9 rad/s per
    // axis (6e-7 of the bias): room for round-off over 60000 steps, the
    // nonlinear start and the 100 Hz sampling of yaw.
    Truth truth;
    truth.r1 = rotationFromRollPitchYaw(-0.102, 0.0, 0.0);
    truth.r0 = rotationFromRollPitchYaw(0.0, 0.0, 0.4);
    truth.omega = Vec3(0.0, 0.0, 0.1);
    truth.bias = Vec3::Constant(0.1 * kDeg);
    AttitudeEstimator est(paramsFor(truth.r1));
    est.reset(truth.r0);
    AttitudeEstimatorOutput out;
    for (long k = 1; k <= 60000; ++k) out = est.step(truth.input(k, true));
    for (int i = 0; i < 3; ++i) DOUBLES_EQUAL(truth.bias(i), out.gyro_bias(i), 1e-9);
    // Bias-corrected rate: Omega = R_1 (gyro - b-hat) is the true system rate.
    DOUBLES_EQUAL(0.0, (out.angular_velocity - truth.omega).norm(), 2e-9);
}

TEST(AttitudeEstimator, StaysSaneThroughAMocapDropout) {
    // Converge 30 s with mocap (bias 0.1 deg/s per axis; residual bias error
    // 16 e^-15 of it), then mocap drops for 10 s while the gyro's z bias steps
    // by 0.08 rad/s. Level leader, R_1 = I: that bias is vertical, invisible to
    // the accelerometer, so yaw drifts by 0.08 * 10 = 0.8 rad while the tilt
    // stays right. Yaw is stale 0.5 s after the last sample.
    Truth truth;
    truth.r0 = rotationFromRollPitchYaw(0.0, 0.0, -0.5);
    truth.omega = Vec3(0.0, 0.0, 0.2);
    truth.bias = Vec3::Constant(0.1 * kDeg);
    const AttitudeEstimatorParams p = paramsFor(truth.r1);
    AttitudeEstimator est(p);
    est.reset(truth.r0);
    AttitudeEstimatorOutput out;
    auto yawError = [&](long k) {
        return std::remainder(
            yawOf(out.rotation) - yawOf(truth.system(static_cast<double>(k) * kDt)), 2 * M_PI);
    };
    long k = 1;
    for (; k <= 30000; ++k) out = est.step(truth.input(k, true));
    CHECK(!out.yaw_stale);
    CHECK(std::abs(yawError(k - 1)) < 1e-6);
    const long last_sample = 30000;
    truth.bias.z() += 0.08;
    for (; k <= 40000; ++k) {
        out = est.step(truth.input(k, false));
        const long age = k - last_sample;
        if (age <= 499) CHECK(!out.yaw_stale);
        if (age >= 501) CHECK(out.yaw_stale);
        CHECK(!out.converged || age <= 501);
        CHECK(tiltBetween(out.rotation, truth.system(static_cast<double>(k) * kDt)) < 1e-6);
    }
    // Pure gyro integration: 0.8 rad of drift, to the 1e-6 of the bias residual * 10 s.
    DOUBLES_EQUAL(0.08 * 10.0, yawError(k - 1), 1e-4);

    // Mocap returns. The innovation (-0.8 rad) asks k_yaw * 0.8 = 0.8 rad/s,
    // above the 0.5 rad/s cap: per 1 ms step the yaw error may change by at most
    // (0.5 + 0.08 bias error) * 1e-3 = 0.58e-3 rad, and the cap is reached.
    double previous = yawError(k - 1), worst_step = 0.0;
    for (; k <= 70000; ++k) {
        out = est.step(truth.input(k, true));
        if (k == 40000 + 10) CHECK(!out.yaw_stale);  // first sample after the gap
        const double e = yawError(k);
        worst_step = std::max(worst_step, std::abs(e - previous));
        previous = e;
    }
    CHECK(worst_step <= 0.58e-3 + 1e-9);
    CHECK(worst_step > 0.45e-3);
    // 30 s later: converged again, the bias step learnt.
    CHECK(std::abs(yawError(k - 1)) < 1e-3);
    DOUBLES_EQUAL(truth.bias.z(), out.gyro_bias.z(), 1e-4);
    CHECK(out.converged);
}

TEST(AttitudeEstimator, RejectsAccelerometerUnderStrongAcceleration) {
    // A sustained 5 m/s^2 horizontal acceleration: |a| = sqrt(9.81^2 + 25) =
    // 11.01 m/s^2, 1.20 above g, over the 1.0 threshold, so every sample is
    // ignored and the (bias-free) gyro holds the true level attitude. Accepted,
    // the same samples would pull the estimate towards the thrust direction,
    // atan(5 / 9.81) = 27 deg away; after 5 s (x(t) = x0 (1 - at) e^{-at},
    // a = 0.5, leaves < 0.13 of the 27 deg to go) the tilt is well over 0.3 rad.
    Truth truth;
    truth.accel_inertial = Vec3(5.0, 0.0, 0.0);
    auto run = [&](double threshold, bool& all_rejected) {
        AttitudeEstimatorParams p = paramsFor(truth.r1);
        p.accel_reject_threshold = threshold;
        AttitudeEstimator est(p);
        est.reset(truth.r0);
        all_rejected = true;
        AttitudeEstimatorOutput out;
        for (long k = 1; k <= 5000; ++k) {
            out = est.step(truth.input(k, true));
            all_rejected = all_rejected && out.accel_rejected;
        }
        return tiltBetween(out.rotation, truth.system(5.0));
    };
    bool rejected = false;
    CHECK(run(1.0, rejected) < 1e-9);
    CHECK(rejected);
    CHECK(run(2.0, rejected) > 0.3);
    CHECK(!rejected);
    // A gentle 0.5 m/s^2 changes |a| by 0.013 m/s^2 only: accepted.
    truth.accel_inertial = Vec3(0.5, 0.0, 0.0);
    AttitudeEstimator est(paramsFor(truth.r1));
    CHECK(!est.step(truth.input(1, true)).accel_rejected);
}

TEST(AttitudeEstimator, ExpressesAttitudeThroughTheLeaderMounting) {
    // Leader rolled -0.102 rad on the payload (vehicle 1 of the qdrone pair).
    // The system turns at Omega = [0.1, -0.2, 0.3] rad/s, the leader at
    // R_1^T Omega. Starting on the truth, the filter's innovations stay zero
    // and the exact exponential-map propagation keeps R = R_leader R_1^T on
    // the truth to round-off (1e-9 rad over 3 s), and Omega = R_1 omega_leader
    // is the system rate to 1e-12. Without the mounting the output would be
    // the leader attitude, 0.102 rad off.
    Truth truth;
    truth.r1 = rotationFromRollPitchYaw(-0.102, 0.0, 0.0);
    truth.r0 = rotationFromRollPitchYaw(0.0, 0.0, 0.4);
    truth.omega = Vec3(0.1, -0.2, 0.3);
    AttitudeEstimator est(paramsFor(truth.r1));
    est.reset(truth.r0);
    AttitudeEstimatorOutput out = est.step(truth.input(1, true));
    const Vec3 leader_rpy = rollPitchYawFromRotation(out.leader_rotation);
    // Level system, rolled leader; the system has rolled 0.1 rad/s * 1 ms since.
    DOUBLES_EQUAL(-0.102, leader_rpy.x(), 2e-4);
    for (long k = 2; k <= 3000; ++k) {
        out = est.step(truth.input(k, true));
        CHECK(angleBetween(out.rotation, truth.system(static_cast<double>(k) * kDt)) < 1e-9);
    }
    DOUBLES_EQUAL(0.0, (out.angular_velocity - truth.omega).norm(), 1e-12);
    DOUBLES_EQUAL(0.102, angleBetween(out.rotation, out.leader_rotation), 1e-12);
}

TEST(AttitudeEstimator, NonFiniteInputHoldsLastOutputAndFaults) {
    Truth truth;
    AttitudeEstimator est(paramsFor(truth.r1));
    const AttitudeEstimatorOutput good = est.step(truth.input(1, true));
    CHECK(!good.fault);
    AttitudeEstimatorInput in = truth.input(2, true);
    in.gyro.x() = NAN;
    const AttitudeEstimatorOutput bad = est.step(in);
    CHECK(bad.fault);
    DOUBLES_EQUAL(0.0, (bad.rotation - good.rotation).norm(), 0.0);
    in = truth.input(2, true);
    in.dt = 0.0;
    CHECK(est.step(in).fault);
    in = truth.input(2, true);
    in.mocap_valid = true;
    in.mocap_yaw = INFINITY;
    CHECK(est.step(in).fault);
    CHECK(!est.step(truth.input(3, true)).fault);
}
