// Desired attitude of Section 3.2: eq. 15 (with issue 3's misprint fix),
// the tilt limit, degenerate cases, Omega_d and its derivative, f = R^T f_d.
#include <cmath>
#include <cstdio>

#include "control/attitude_reference.hpp"

// CppUTest last: its leak detector redefines `new` for everything after it.
#include <CppUTest/TestHarness.h>

using namespace rigidlift::control;

namespace {

constexpr double kMg = 2.695 * 9.81;

AttitudeReferenceParams params() {
    AttitudeReferenceParams p;
    p.max_tilt = 0.5;   // rad, ~29 degrees
    p.min_force = 0.5;  // N
    return p;
}

Mat3 rz(double yaw) {
    return Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
}

double tiltOf(const Mat3& r) {
    return std::acos(std::clamp(r(2, 2), -1.0, 1.0));
}

AttitudeReferenceInput at(const Vec3& f, double yaw) {
    AttitudeReferenceInput in;
    in.force = f;
    in.yaw = yaw;
    return in;
}

// A smooth force trajectory and yaw, with exact first and second derivatives.
struct Trajectory {
    Vec3 base, amp, freq, phase;
    double yaw0, yaw_rate, yaw_amp, yaw_freq;
    AttitudeReferenceInput operator()(double t) const {
        AttitudeReferenceInput in;
        for (int i = 0; i < 3; ++i) {
            const double a = freq(i) * t + phase(i);
            in.force(i) = base(i) + amp(i) * std::sin(a);
            in.force_rate(i) = amp(i) * freq(i) * std::cos(a);
            in.force_acceleration(i) = -amp(i) * freq(i) * freq(i) * std::sin(a);
        }
        const double b = yaw_freq * t;
        in.yaw = yaw0 + yaw_rate * t + yaw_amp * std::sin(b);
        in.yaw_rate = yaw_rate + yaw_amp * yaw_freq * std::cos(b);
        in.yaw_acceleration = -yaw_amp * yaw_freq * yaw_freq * std::sin(b);
        return in;
    }
};

}  // namespace

TEST_GROUP(AttitudeReference){};

TEST(AttitudeReference, HoverGivesYawOnly) {
    // f_d = m g z_I: phi_d = asin(0) = 0, theta_d = atan(0) = 0, so eq. 15 is Rz(psi_d).
    for (double yaw : {0.0, 0.7, -2.5, 3.1}) {
        AttitudeReferenceInput in = at(Vec3(0, 0, kMg), yaw);
        in.yaw_rate = 0.3;
        const AttitudeSetpoint s = attitudeSetpoint(params(), in);
        CHECK(((s.rotation - rz(yaw)).cwiseAbs().maxCoeff() < 1e-15));
        DOUBLES_EQUAL(0.0, s.roll, 1e-15);
        DOUBLES_EQUAL(0.0, s.pitch, 1e-15);
        DOUBLES_EQUAL(yaw, s.yaw, 1e-15);
        // A pure yaw rotation at psi_d' has body rate [0, 0, psi_d'].
        CHECK(((s.angular_velocity - Vec3(0, 0, 0.3)).cwiseAbs().maxCoeff() < 1e-15));
        CHECK_FALSE(s.tilt_limited || s.degenerate || s.fault);
        // f = R^T f_d at hover: all thrust along body z.
        CHECK(((bodyForce(s.rotation, in.force) - Vec3(0, 0, kMg)).cwiseAbs().maxCoeff() < 1e-12));
    }
}

TEST(AttitudeReference, AnglesSatisfyTheCorrectedEq15Conditions) {
    // Issue 3's fix of eq. 15: sin(phi) = (f1 s_psi - f2 c_psi) / ||f||,
    // tan(theta) = (f1 c_psi + f2 s_psi) / f3. Also R_d = Rz Ry Rx of those
    // angles (eq. 15 is eq. 21's form), orthonormal, and its z axis is f/||f||.
    // All quantities are O(1) and a few operations deep: 1e-14.
    const Vec3 forces[] = {Vec3(3.0, -2.0, 25.0), Vec3(-5.0, 4.0, 20.0), Vec3(0.0, 6.0, 30.0),
                           Vec3(7.0, 0.5, 18.0)};
    for (const Vec3& f : forces) {
        for (double yaw : {0.0, 0.4, -1.9, 2.8}) {
            const AttitudeSetpoint s = attitudeSetpoint(params(), at(f, yaw));
            CHECK_FALSE(s.tilt_limited || s.degenerate);
            const double sp = std::sin(yaw), cp = std::cos(yaw);
            DOUBLES_EQUAL((f.x() * sp - f.y() * cp) / f.norm(), std::sin(s.roll), 1e-14);
            DOUBLES_EQUAL((f.x() * cp + f.y() * sp) / f.z(), std::tan(s.pitch), 1e-14);
            CHECK(((s.rotation - rotationFromRollPitchYaw(s.roll, s.pitch, yaw))
                       .cwiseAbs()
                       .maxCoeff() < 1e-14));
            CHECK(((s.rotation.transpose() * s.rotation - Mat3::Identity()).cwiseAbs().maxCoeff() <
                   1e-14));
            CHECK(((s.rotation.col(2) - f.normalized()).cwiseAbs().maxCoeff() < 1e-14));
            // f = R^T f_d: the allocation then sees a pure body-z force.
            CHECK(
                ((bodyForce(s.rotation, f) - Vec3(0, 0, f.norm())).cwiseAbs().maxCoeff() < 1e-12));
        }
    }
}

TEST(AttitudeReference, TiltLimitHolds) {
    const AttitudeReferenceParams p = params();
    // Beyond max_tilt (including below the horizon with a horizontal part):
    // R_d's z axis sits at exactly max_tilt from world z, with f_d's heading.
    const Vec3 forces[] = {Vec3(30.0, 0.0, 20.0), Vec3(-10.0, 25.0, 5.0), Vec3(8.0, -6.0, 0.0),
                           Vec3(8.0, 6.0, -4.0)};
    for (const Vec3& f : forces) {
        const AttitudeSetpoint s = attitudeSetpoint(p, at(f, 0.6));
        CHECK(s.tilt_limited);
        CHECK_FALSE(s.degenerate);
        CHECK(tiltOf(s.rotation) <= p.max_tilt + 1e-12);
        DOUBLES_EQUAL(p.max_tilt, tiltOf(s.rotation), 1e-12);
        const double heading = std::atan2(s.rotation(1, 2), s.rotation(0, 2));
        DOUBLES_EQUAL(std::atan2(f.y(), f.x()), heading, 1e-12);
    }
    // Just inside the cone: not limited, and z axis along f.
    const Vec3 inside(std::tan(p.max_tilt - 1e-3) * 20.0, 0.0, 20.0);
    const AttitudeSetpoint s = attitudeSetpoint(p, at(inside, 0.0));
    CHECK_FALSE(s.tilt_limited);
    DOUBLES_EQUAL(p.max_tilt - 1e-3, tiltOf(s.rotation), 1e-12);
}

TEST(AttitudeReference, DownwardOrNearZeroForceHoldsLevelAtTheCommandedYaw) {
    const AttitudeReferenceParams p = params();
    const double yaw = 1.2;
    const Vec3 forces[] = {Vec3(0.0, 0.0, -10.0),   // straight down
                           Vec3(0.3, -0.2, -10.0),  // down, horizontal part below min_force
                           Vec3(0.1, 0.1, 0.2),     // ||f_d|| < min_force
                           Vec3::Zero()};
    for (const Vec3& f : forces) {
        AttitudeReferenceInput in = at(f, yaw);
        in.yaw_rate = -0.4;
        in.yaw_acceleration = 0.2;
        in.force_rate = Vec3(5.0, -3.0, 1.0);  // ignored: no direction to follow
        const AttitudeSetpoint s = attitudeSetpoint(p, in);
        CHECK(s.degenerate);
        CHECK_FALSE(s.fault);
        CHECK(((s.rotation - rz(yaw)).cwiseAbs().maxCoeff() < 1e-15));
        CHECK(((s.angular_velocity - Vec3(0, 0, -0.4)).cwiseAbs().maxCoeff() < 1e-15));
        CHECK(((s.angular_acceleration - Vec3(0, 0, 0.2)).cwiseAbs().maxCoeff() < 1e-15));
    }
}

TEST(AttitudeReference, NonFiniteInputGivesALevelSetpointAndAFault) {
    AttitudeReferenceInput in = at(Vec3(1.0, NAN, 20.0), 0.5);
    AttitudeSetpoint s = attitudeSetpoint(params(), in);
    CHECK(s.fault);
    CHECK(((s.rotation - rz(0.5)).cwiseAbs().maxCoeff() < 1e-15));
    in = at(Vec3(1.0, 0.0, 20.0), INFINITY);
    s = attitudeSetpoint(params(), in);
    CHECK(s.fault);
    CHECK(s.rotation.allFinite() && s.angular_velocity.allFinite() &&
          s.angular_acceleration.allFinite());
}

TEST(AttitudeReference, RatesMatchCentralDifferencesAlongSmoothTrajectories) {
    // Test oracle: Omega_d ~ vee(R^T (R(t+h) - R(t-h)) / 2h), whose error is
    // h^2/6 |R'''| (truncation) + eps/h (round-off). Here |R'''| <~ (|Omega| +
    // |Omega'|^(1/2))^3 ~ 20 for these trajectories (|Omega| <= 1.4 rad/s), so
    // with h = 1e-4: 3e-8 + 2e-12. Likewise for Omega_d' against the central
    // difference of the analytic Omega_d (|Omega'''| ~ 100 -> 2e-7). Asserted:
    // 2e-7 and 1e-6. One trajectory stays inside the tilt cone, one keeps
    // f_d outside it (the limited branch has its own derivative).
    const Trajectory inside{Vec3(0.0, 0.0, kMg),
                            Vec3(6.0, 5.0, 4.0),
                            Vec3(1.3, 2.1, 3.0),
                            Vec3(0.2, 1.0, 0.0),
                            0.3,
                            0.4,
                            0.5,
                            1.7};
    const Trajectory outside{Vec3(30.0, 0.0, 10.0),
                             Vec3(4.0, 20.0, 3.0),
                             Vec3(1.1, 1.7, 2.3),
                             Vec3(0.0, 0.5, 1.0),
                             -0.5,
                             -0.3,
                             0.4,
                             2.2};
    const AttitudeReferenceParams p = params();
    const double h = 1e-4;
    for (int which = 0; which < 2; ++which) {
        const Trajectory& traj = which == 0 ? inside : outside;
        double worst_w = 0.0, worst_wd = 0.0, max_w = 0.0;
        for (int k = 0; k <= 60; ++k) {
            const double t = 0.1 * k;
            const AttitudeSetpoint s = attitudeSetpoint(p, traj(t));
            const AttitudeSetpoint sp = attitudeSetpoint(p, traj(t + h));
            const AttitudeSetpoint sm = attitudeSetpoint(p, traj(t - h));
            CHECK(s.tilt_limited == (which == 1) && sp.tilt_limited == s.tilt_limited &&
                  sm.tilt_limited == s.tilt_limited);
            const Mat3 m = s.rotation.transpose() * (sp.rotation - sm.rotation) / (2 * h);
            const Vec3 w_fd = 0.5 * Vec3(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1));
            const Vec3 wd_fd = (sp.angular_velocity - sm.angular_velocity) / (2 * h);
            worst_w = std::max(worst_w, (s.angular_velocity - w_fd).cwiseAbs().maxCoeff());
            worst_wd = std::max(worst_wd, (s.angular_acceleration - wd_fd).cwiseAbs().maxCoeff());
            max_w = std::max(max_w, s.angular_velocity.norm());
        }
        std::printf(
            "\n  Omega_d vs central difference (%s cone): |Omega| <= %.2f, err %.2e, "
            "Omega_d' err %.2e",
            which ? "outside" : "inside", max_w, worst_w, worst_wd);
        CHECK(max_w > 0.5);  // the trajectory really rotates
        CHECK(worst_w < 2e-7);
        CHECK(worst_wd < 1e-6);
    }
}
