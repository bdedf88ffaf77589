// Attitude loop of Section 3.2: the observer of eq. 16, the controller of
// eq. 19, and Theorem 8's mu interval (eq. 20, Appendix C).
#include <cmath>
#include <random>

#include "control/attitude_loop.hpp"
#include "linear_algebra.hpp"

// CppUTest last: its leak detector redefines `new` for everything after it.
#include <CppUTest/TestHarness.h>

using namespace rigidlift::control;

namespace {

// J about C of the qdrone pair (test_team_model.cpp derives it by hand).
Mat3 qdroneInertia() {
    Mat3 j;
    j << 0.779193442, -0.02762144, 0.000049324, -0.02762144, 0.0176910741, 0.0012232383,
        0.000049324, 0.0012232383, 0.7897326239;
    return j;
}

AttitudeLoopParams tableTwo(double gamma = 0.0005) {
    AttitudeLoopParams p;
    p.inertia = qdroneInertia();
    p.k_r = 3.9;
    p.k_omega = 1.3;
    p.gamma = gamma;
    p.dt = 0.001;
    return p;
}

Mat3 expSo3(const Vec3& w) {
    const double a = w.norm();
    if (a < 1e-300) return Mat3::Identity();
    return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

// Rigid-body test plant, eqs. 3-4: J Omega-dot = -Omega x J Omega + tau + d2,
// R-dot = R Omega^x. Omega by RK4, R by the exponential map of the mid-step
// rate, so R stays on SO(3) to round-off. tau and d2 are held over the step.
struct Plant {
    Mat3 j, j_inv;
    Mat3 r = Mat3::Identity();
    Vec3 omega = Vec3::Zero();
    explicit Plant(const Mat3& inertia) : j(inertia), j_inv(inertia.inverse()) {}
    Vec3 accel(const Vec3& w, const Vec3& tau, const Vec3& d) const {
        return j_inv * (-w.cross(j * w) + tau + d);
    }
    void advance(const Vec3& tau, const Vec3& d, double dt, int substeps = 1) {
        const double h = dt / substeps;
        for (int s = 0; s < substeps; ++s) {
            const Vec3 k1 = accel(omega, tau, d);
            const Vec3 k2 = accel(omega + 0.5 * h * k1, tau, d);
            const Vec3 k3 = accel(omega + 0.5 * h * k2, tau, d);
            const Vec3 k4 = accel(omega + h * k3, tau, d);
            const Vec3 next = omega + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
            r = r * expSo3(0.5 * (omega + next) * h);
            omega = next;
        }
    }
};

Mat3 randomRotation(std::mt19937& rng) {
    std::normal_distribution<double> n(0.0, 1.0);
    Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
    return q.normalized().toRotationMatrix();
}

// Regulate to R_d = I from an initial attitude, with a constant d2.
struct RegulationResult {
    double final_angle;
    Vec3 final_rotation_error;
    double initial_angle;
};

RegulationResult regulate(const AttitudeLoopParams& p, const Mat3& r0, const Vec3& d2,
                          double t_end) {
    AttitudeLoop loop(p);
    Plant plant(p.inertia);
    plant.r = r0;
    loop.reset(plant.omega);
    AttitudeLoopInput in;
    Vec3 applied = Vec3::Zero();
    RegulationResult res{0.0, Vec3::Zero(), 0.0};
    const int steps = static_cast<int>(std::lround(t_end / p.dt));
    for (int k = 0; k < steps; ++k) {
        in.rotation = plant.r;
        in.angular_velocity = plant.omega;
        in.applied_torque = applied;
        const AttitudeLoopOutput out = loop.step(in);
        CHECK(!out.fault);
        if (k == 0) res.initial_angle = out.attitude_error_angle;
        res.final_angle = out.attitude_error_angle;
        res.final_rotation_error = out.rotation_error;
        applied = out.torque;
        plant.advance(applied, d2, p.dt);
    }
    return res;
}

}  // namespace

TEST_GROUP(AttitudeLoop){};

TEST(AttitudeLoop, RotationErrorNormIsTwiceSineOfAngle) {
    // eq. C.5: with q = R^T R_d = exp(Theta a^x), q - q^T = 2 sin(Theta) a^x
    // (Rodrigues), so e_R = (q^T - q)^vee = -2 sin(Theta) a: ||e_R|| = 2 sin(Theta),
    // with no 1/2 in the definition. Round-off in a product of two rotations is
    // ~1e-15, hence 1e-12.
    std::mt19937 rng(7);
    AttitudeLoop loop(tableTwo());
    for (int k = 0; k < 200; ++k) {
        AttitudeLoopInput in;
        in.rotation = randomRotation(rng);
        in.rotation_desired = randomRotation(rng);
        const Eigen::AngleAxisd aa(Mat3(in.rotation.transpose() * in.rotation_desired));
        const AttitudeLoopOutput out = loop.step(in);
        DOUBLES_EQUAL(2.0 * std::sin(aa.angle()), out.rotation_error.norm(), 1e-12);
        DOUBLES_EQUAL(0.0, (out.rotation_error + 2.0 * std::sin(aa.angle()) * aa.axis()).norm(),
                      1e-12);
        DOUBLES_EQUAL(aa.angle(), out.attitude_error_angle, 1e-9);
    }
}

TEST(AttitudeLoop, RateErrorComparesRatesInTheBodyFrame) {
    // A body rigidly offset from the desired frame, R = R_d P with P constant,
    // spins with the desired frame: Omega = P^T Omega_d. Then E_Omega =
    // Omega - R^T R_d Omega_d = P^T Omega_d - P^T Omega_d = 0 exactly, while the
    // paper's literal Omega - Omega_d would be (P^T - I) Omega_d, here ~1 rad/s.
    const Mat3 p_offset = expSo3(Vec3(0.0, 0.0, M_PI_2));
    const Vec3 omega_d(1.0, 0.0, 0.2);
    AttitudeLoop loop(tableTwo());
    AttitudeLoopInput in;
    in.rotation_desired = expSo3(Vec3(0.3, -0.2, 0.1));
    in.rotation = in.rotation_desired * p_offset;
    in.angular_velocity_desired = omega_d;
    in.angular_velocity = p_offset.transpose() * omega_d;
    const AttitudeLoopOutput out = loop.step(in);
    DOUBLES_EQUAL(0.0, out.rate_error.norm(), 1e-14);
    DOUBLES_EQUAL(M_PI_2, out.attitude_error_angle, 1e-12);
}

TEST(AttitudeLoop, ConvergesFrom170Degrees) {
    // Linearised about Theta = 0, e_R ~ 2 dtheta, so each principal axis obeys
    // J_k dtheta'' + k_Omega dtheta' + 2 k_R dtheta = 0. With Table 2's gains
    // and the qdrone J (principal moments 0.0167, 0.780, 0.790 kg m^2) the x/z
    // axes are underdamped with envelope rate k_Omega / (2 J_max) = 1.3 / 1.58
    // = 0.82 1/s, the y axis overdamped with slow pole -6.6 1/s. At 170 deg
    // ||e_R|| = 2 sin(170 deg) = 0.35 still gives 1.35 N m of restoring torque,
    // so the large-angle phase takes a few seconds; allowing 5 s for it, the
    // envelope at 20 s is pi * e^{-0.82 * 15} = 1.4e-5. Assert 1e-4 rad.
    const double t_end = 20.0;
    const Vec3 axes[] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(),
                         Vec3(1, -2, 0.5).normalized()};
    for (const Vec3& axis : axes) {
        const RegulationResult res =
            regulate(tableTwo(), expSo3(170.0 * M_PI / 180.0 * axis), Vec3::Zero(), t_end);
        DOUBLES_EQUAL(170.0 * M_PI / 180.0, res.initial_angle, 1e-9);
        CHECK(res.final_angle < 1e-4);
    }
}

TEST(AttitudeLoop, TracksATimeVaryingReferenceWithFeedForward) {
    // R_d rotates with Omega_d(t) = [0.5 sin 2t, 0.8 cos 1.3t, 0.3 + 0.2 sin t]
    // (desired frame), starting on the reference. With the feed-forward
    // J (q Omega_d-dot - Omega x q Omega_d) the error dynamics are eq. C.2 with
    // zero initial state: the only excitation is the 1 ms zero-order hold of
    // tau, a torque lag of ~|tau-dot| dt / 2 with |tau-dot| ~ J |Omega_d-ddot|
    // + gyroscopic ~ 2 N m/s, i.e. ~1e-3 N m, giving |e_R| ~ 1e-3 / k_R and
    // Theta ~ 1.3e-4 rad. Assert 1e-3. Without Omega_d and its derivative (pure
    // feedback) the same run lags by tenths of a radian: assert > 1e-2.
    auto run = [](bool feed_forward) {
        const AttitudeLoopParams p = tableTwo();
        AttitudeLoop loop(p);
        Plant plant(p.inertia);
        auto omega_d = [](double t) {
            return Vec3(0.5 * std::sin(2 * t), 0.8 * std::cos(1.3 * t), 0.3 + 0.2 * std::sin(t));
        };
        auto omega_d_dot = [](double t) {
            return Vec3(1.0 * std::cos(2 * t), -1.04 * std::sin(1.3 * t), 0.2 * std::cos(t));
        };
        Mat3 r_d = Mat3::Identity();
        plant.omega = omega_d(0.0);
        loop.reset(plant.omega);
        Vec3 applied = Vec3::Zero();
        double worst = 0.0;
        const int sub = 2;
        for (int k = 0; k < 10000; ++k) {
            const double t = k * p.dt;
            AttitudeLoopInput in;
            in.rotation = plant.r;
            in.angular_velocity = plant.omega;
            in.rotation_desired = r_d;
            if (feed_forward) {
                in.angular_velocity_desired = omega_d(t);
                in.angular_acceleration_desired = omega_d_dot(t);
            }
            in.applied_torque = applied;
            const AttitudeLoopOutput out = loop.step(in);
            worst = std::max(worst, out.attitude_error_angle);
            applied = out.torque;
            plant.advance(applied, Vec3::Zero(), p.dt, sub);
            // The reference: R_d-dot = R_d Omega_d^x, midpoint exponential map.
            for (int s = 0; s < sub; ++s) {
                const double h = p.dt / sub;
                r_d = r_d * expSo3(omega_d(t + (s + 0.5) * h) * h);
            }
        }
        return worst;
    };
    CHECK(run(true) < 1e-3);
    CHECK(run(false) > 1e-2);
}

TEST(AttitudeLoop, ObserverRemovesConstantDisturbanceButPlainLawDoesNot) {
    // Constant d2 on the plant. At equilibrium (Omega = 0) eq. C.1 gives
    // k_R e_R = d2 - J d2-hat. Without the observer e_R = d2 / k_R exactly; with
    // Gamma = 5 the observer's error decays as e^{-5t}(1 + 5t) (~1e-41 by 20 s)
    // and the loop's slowest mode as e^{-0.82 t} (starting from |e_R| ~ 0.01,
    // 0.01 e^{-0.82 * 20} = 8e-10), so e_R ~ 0. Assert 1e-6 on both.
    const Vec3 d2(0.05, -0.02, 0.01);
    AttitudeLoopParams plain = tableTwo();
    plain.observer_enabled = false;
    const RegulationResult without = regulate(plain, Mat3::Identity(), d2, 20.0);
    DOUBLES_EQUAL(0.0, (without.final_rotation_error - d2 / 3.9).norm(), 1e-6);
    const RegulationResult with = regulate(tableTwo(5.0), Mat3::Identity(), d2, 20.0);
    DOUBLES_EQUAL(0.0, with.final_rotation_error.norm(), 1e-6);
}

namespace {

// Observer-only step response. The body is held at rest (Omega = 0) by an
// applied torque -D against an unknown disturbance D that appears at t = 0.
// Then J^-1 (tau + d2) = 0, and eqs. 17-18 with e = [0; J^-1 D] at t = 0 give
//   e_d2(t) = J^-1 D e^{-Gamma t} (1 + Gamma t)   (double pole at -Gamma),
// so J d2-hat(t) / D = 1 - e^{-Gamma t}(1 + Gamma t) for every axis. With
// Omega and tau constant the zero-order-hold discretisation is exact at the
// samples. 63.2 % (1 - 1/e) is reached at Gamma t = x63, the root of
// e^{-x}(1 + x) = 1/e: x63 = 2.1461932 (bisection by hand), so t63 = 2.1462 / Gamma.
struct StepResponse {
    double t63 = -1.0;       // first sample with J d2-hat / D >= 1 - 1/e
    double worst_dev = 0.0;  // max |measured - theory| over the run
    double final_fraction = 0.0;
};

StepResponse observerStep(double gamma, double t_end) {
    AttitudeLoop loop(tableTwo(gamma));
    loop.reset(Vec3::Zero());
    const Vec3 d(0.2, -0.1, 0.05);
    AttitudeLoopInput in;
    in.applied_torque = -d;
    StepResponse res;
    const long steps = std::lround(t_end / 0.001);
    for (long k = 1; k <= steps; ++k) {
        const AttitudeLoopOutput out = loop.step(in);
        const double t = static_cast<double>(k) * 0.001, x = gamma * t;
        const double theory = -std::expm1(-x) - x * std::exp(-x);
        for (int a = 0; a < 3; ++a) {
            const double fraction = out.disturbance_torque(a) / d(a);
            res.worst_dev = std::max(res.worst_dev, std::abs(fraction - theory));
        }
        res.final_fraction = out.disturbance_torque(0) / d(0);
        if (res.t63 < 0 && res.final_fraction >= 1.0 - std::exp(-1.0)) res.t63 = t;
    }
    return res;
}

}  // namespace

TEST(AttitudeLoop, ObserverStepResponseFollowsTheDoublePole) {
    const double x63 = 2.1461932;
    // Gamma = 5 and 20: t63 = 0.42924 s and 0.10731 s, found to within one 1 ms
    // sample; the whole response matches the closed form to round-off (1e-12).
    for (const double gamma : {5.0, 20.0}) {
        const StepResponse r = observerStep(gamma, 10.0 / gamma);
        DOUBLES_EQUAL(x63 / gamma, r.t63, 0.001);
        CHECK(r.worst_dev < 1e-12);
        // 10 time constants: e^-10 * 11 = 5.0e-4 left.
        DOUBLES_EQUAL(1.0 - 11.0 * std::exp(-10.0), r.final_fraction, 1e-9);
    }
}

TEST(AttitudeLoop, TableTwoGammaIsVerySlow) {
    // Table 2's Gamma = 0.0005: t63 = 2.1462 / 0.0005 = 4292 s, over 71
    // minutes, far beyond any flight. After 20 s (Gamma t = 0.01) the estimate
    // holds 1 - e^-0.01 (1.01) = 1 - 0.99004983 * 1.01 = 4.9668e-5 of the
    // disturbance (series: x^2/2 - x^3/3 = 5e-5 - 3.3e-7). This is the
    // discretisation at Gamma dt = 5e-7, where the plain closed form of the ZOH
    // coefficients would cancel catastrophically: the match is to 1e-12.
    const StepResponse r = observerStep(0.0005, 20.0);
    CHECK(r.t63 < 0.0);  // not reached
    DOUBLES_EQUAL(4.9668e-5, r.final_fraction, 1e-9);
    CHECK(r.worst_dev < 1e-12);
}

namespace {

// The observer-only rig of observerStep: the body at rest, applied torque
// `applied` against the disturbance. Returns J d2-hat after `steps` steps.
Vec3 heldTorque(AttitudeLoop& loop, const Vec3& applied, long steps) {
    AttitudeLoopInput in;
    in.applied_torque = applied;
    AttitudeLoopOutput out;
    for (long k = 0; k < steps; ++k) out = loop.step(in);
    return out.disturbance_torque;
}

AttitudeLoopParams withTakeoffObserver(double gamma, double time) {
    AttitudeLoopParams p = tableTwo();
    p.takeoff_gamma = gamma;
    p.takeoff_time = time;
    return p;
}

}  // namespace

TEST(AttitudeLoop, TakeoffObserverLearnsAtItsGammaThenHoldsAtTableTwos) {
    // A disturbance step D at lift-off (the CoM's torque). For the 1 s
    // window eq. 16 runs at Gamma_t = 20: J d2-hat / D = 1 - e^{-x}(1 + x),
    // x = Gamma_t t (the double pole of eqs. 17-18), 1 - 21 e^-20 = 1 - 4.3e-8
    // at its end. Then Table 2's Gamma from that state: the error left,
    // e = [e_Omega; e_d2] ~ 4e-8 of D, decays at 0.0005 1/s, so over 10 s the
    // estimate stays within 1e-7 of D. A new step D2 after the window is
    // learned as Table 2 learns it: 4.9668e-5 of D2 in 20 s (TableTwoGammaIsVerySlow).
    const double gamma_t = 20.0;
    AttitudeLoop loop(withTakeoffObserver(gamma_t, 1.0));
    loop.reset(Vec3::Zero());
    CHECK(loop.takeoffObserverActive());  // from the take-off command
    loop.liftedOff();                     // at t = 0: the window ends 1 s from here
    CHECK(loop.takeoffObserverActive());
    const Vec3 d(0.2, -0.1, 0.05);
    AttitudeLoopInput in;
    in.applied_torque = -d;
    for (long k = 1; k <= 1000; ++k) {
        const AttitudeLoopOutput out = loop.step(in);
        const double x = gamma_t * static_cast<double>(k) * 0.001;
        const double theory = -std::expm1(-x) - x * std::exp(-x);
        for (int a = 0; a < 3; ++a) DOUBLES_EQUAL(theory, out.disturbance_torque(a) / d(a), 1e-12);
    }
    CHECK_FALSE(loop.takeoffObserverActive());
    const Vec3 held = heldTorque(loop, -d, 10'000);
    for (int a = 0; a < 3; ++a) DOUBLES_EQUAL(1.0, held(a) / d(a), 1e-7);
    // D2 = D on top: the observer now sees 2 D; what it adds, as a fraction of D2.
    const Vec3 after = heldTorque(loop, -2.0 * d, 20'000);
    for (int a = 0; a < 3; ++a) DOUBLES_EQUAL(4.9668e-5, after(a) / d(a) - 1.0, 1e-7);
}

TEST(AttitudeLoop, TakeoffObserverWindowRunsFromTheCommandToItsTimeAfterLiftoff) {
    AttitudeLoop loop(withTakeoffObserver(10.0, 0.5));
    CHECK_FALSE(loop.takeoffObserverActive());  // not before the first take-off
    const Vec3 d(0.1, 0.1, 0.1);
    loop.reset(Vec3::Zero());
    heldTorque(loop, -d, 2000);  // 2 s on the ground: still open
    CHECK(loop.takeoffObserverActive());
    loop.liftedOff();
    heldTorque(loop, -d, 499);
    CHECK(loop.takeoffObserverActive());  // 500 ticks after lift-off in all
    // A faulted step (non-finite input) is not a step of the window.
    AttitudeLoopInput bad;
    bad.angular_velocity = Vec3(NAN, 0, 0);
    CHECK(loop.step(bad).fault);
    CHECK(loop.takeoffObserverActive());
    heldTorque(loop, -d, 1);
    CHECK_FALSE(loop.takeoffObserverActive());
    // Without a lift-off the window closes 30 s (kMaxTakeoffObserverTime)
    // after the command; a late lift-off reopens it for its 0.5 s.
    loop.reset(Vec3::Zero());
    heldTorque(loop, -d, 29'999);
    CHECK(loop.takeoffObserverActive());
    heldTorque(loop, -d, 1);
    CHECK_FALSE(loop.takeoffObserverActive());
    loop.liftedOff();
    CHECK(loop.takeoffObserverActive());
    // New gains keep the count.
    loop.setGains(AttitudeLoopGains(withTakeoffObserver(10.0, 0.5)));
    heldTorque(loop, -d, 499);
    CHECK(loop.takeoffObserverActive());
    heldTorque(loop, -d, 1);
    CHECK_FALSE(loop.takeoffObserverActive());
    // Turned off mid-window: eq. 16 with Table 2's Gamma from the next step,
    // never the degenerate Gamma = 0 step (which would freeze d2-hat).
    AttitudeLoop paper(tableTwo());
    paper.reset(Vec3::Zero());
    loop.reset(Vec3::Zero());
    loop.setGains(AttitudeLoopGains(withTakeoffObserver(0.0, 0.5)));
    CHECK_FALSE(loop.takeoffObserverActive());
    const Vec3 a = heldTorque(paper, -d, 100), b = heldTorque(loop, -d, 100);
    CHECK(a == b);
    CHECK(a(0) > 0.0);
}

TEST(AttitudeLoop, TakeoffObserverOffIsEquationSixteenBitForBit) {
    AttitudeLoop paper(tableTwo()), off(withTakeoffObserver(0.0, 3.0));
    paper.reset(Vec3::Zero());
    off.reset(Vec3::Zero());
    off.liftedOff();
    CHECK_FALSE(off.takeoffObserverActive());
    const Vec3 d(0.1, -0.2, 0.3);
    CHECK(heldTorque(paper, -d, 100) == heldTorque(off, -d, 100));
}

TEST(AttitudeLoop, TakeoffObserverParametersAreChecked) {
    CHECK(AttitudeLoopGains(withTakeoffObserver(10.0, kMaxTakeoffObserverTime)).valid);
    LONGS_EQUAL(3000, AttitudeLoopGains(withTakeoffObserver(10.0, 3.0)).takeoff_ticks);
    // Rounded to the nearest tick, not truncated: 0.0026 s / 1 ms = 2.6 -> 3.
    LONGS_EQUAL(3, AttitudeLoopGains(withTakeoffObserver(10.0, 0.0026)).takeoff_ticks);
    CHECK_FALSE(AttitudeLoopGains(withTakeoffObserver(-1.0, 1.0)).valid);
    CHECK_FALSE(AttitudeLoopGains(withTakeoffObserver(10.0, -1.0)).valid);
    CHECK_FALSE(AttitudeLoopGains(withTakeoffObserver(10.0, kMaxTakeoffObserverTime + 1)).valid);
    CHECK_FALSE(AttitudeLoopGains(withTakeoffObserver(NAN, 1.0)).valid);
}

TEST(AttitudeLoop, ObserverInClosedLoopHasThePredictedRiseTime) {
    // Same double pole while the body moves: eqs. 17-18 do not depend on the
    // controller. A torque step d2 = [0.05, -0.02, 0.01] N m on the plant at
    // t = 0, Gamma = 20: J d2-hat reaches 63.2 % of each component at
    // t63 = 0.1073 s. The plant's rate varies within a period (Omega held over
    // the step), which perturbs the samples by O(Gamma dt) = 2 %: assert 3 ms.
    const AttitudeLoopParams p = tableTwo(20.0);
    AttitudeLoop loop(p);
    Plant plant(p.inertia);
    loop.reset(plant.omega);
    const Vec3 d2(0.05, -0.02, 0.01);
    Vec3 applied = Vec3::Zero();
    double t63[3] = {-1, -1, -1};
    for (int k = 1; k <= 1000; ++k) {
        plant.advance(applied, d2, p.dt);
        AttitudeLoopInput in;
        in.rotation = plant.r;
        in.angular_velocity = plant.omega;
        in.applied_torque = applied;
        const AttitudeLoopOutput out = loop.step(in);
        applied = out.torque;
        for (int a = 0; a < 3; ++a) {
            if (t63[a] < 0 && out.disturbance_torque(a) / d2(a) >= 1.0 - std::exp(-1.0))
                t63[a] = k * p.dt;
        }
    }
    for (int a = 0; a < 3; ++a) DOUBLES_EQUAL(2.1461932 / 20.0, t63[a], 0.003);
}

TEST(AttitudeLoop, MuIntervalForTableTwoMatchesHandDerivation) {
    // Eigenvalues of the qdrone J (entries above). Characteristic polynomial
    // lambda^3 - c2 lambda^2 + c1 lambda - c0 with, by hand from the entries,
    //   c2 = trace J = 1.58661714
    //   c1 = sum of principal 2x2 minors = 0.64234603
    //   c0 = det J = 0.01028259.
    // The small y moment is lambda_min: second-order perturbation from Jyy,
    //   Jyy - Jxy^2/(Jxx - Jyy) - Jyz^2/(Jzz - Jyy) = 0.0176911 - 0.0010019 - 0.0000019 =
    //   0.0166872,
    // and one Newton step on the cubic refines it to lambda_min = 0.01668856.
    // Likewise lambda_max = Jzz + Jyz^2/(Jzz - Jyy) + Jxz^2/(Jzz - Jxx) = 0.78973457.
    // With l = 1/lambda_max = 1.266247, L = 1/lambda_min = 59.92128 (eq. 20):
    //   det bound: 4 k_R k_Omega l / (8 k_R l + k_Omega^2 L^2)
    //            = 4 * 3.9 * 1.3 * 1.266247 / (8 * 3.9 * 1.266247 + 1.69 * 3590.56)
    //            = 25.6793 / (39.5069 + 6068.05) = 0.00420455
    //   eq. C.8:   sqrt(k_R lambda_min / 2) = sqrt(3.9 * 0.01668856 / 2) = 0.180396
    // so mu in (0, 0.0042045): the determinant bound binds, by a factor 43.
    // Tolerances: the hand figures carry 6-7 significant digits.
    const MuInterval mu = attitudeMuInterval(3.9, 1.3, qdroneInertia());
    CHECK(mu.valid);
    DOUBLES_EQUAL(0.0, mu.low, 0.0);
    DOUBLES_EQUAL(0.00420455, mu.high, 1e-8);
    DOUBLES_EQUAL(0.00420455, mu.high_determinant, 1e-8);
    DOUBLES_EQUAL(0.180396, mu.high_lyapunov, 1e-6);

    // Independent check of the closed form: eq. 20's matrix is positive
    // definite just inside the bound and not just outside it.
    const Vec3 eig = rigidlift::test::symmetricEigenvalues(qdroneInertia());
    const double l = 1.0 / eig(2), big_l = 1.0 / eig(0);
    auto minEig20 = [&](double m) {
        Eigen::Matrix2d w;
        w << 3.9 * m * l, -1.3 * m * big_l / 2, -1.3 * m * big_l / 2, 1.3 - 2 * m;
        return rigidlift::test::smallestSymmetricEigenvalue(w);
    };
    CHECK(minEig20(mu.high * (1 - 1e-6)) > 0.0);
    CHECK(minEig20(mu.high * (1 + 1e-6)) < 0.0);
    CHECK(minEig20(mu.high * 0.5) > 0.0);

    CHECK(!attitudeMuInterval(0.0, 1.3, qdroneInertia()).valid);
    CHECK(!attitudeMuInterval(3.9, 1.3, -qdroneInertia()).valid);
}

TEST(AttitudeLoop, AxisScaleSlowsOnlyItsAxisAsTheLinearisedPolesSay) {
    // control.attitude_axis_scale on the pitch axis of a diagonal J (the
    // pair's principal moments): linearised, J_yy theta'' + s k_Omega theta' +
    // 2 s k_R theta = 0 (e_R ~ 2 theta). From theta0 at rest, with real roots
    // p1, p2: theta(t) = theta0 (p2 e^{p1 t} - p1 e^{p2 t}) / (p2 - p1).
    // The tuned board's gains (k_R 10, k_Omega 3) on J_yy = 0.0177: scaled by
    // 0.3, p = -7.89, -43.0 and theta(29 ms) = 0.91 theta0; unscaled, p =
    // -6.95, -162.3 and 0.85 theta0. regulate() reports the angle at the start
    // of its last step, (steps - 1) dt = 29 ms, which is where it is predicted.
    // Tolerance: at 2 mrad the cubic terms of e_R and Omega x J Omega are ~1e-6
    // of the linear ones; the 1 kHz zero-order hold delays the torque by dt / 2
    // on average, an error of |theta'| dt / 2 < 6 /s * 0.5 ms = 0.3 % of
    // theta0 here. Assert 1 %.
    AttitudeLoopParams p = tableTwo();
    p.inertia = Vec3(0.79, 0.0177, 0.78).asDiagonal();
    p.k_r = 10.0;
    p.k_omega = 3.0;
    p.observer_enabled = false;
    const double theta0 = 0.002, t = 0.03, t_reported = t - p.dt;
    const auto predicted = [&](double scale) {
        const double a = 0.0177, b = scale * 3.0, c = 2.0 * scale * 10.0;
        const double disc = std::sqrt(b * b - 4 * a * c);
        const double p1 = (-b + disc) / (2 * a), p2 = (-b - disc) / (2 * a);
        return theta0 * (p2 * std::exp(p1 * t_reported) - p1 * std::exp(p2 * t_reported)) /
               (p2 - p1);
    };
    p.axis_scale = Vec3(1.0, 0.3, 1.0);
    const RegulationResult scaled = regulate(p, expSo3(theta0 * Vec3::UnitY()), Vec3::Zero(), t);
    DOUBLES_EQUAL(predicted(0.3), scaled.final_angle, 0.01 * theta0);
    p.axis_scale = Vec3::Ones();
    const RegulationResult plain = regulate(p, expSo3(theta0 * Vec3::UnitY()), Vec3::Zero(), t);
    DOUBLES_EQUAL(predicted(1.0), plain.final_angle, 0.01 * theta0);
    CHECK(predicted(0.3) - predicted(1.0) > 0.04 * theta0);  // the two are told apart
    // The roll axis is left alone: the same roll regulation with and without
    // the pitch scale is identical.
    const RegulationResult roll_plain =
        regulate(p, expSo3(0.01 * Vec3::UnitX()), Vec3::Zero(), 1.0);
    p.axis_scale = Vec3(1.0, 0.3, 1.0);
    const RegulationResult roll_scaled =
        regulate(p, expSo3(0.01 * Vec3::UnitX()), Vec3::Zero(), 1.0);
    DOUBLES_EQUAL(roll_plain.final_angle, roll_scaled.final_angle, 1e-12);
}

TEST(AttitudeLoop, AxisScaleMustBePositiveAndFinite) {
    for (const Vec3& bad : {Vec3(1.0, 0.0, 1.0), Vec3(-1.0, 1.0, 1.0), Vec3(1.0, 1.0, NAN)}) {
        AttitudeLoopParams p = tableTwo();
        p.axis_scale = bad;
        CHECK_FALSE(AttitudeLoop(p).paramsValid());
    }
    CHECK(AttitudeLoop(tableTwo()).paramsValid());
}

TEST(AttitudeLoop, NonFiniteInputHoldsLastOutputAndFaults) {
    AttitudeLoop loop(tableTwo(5.0));
    AttitudeLoopInput in;
    in.rotation = expSo3(Vec3(0.2, 0.0, 0.0));
    const AttitudeLoopOutput good = loop.step(in);
    CHECK(!good.fault);
    CHECK(good.torque.norm() > 0.1);  // 3.9 * 2 sin(0.2) = 1.55 N m
    in.angular_velocity.y() = std::nan("");
    const AttitudeLoopOutput bad = loop.step(in);
    CHECK(bad.fault);
    CHECK(bad.torque.allFinite());
    DOUBLES_EQUAL(0.0, (bad.torque - good.torque).norm(), 0.0);
    in.angular_velocity.y() = 0.0;
    in.applied_torque.x() = INFINITY;
    CHECK(loop.step(in).fault);
    in.applied_torque.x() = 0.0;
    CHECK(!loop.step(in).fault);

    AttitudeLoopParams broken = tableTwo();
    broken.inertia(0, 0) = -1.0;
    AttitudeLoop invalid(broken);
    CHECK(!invalid.paramsValid());
    const AttitudeLoopOutput out = invalid.step(in);
    CHECK(out.fault);
    DOUBLES_EQUAL(0.0, out.torque.norm(), 0.0);
}
