// Position loop of Section 3.1: ESO (eqs. 9-12) and controller (eq. 13).
#include <cmath>
#include <cstdio>
#include <random>

#include "control/position_loop.hpp"
#include "linear_algebra.hpp"

// CppUTest last: its leak detector redefines `new` for everything after it.
#include <CppUTest/TestHarness.h>

using namespace rigidlift::control;

namespace {

constexpr double kT = 0.01;  // 100 Hz
constexpr double kG = 9.81;
constexpr double kMass = 2.695;  // Table 1: 0.453 + 2 x 1.121 kg

// Table 2's gains; limits sized for the qdrone pair (2 x 26 N of thrust).
PositionLoopParams table2() {
    PositionLoopParams p;
    p.mass = kMass;
    p.gravity = kG;
    p.dt = kT;
    p.w0 = 1.5;
    p.kp = Vec3(6.9, 5.56, 35.0);
    p.ki = Vec3(0.492, 0.588, 2.8);
    p.kd = Vec3(10.8, 7.87, 23.3);
    p.integral_limit = 2.0;
    p.disturbance_limit = 5.0;
    p.max_force = 52.0;
    return p;
}

// The test plant of eq. 8, m r'' = -m g z_I + f + d1, sampled exactly with f
// and d1 held over the tick (a double integrator is integrated exactly by
// the constant-acceleration formulas).
struct Plant {
    Vec3 r = Vec3::Zero(), v = Vec3::Zero();
    void step(const Vec3& force, const Vec3& d1, double mass, double dt) {
        const Vec3 a = (force + d1) / mass - Vec3(0.0, 0.0, kG);
        r += dt * v + 0.5 * dt * dt * a;
        v += dt * a;
    }
};

// Characteristic polynomial s^3 + c2 s^2 + c1 s + c0 of a 3x3 matrix:
// c2 = -trace, c1 = sum of principal 2x2 minors, c0 = -det.
Vec3 charPoly(const Mat3& a) {
    const double minors = a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0) + a(0, 0) * a(2, 2) -
                          a(0, 2) * a(2, 0) + a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1);
    return Vec3(-a.determinant(), minors, -a.trace());
}

// The exactly sampled per-axis plant of the ESO's state [r, v, d1/m].
Mat3 sampledPlant(double t) {
    Mat3 f;
    f << 1.0, t, 0.5 * t * t, 0.0, 1.0, t, 0.0, 0.0, 1.0;
    return f;
}

}  // namespace

TEST_GROUP(PositionLoop){};

TEST(PositionLoop, Eq12ErrorMatrixHasTriplePoleAtMinusW0) {
    // (s + w0)^3 = s^3 + 3 w0 s^2 + 3 w0^2 s + w0^3. The coefficients come from
    // products of entries of size up to w0^3, so round-off is ~1e-16 w0^3 relative.
    for (double w0 : {1.5, 10.0, 60.0}) {
        const Mat3 a = esoErrorMatrix(w0);
        const Vec3 c = charPoly(a);
        const double tol = 1e-14 * w0 * w0 * w0;
        DOUBLES_EQUAL(3.0 * w0, c(2), tol);
        DOUBLES_EQUAL(3.0 * w0 * w0, c(1), tol);
        DOUBLES_EQUAL(w0 * w0 * w0, c(0), tol);
        // A single Jordan block: (A + w0 I)^3 = 0 but (A + w0 I)^2 != 0.
        const Mat3 n = a + w0 * Mat3::Identity();
        CHECK((n * n * n).cwiseAbs().maxCoeff() < 1e-12 * w0 * w0 * w0 * w0);
        CHECK((n * n).cwiseAbs().maxCoeff() > 0.5);
        // eq. 12's entries (eq. 10 rewritten).
        DOUBLES_EQUAL(-3.0 * w0, a(0, 0), 0.0);
        DOUBLES_EQUAL(-3.0 * w0 * w0, a(1, 0), 0.0);
        DOUBLES_EQUAL(-w0 * w0 * w0, a(2, 0), 0.0);
    }
}

TEST(PositionLoop, DiscreteErrorDynamicsHaveTriplePoleAtExpMinusW0T) {
    for (double w0 : {1.5, 10.0, 60.0}) {
        const ExtendedStateObserver eso(w0, kT);
        const double p = std::exp(-w0 * kT);
        // A posteriori error map (I - M C) F, F the exact sampled plant.
        Mat3 mc = Mat3::Zero();
        mc.col(0) = eso.gains();
        const Mat3 e = (Mat3::Identity() - mc) * sampledPlant(kT);
        // Target: the characteristic polynomial of exp(Abar T) (eq. 12 sampled
        // exactly), computed here by Eigen's general matrix exponential, and
        // (z - p)^3. Abar's entries span w0 to w0^3 (2160 T^-1 at w0 = 60),
        // which costs exp() accuracy, so it is balanced first by the similarity
        // D = diag(1, w0, w0^2) (same characteristic polynomial, entries O(w0)).
        // Entries of E and of exp(D^-1 Abar D T) are O(1): round-off in the
        // coefficients is a few 1e-16; allow 1e-12.
        const Mat3 dm = Vec3(1.0, w0, w0 * w0).asDiagonal();
        const Mat3 phi =
            rigidlift::test::matrixExponential(dm.inverse() * esoErrorMatrix(w0) * dm * kT);
        const Vec3 ce = charPoly(e), cphi = charPoly(phi);
        for (int i = 0; i < 3; ++i) DOUBLES_EQUAL(cphi(i), ce(i), 1e-12);
        DOUBLES_EQUAL(-3.0 * p, ce(2), 1e-12);
        DOUBLES_EQUAL(3.0 * p * p, ce(1), 1e-12);
        DOUBLES_EQUAL(-p * p * p, ce(0), 1e-12);
        // Eigenvalues directly: a defective triple eigenvalue moves by
        // (eps ||E||)^(1/3) ~ (1e-16 * 10)^(1/3) ~ 5e-6 under round-off.
        const Eigen::Vector3cd lambda = rigidlift::test::eigenvalues(e);
        for (int i = 0; i < 3; ++i) {
            DOUBLES_EQUAL(p, lambda(i).real(), 1e-4);
            DOUBLES_EQUAL(0.0, lambda(i).imag(), 1e-4);
        }
    }
}

TEST(PositionLoop, SimulatedErrorSequenceObeysTheTriplePoleRecurrence) {
    // Black box: drive the observer with exact samples of a moving plant. If
    // the error map has characteristic polynomial (z - p)^3, Cayley-Hamilton
    // gives e[k+3] - 3p e[k+2] + 3p^2 e[k+1] - p^3 e[k] = 0 for every error
    // component, whatever the plant does (the input is known to both). Errors
    // start O(1); the recurrence's coefficients sum to 8: round-off ~1e-14.
    for (double w0 : {1.5, 10.0, 60.0}) {
        const double p = std::exp(-w0 * kT);
        ExtendedStateObserver eso(w0, kT);
        Vec3 r(0.3, -0.2, 1.0), v(0.5, 0.1, -0.4);
        const Vec3 d(0.4, -0.7, 1.1);  // d1/m, m/s^2
        eso.reset(Vec3::Zero());
        Eigen::Matrix<double, 9, 1> hist[4];
        double worst = 0.0;
        for (int k = 0; k < 200; ++k) {
            eso.correct(r);
            Eigen::Matrix<double, 9, 1> err;
            err << r - eso.position(), v - eso.velocity(), d - eso.disturbance();
            hist[k % 4] = err;
            if (k >= 3) {
                const auto res = hist[k % 4] - 3 * p * hist[(k + 3) % 4] +
                                 3 * p * p * hist[(k + 2) % 4] - p * p * p * hist[(k + 1) % 4];
                worst = std::max(worst, res.cwiseAbs().maxCoeff());
            }
            const Vec3 a(std::sin(0.05 * k), std::cos(0.03 * k), 0.2);  // f_d/m - g z, known
            eso.predict(a);
            const Vec3 acc = a + d;
            r += kT * v + 0.5 * kT * kT * acc;
            v += kT * acc;
        }
        CHECK(worst < 1e-11);
    }
}

TEST(PositionLoop, ConstantDisturbanceEstimatedWithinOnePercentAtDerivedTime) {
    // Observer started at the true position and velocity, q3-hat = 0, true
    // d1/m = c. The error q~ = exp(Abar t) [0, 0, c] (eq. 11, d1 constant).
    // Abar = -w0 I + N with N nilpotent, so exp(Abar t) = e^(-w0 t)(I + N t + N^2 t^2/2),
    // whose (3,3) entry is e^(-tau)(1 + tau + tau^2/2), tau = w0 t: the residual
    // q~3 / c. It decreases monotonically (derivative -e^(-tau) tau^2 / 2) and
    // equals 0.01 at tau* = 8.406 (solved by bisection below). The sampled
    // observer has the same poles, and its residual differs from the continuous
    // one by O(w0 T): allow one tick of slack, and check it is not yet settled
    // at 0.9 tau* (residual there 0.019).
    auto residual = [](double tau) { return std::exp(-tau) * (1.0 + tau + 0.5 * tau * tau); };
    double lo = 5.0, hi = 12.0;
    for (int i = 0; i < 60; ++i) ((residual(0.5 * (lo + hi)) > 0.01) ? lo : hi) = 0.5 * (lo + hi);
    const double tau_star = 0.5 * (lo + hi);
    DOUBLES_EQUAL(8.406, tau_star, 1e-3);

    for (double w0 : {1.5, 10.0}) {
        ExtendedStateObserver eso(w0, kT);
        const Vec3 c(0.3, -0.5, 1.2);  // d1/m, m/s^2
        Vec3 r = Vec3::Zero(), v = Vec3::Zero();
        eso.reset(r);
        const int settle = static_cast<int>(std::ceil(tau_star / (w0 * kT))) + 1;
        const int early = static_cast<int>(0.9 * tau_star / (w0 * kT));
        for (int k = 0; k <= settle; ++k) {
            eso.correct(r);
            const Vec3 rel = ((c - eso.disturbance()).array() / c.array()).abs().matrix();
            if (k == early) CHECK(rel.minCoeff() > 0.01);
            if (k == settle) CHECK(rel.maxCoeff() < 0.01);
            eso.predict(Vec3::Zero());
            r += kT * v + 0.5 * kT * kT * c;
            v += kT * c;
        }
    }
}

TEST(PositionLoop, DisturbanceNoiseGrowsWithW0AsRemark5Says) {
    // White position noise of std sigma, sampled at 1/T, acts like continuous
    // white noise of two-sided PSD sigma^2 T (valid for w0 T << 1). The ESO's
    // transfer from position to q3-hat is w0^3 s^2 / (s + w0)^3 (q3 estimates
    // r'' - a), so var(q3-hat) = sigma^2 T / (2 pi) * integral |H(jw)|^2 dw
    // = sigma^2 T w0^5 / (2 pi) * integral x^4/(1+x^2)^3 dx = sigma^2 T w0^5 * 3/16.
    // std(q3-hat) = sigma sqrt(3 T w0^5 / 16): it grows as w0^2.5, so going
    // from w0 = 1.5 to 6 multiplies it by 4^2.5 = 32. The sampled observer
    // deviates from this by O(w0 T) (6 % at w0 = 6); the estimate over N samples
    // correlated over ~3/w0 s has relative error ~1/sqrt(2 N_eff) (< 2 % here).
    // Tolerances: 12 % on each, 15 % on the ratio.
    const double sigma = 1e-3;  // 1 mm of mocap noise
    auto measure = [&](double w0) {
        ExtendedStateObserver eso(w0, kT);
        eso.reset(Vec3::Zero());
        std::mt19937_64 rng(12345);
        std::normal_distribution<double> noise(0.0, sigma);
        const int warmup = 10000, n = 100000;
        double sum = 0.0, sum2 = 0.0;
        for (int k = 0; k < warmup + n; ++k) {
            eso.correct(Vec3(noise(rng), noise(rng), noise(rng)));
            if (k >= warmup) {
                for (int i = 0; i < 3; ++i) {
                    sum += eso.disturbance()(i);
                    sum2 += eso.disturbance()(i) * eso.disturbance()(i);
                }
            }
            eso.predict(Vec3::Zero());
        }
        const double count = 3.0 * n;
        return std::sqrt(sum2 / count - (sum / count) * (sum / count));
    };
    const double s_low = measure(1.5), s_high = measure(6.0);
    auto predicted = [&](double w0) {
        return sigma * std::sqrt(3.0 * kT * std::pow(w0, 5) / 16.0);
    };
    std::printf(
        "\n  q3-hat noise std: w0=1.5 %.4g (pred %.4g), w0=6 %.4g (pred %.4g), ratio %.2f\n", s_low,
        predicted(1.5), s_high, predicted(6.0), s_high / s_low);
    DOUBLES_EQUAL(1.0, s_low / predicted(1.5), 0.12);
    DOUBLES_EQUAL(1.0, s_high / predicted(6.0), 0.12);
    DOUBLES_EQUAL(32.0, s_high / s_low, 0.15 * 32.0);
}

namespace {

struct Run {
    double max_height = 0.0;       // peak z after the hold, m
    double max_integral = 0.0;     // peak |Ki int(e)| on any axis, N
    double max_disturbance = 0.0;  // peak |m q3-hat| on any axis, N
    bool frozen_seen = false, integral_limited_seen = false;
};

// A take-off: the team rests on the ground (z >= 0, a one-sided contact) with
// the reference `height` above it. For the first `hold` seconds it is held
// down, either by a latch (`latched`) or because the rotors cannot yet give
// more than `held_thrust` (spin-up, or a thrust cap); afterwards they give up
// to 52 N (2 x 26 N, the qdrone pair). `feedback` passes the mixer's
// saturation report (and the force actually applied) back to the loop.
struct TakeOff {
    double height = 0.3, hold = 5.0, held_thrust = 52.0;
    bool latched = false, feedback = true;
};

Run takeOff(const PositionLoopParams& p, const TakeOff& s) {
    PositionLoop loop(p);
    loop.reset(Vec3::Zero(), Mat3::Identity());
    Plant plant;
    Run run;
    PositionLoopInput in;
    in.reference.position = Vec3(0.0, 0.0, s.height);
    const int n_hold = static_cast<int>(std::lround(s.hold / kT));
    for (int k = 0; k < n_hold + 3000; ++k) {
        in.measured_position = plant.r;
        const PositionLoopOutput out = loop.step(in);
        run.max_integral = std::max(run.max_integral, out.integral_term.cwiseAbs().maxCoeff());
        run.max_disturbance = std::max(run.max_disturbance,
                                       (p.mass * out.disturbance_estimate).cwiseAbs().maxCoeff());
        run.frozen_seen |= out.integral_frozen;
        run.integral_limited_seen |= out.integral_limited;
        // The mixer: the thrust it can give, scaled down as a whole when short.
        const double limit = k < n_hold ? s.held_thrust : 52.0;
        Vec3 force = out.force;
        const bool short_of_thrust = force.norm() > limit;
        if (short_of_thrust) force *= limit / force.norm();
        in.output_saturated = s.feedback && short_of_thrust;
        in.applied_force = force;
        plant.step(force, Vec3::Zero(), p.mass, kT);
        const bool latched = s.latched && k < n_hold;
        if (latched || plant.r.z() < 0.0) {
            plant.r.z() = 0.0;
            plant.v.z() = latched ? 0.0 : std::max(plant.v.z(), 0.0);
        }
        if (k >= n_hold) run.max_height = std::max(run.max_height, plant.r.z());
    }
    return run;
}

// Table 2 with its limits removed and no feedback: the paper's loop.
PositionLoopParams noAntiWindup() {
    PositionLoopParams p = table2();
    p.integral_limit = 1e12;
    p.disturbance_limit = 1e12;
    p.max_force = 1e12;
    return p;
}

}  // namespace

TEST(PositionLoop, ZeroSteadyStateErrorUnderConstantDisturbance) {
    // Table 2's gains on the plant of eq. 8 with a constant d1. Eq. 14's
    // slowest poles (computed by hand from s^3 + Kd/m s^2 + (Kp+Ki)/m s + Ki/m):
    // x -0.0745, y -0.111, z -0.0778 1/s; the observer's are at -1.5. After
    // 450 s the slowest mode has decayed by e^(-0.0745 * 450) = 2.8e-15; with
    // transients of at most ~1 m the residual is ~1e-14 m. The integral makes
    // any steady state have e = 0, and the exact sampled ESO has no bias, so
    // q3-hat -> d1/m. Asserted to 1e-9 m and 1e-9 m/s^2 (margin for round-off
    // accumulated over 45000 ticks).
    const PositionLoopParams p = table2();
    PositionLoop loop(p);
    loop.reset(Vec3::Zero(), Mat3::Identity());
    Plant plant;
    const Vec3 d1(0.8, -0.6, 1.5);  // N
    PositionLoopInput in;
    in.reference.position = Vec3(0.3, -0.2, 0.5);
    PositionLoopOutput out;
    bool saturated = false;
    for (int k = 0; k < 45000; ++k) {
        in.measured_position = plant.r;
        out = loop.step(in);
        saturated |= out.saturated || out.integral_limited || out.disturbance_limited;
        plant.step(out.force, d1, p.mass, kT);
    }
    CHECK_FALSE(saturated);  // the linear analysis applies throughout
    for (int i = 0; i < 3; ++i) {
        DOUBLES_EQUAL(in.reference.position(i), plant.r(i), 1e-9);
        DOUBLES_EQUAL(0.0, plant.v(i), 1e-9);
        DOUBLES_EQUAL(d1(i) / p.mass, out.disturbance_estimate(i), 1e-9);
    }
    // Equilibrium of eq. 8: f_d = m g z_I - d1.
    DOUBLES_EQUAL(p.mass * kG - d1.z(), out.force.z(), 1e-8);
}

TEST(PositionLoop, TakeOffWithRotorsShortOfThrustDoesNotWindUp) {
    // For 5 s the rotors give at most 80 % of the weight (21.2 N of 26.4 N),
    // so the team sits on the ground with the reference 0.3 m above.
    TakeOff s;
    s.held_thrust = 0.8 * kMass * kG;
    const Run with = takeOff(table2(), s);
    TakeOff s_none = s;
    s_none.feedback = false;
    const Run without = takeOff(noAntiWindup(), s_none);
    TakeOff s_free = s;
    s_free.hold = 0.0;
    const Run free = takeOff(table2(), s_free);
    std::printf(
        "\n  short of thrust, peak z: free take-off %.4f, anti-windup %.4f, none %.4f m;"
        " |Ki int e| %.3f / %.3f N, |m q3| %.3f / %.3f N\n",
        free.max_height, with.max_height, without.max_height, with.max_integral,
        without.max_integral, with.max_disturbance, without.max_disturbance);
    CHECK(with.frozen_seen);
    CHECK(with.max_integral <= table2().integral_limit + 1e-12);
}

TEST(PositionLoop, LatchedTakeOffClampsTheIntegralAndDisturbance) {
    // A latch holds the team down for 5 s with the rotors free: nothing
    // saturates, so the integral term integrates Ki e = 2.8 * 0.3 = 0.84 N/s
    // and must stop at integral_limit = 2 N (reached after 2.4 s); the ESO
    // learns the latch force and must stop at disturbance_limit.
    TakeOff s;
    s.latched = true;
    const Run with = takeOff(table2(), s);
    TakeOff s_none = s;
    s_none.feedback = false;
    const Run without = takeOff(noAntiWindup(), s_none);
    std::printf(
        "\n  latched, peak z: anti-windup %.4f, none %.4f m;"
        " |Ki int e| %.3f / %.3f N, |m q3| %.3f / %.3f N\n",
        with.max_height, without.max_height, with.max_integral, without.max_integral,
        with.max_disturbance, without.max_disturbance);
    CHECK(with.integral_limited_seen);
    DOUBLES_EQUAL(table2().integral_limit, with.max_integral, 1e-12);
    CHECK(with.max_disturbance <= table2().disturbance_limit + 1e-12);
}

TEST(PositionLoop, ForceRateMatchesTheDerivativeOfTheForceAlongATrajectory) {
    // Noise-free tracking of a smooth reference (all derivatives given), w0 = 10
    // so the ESO's errors are small, a constant d1, long after the transients.
    // The analytic d f_d/dt and d2 f_d/dt2 are the derivatives of the
    // continuous law (eq. 13); they are compared with central differences of
    // the f_d sequence (a test oracle). Two effects separate them, both O(dt):
    // the difference's own error, dt^2/6 |f'''| (negligible), and the sampled
    // loop itself: the force is held over a tick, so the velocity inside e'
    // lags the held acceleration by dt/2, giving (Kd/m) dt/2 relative error on
    // the rate (4.3 % on z at 100 Hz) and, adding (Kp+Ki)/m dt/2 |f'|/|f''|, a
    // few % on the second derivative. So: at dt = 1 ms the analytic values must
    // agree within 1 % (rate) and 4 % (second derivative) of their amplitude,
    // and going from 1 ms to 10 ms must grow the discrepancy about tenfold
    // (asserted >= 7x): a wrong formula would leave a part that does not shrink
    // with dt. Run unsaturated, and with the horizontal limit always active.
    Vec3 err[2][2][2];  // [limit off/on][1 ms, 10 ms][rate, second derivative]
    for (int ci = 0; ci < 2; ++ci) {
        for (int di = 0; di < 2; ++di) {
            const double max_force = ci == 0 ? 52.0 : 26.2, dt = di == 0 ? 0.001 : 0.01;
            PositionLoopParams p = table2();
            p.w0 = 10.0;
            p.max_force = max_force;
            p.dt = dt;
            PositionLoop loop(p);
            loop.reset(Vec3::Zero(), Mat3::Identity());
            Plant plant;
            const Vec3 d1(0.5, -0.3, 0.8);
            const double w = 1.5;
            const Vec3 amp(1.5, 1.0, 0.05);
            PositionLoopInput in;
            constexpr int kMax = 30000;
            static Vec3 force[kMax], rate[kMax], accel[kMax];
            const int n = static_cast<int>(std::lround(30.0 / dt)), half = n / 2;
            int saturated_ticks = 0;
            for (int k = 0; k < n; ++k) {
                const double t = k * dt;
                const Vec3 sn(std::sin(w * t), std::cos(w * t), std::sin(w * t + 1.0));
                const Vec3 cs(std::cos(w * t), -std::sin(w * t), std::cos(w * t + 1.0));
                in.reference.position = amp.cwiseProduct(sn) + Vec3(0, 0, 1);
                in.reference.velocity = w * amp.cwiseProduct(cs);
                in.reference.acceleration = -w * w * amp.cwiseProduct(sn);
                in.reference.jerk = -w * w * w * amp.cwiseProduct(cs);
                in.reference.snap = w * w * w * w * amp.cwiseProduct(sn);
                in.measured_position = plant.r;
                const PositionLoopOutput out = loop.step(in);
                if (k >= half) saturated_ticks += out.saturated ? 1 : 0;
                force[k] = out.force;
                rate[k] = out.force_rate;
                accel[k] = out.force_acceleration;
                plant.step(out.force, d1, p.mass, dt);
            }
            CHECK_EQUAL(ci == 1 ? n - half : 0, saturated_ticks);
            Vec3 rate_amp = Vec3::Zero(), accel_amp = Vec3::Zero(), rate_err = Vec3::Zero(),
                 accel_err = Vec3::Zero();
            for (int k = half; k < n - 1; ++k) {
                const Vec3 fd_rate = (force[k + 1] - force[k - 1]) / (2 * dt);
                const Vec3 fd_accel = (force[k + 1] - 2 * force[k] + force[k - 1]) / (dt * dt);
                rate_amp = rate_amp.cwiseMax(rate[k].cwiseAbs());
                accel_amp = accel_amp.cwiseMax(accel[k].cwiseAbs());
                rate_err = rate_err.cwiseMax((rate[k] - fd_rate).cwiseAbs());
                accel_err = accel_err.cwiseMax((accel[k] - fd_accel).cwiseAbs());
            }
            err[ci][di][0] = rate_err.cwiseQuotient(rate_amp);
            err[ci][di][1] = accel_err.cwiseQuotient(accel_amp);
        }
    }
    for (int ci = 0; ci < 2; ++ci) {
        std::printf(
            "\n  f_d rate, 2nd derivative rel. error (limit %s): 1 ms %.4f %.4f, 10 ms %.4f %.4f",
            ci ? "on" : "off", err[ci][0][0].maxCoeff(), err[ci][0][1].maxCoeff(),
            err[ci][1][0].maxCoeff(), err[ci][1][1].maxCoeff());
        for (int i = 0; i < 3; ++i) {
            CHECK(err[ci][0][0](i) <= 0.01);
            CHECK(err[ci][0][1](i) <= 0.04);
            CHECK(err[ci][1][0](i) >= 7.0 * err[ci][0][0](i));
            CHECK(err[ci][1][1](i) >= 7.0 * err[ci][0][1](i));
        }
    }
}

TEST(PositionLoop, NonFiniteInputHoldsTheLastOutputAndFlagsAFault) {
    PositionLoop loop(table2());
    loop.reset(Vec3::Zero(), Mat3::Identity());
    PositionLoopInput in;
    in.reference.position = Vec3(0.1, 0.0, 0.2);
    const PositionLoopOutput good = loop.step(in);
    CHECK_FALSE(good.fault);
    for (double bad : {NAN, INFINITY}) {
        PositionLoopInput b = in;
        b.measured_position.y() = bad;
        PositionLoopOutput out = loop.step(b);
        CHECK(out.fault);
        CHECK(out.force == good.force);
        CHECK(out.force_rate == good.force_rate);
        b = in;
        b.reference.jerk.x() = bad;
        out = loop.step(b);
        CHECK(out.fault);
        CHECK(out.force == good.force);
        b = in;
        b.output_saturated = true;
        b.applied_force.z() = bad;
        CHECK(loop.step(b).fault);
    }
    // Recovers on the next valid sample, having predicted over the missed ticks.
    const PositionLoopOutput next = loop.step(in);
    CHECK_FALSE(next.fault);
    CHECK(next.force.allFinite());
}

namespace {

// An x step through an actuator that lags f_d: the horizontal force reaches
// the body through a first-order lag of time constant 1/6.6 s (the slow pitch
// pole of Table 2's attitude loop on the pair, J_yy = 0.0177 kg m^2:
// J s^2 + k_Omega s + 2 k_R has its slow root at -6.6 1/s), discretised per
// tick and held over it, so the plant of eq. 8 stays exactly sampled. No
// disturbance acts (d1 = 0). Returns the largest |q3-hat_x| seen and the
// largest |q2-hat_x - v_x|.
struct LagRun {
    double max_disturbance = 0.0;
    double max_velocity_error = 0.0;
};

LagRun lagStep(bool applied_mode) {
    PositionLoopParams p = table2();
    p.predict_with_applied_force = applied_mode;
    PositionLoop loop(p);
    loop.reset(Vec3::Zero(), Mat3::Identity());
    Plant plant;
    const double alpha = 1.0 - std::exp(-6.6 * kT);
    Vec3 actuated(0.0, 0.0, kMass * kG);  // the force the body got over the last tick
    LagRun run;
    for (int k = 0; k < 1000; ++k) {
        PositionLoopInput in;
        in.measured_position = plant.r;
        in.reference.position = Vec3(0.2, 0.0, 0.0);
        in.applied_force = actuated;
        in.applied_force_valid = true;
        const PositionLoopOutput out = loop.step(in);
        run.max_disturbance = std::max(run.max_disturbance, std::abs(out.disturbance_estimate.x()));
        run.max_velocity_error =
            std::max(run.max_velocity_error, std::abs(out.velocity_estimate.x() - plant.v.x()));
        actuated += alpha * (out.force - actuated);
        plant.step(actuated, Vec3::Zero(), kMass, kT);
    }
    return run;
}

}  // namespace

TEST(PositionLoop, AppliedForceModelKeepsTheEsoExactUnderAnActuatorLag) {
    // Predicting with the force that acted (control.eso_applied_force), the
    // ESO's model is the plant itself: its error starts at zero (reset at the
    // true state, d1 = 0) and obeys the autonomous error map (I - M C) F, so
    // it stays zero; only rounding remains (1e-9 of m/s^2 and m/s).
    const LagRun applied = lagStep(true);
    CHECK(applied.max_disturbance < 1e-9);
    CHECK(applied.max_velocity_error < 1e-9);
    // With eq. 9's u = f_d the ESO believes the force was applied at once.
    // The step asks f_dx = (Kp + Ki) 0.2 = 1.478 N; the lag delivers
    // alpha = 1 - exp(-6.6 T) = 6.4 % of it over the first tick, so the
    // predicted velocity runs ahead of the true one by T (1 - alpha) f_dx / m
    // = 5.1 mm/s; the correction that follows removes only M2 times the
    // position innovation T^2/2 of that deficit (M2 = 0.066: 0.03 %). Allow
    // 10 %.
    const LagRun demand = lagStep(false);
    std::printf("\n  actuator lag, max |q2-hat x - v x|: applied %.3g, f_d %.5f m/s\n",
                applied.max_velocity_error, demand.max_velocity_error);
    const double alpha = 1.0 - std::exp(-6.6 * kT);
    const double f_dx = (6.9 + 0.492) * 0.2;
    CHECK(demand.max_velocity_error > 0.9 * kT * (1.0 - alpha) * f_dx / kMass);
}

TEST(PositionLoop, AppliedForceIgnoredInThePapersModeUnlessSaturated) {
    // predict_with_applied_force = false is eq. 9: an applied force marked
    // valid must change nothing while the output is not saturated.
    PositionLoop a(table2()), b(table2());
    a.reset(Vec3::Zero(), Mat3::Identity());
    b.reset(Vec3::Zero(), Mat3::Identity());
    for (int k = 0; k < 200; ++k) {
        PositionLoopInput in;
        in.measured_position = Vec3(0.01 * std::sin(0.1 * k), 0.0, 0.002 * k);
        in.reference.position = Vec3(0.1, -0.1, 0.5);
        PositionLoopInput with = in;
        with.applied_force = Vec3(3.0, -2.0, 20.0);
        with.applied_force_valid = true;
        const PositionLoopOutput oa = a.step(in), ob = b.step(with);
        CHECK(oa.force == ob.force);
        CHECK(oa.disturbance_estimate == ob.disturbance_estimate);
    }
}

// Level take-off (ground_tilt_limit, not in the paper): the first f_d after
// reset() points along the ground attitude's z axis, so eq. 15's R_d is the
// attitude the team already sits at. An exact statement: with zero error and
// zero integral eq. 13 is f_d = m (g z_I - q3-hat), and q3-hat is the start.
namespace {
double angleBetween(const Vec3& a, const Vec3& b) {
    return std::atan2(a.cross(b).norm(), a.dot(b));
}
PositionLoopOutput firstStepAfterReset(const PositionLoopParams& p, const Mat3& ground) {
    PositionLoop loop(p);
    const Vec3 r(0.3, -0.2, 0.0);
    loop.reset(r, ground);
    PositionLoopInput in;
    in.measured_position = r;
    in.reference.position = r;
    return loop.step(in);
}
}  // namespace

TEST(PositionLoop, TakeOffStartsTheForceAlongTheGroundAttitudeWithinTheLimit) {
    PositionLoopParams p = table2();
    p.ground_tilt_limit = 0.05;
    // A leader IMU 12 mrad off in roll and -8 in pitch, the team yawed 0.7 rad:
    // the tilt (14 mrad) is inside the limit.
    const Mat3 ground = rotationFromRollPitchYaw(0.012, -0.008, 0.7);
    const PositionLoopOutput out = firstStepAfterReset(p, ground);
    CHECK(angleBetween(out.force, ground.col(2)) < 1e-12);
    DOUBLES_EQUAL(kMass * kG, out.force.z(), 1e-9);  // the weight, held vertically
    // The start is the ESO's disturbance estimate, horizontal only.
    DOUBLES_EQUAL(0.0, out.disturbance_estimate.z(), 0.0);
    DOUBLES_EQUAL(-kG * ground(0, 2) / ground(2, 2), out.disturbance_estimate.x(), 1e-12);
}

TEST(PositionLoop, TakeOffTiltBeyondTheLimitIsCutToTheLimitAlongItsHeading) {
    PositionLoopParams p = table2();
    p.ground_tilt_limit = 0.05;
    const Mat3 ground = rotationFromRollPitchYaw(0.06, 0.05, 0.0);  // a slope, ~78 mrad
    const PositionLoopOutput out = firstStepAfterReset(p, ground);
    DOUBLES_EQUAL(0.05, angleBetween(out.force, Vec3::UnitZ()), 1e-12);
    // Same heading: the horizontal parts are parallel.
    const Vec3 h_force(out.force.x(), out.force.y(), 0.0), h_axis(ground(0, 2), ground(1, 2), 0.0);
    CHECK(angleBetween(h_force, h_axis) < 1e-12);
}

TEST(PositionLoop, TakeOffStartIsScaledAlongItsHeadingToFitTheDisturbanceLimit) {
    PositionLoopParams p = table2();
    p.ground_tilt_limit = 0.05;
    p.disturbance_limit = 0.5;  // N, below m g tan(0.04) = 1.06 N
    const Mat3 ground = rotationFromRollPitchYaw(0.04, 0.0, 0.7);
    const PositionLoopOutput out = firstStepAfterReset(p, ground);
    DOUBLES_EQUAL(0.5, kMass * out.disturbance_estimate.cwiseAbs().maxCoeff(), 1e-9);
    // The step's per-axis clamp has nothing left to cut: the heading is R e3's.
    const Vec3 h_force(out.force.x(), out.force.y(), 0.0), h_axis(ground(0, 2), ground(1, 2), 0.0);
    CHECK(angleBetween(h_force, h_axis) < 1e-9);
    // A nearly horizontal axis (r33 tiny) gives the limit, not a NaN.
    Mat3 sideways = Mat3::Zero();
    sideways.col(2) = Vec3(1.0, 0.0, 1e-310);
    DOUBLES_EQUAL(-kG * std::tan(0.05), groundTiltDisturbance(sideways, kG, 0.05).x(), 1e-12);
}

TEST(PositionLoop, TakeOffWithTheLimitAtZeroStartsLevelAsThePaper) {
    const PositionLoopParams p = table2();  // ground_tilt_limit = 0
    const PositionLoopOutput out =
        firstStepAfterReset(p, rotationFromRollPitchYaw(0.012, -0.008, 0.7));
    CHECK(out.disturbance_estimate == Vec3::Zero());
    CHECK((out.force - Vec3(0, 0, kMass * kG)).norm() < 1e-12);
    // Upside down or non-finite: no direction to start along.
    CHECK(groundTiltDisturbance(rotationFromRollPitchYaw(3.0, 0, 0), kG, 0.05) == Vec3::Zero());
    Mat3 bad = Mat3::Identity();
    bad(0, 2) = NAN;
    CHECK(groundTiltDisturbance(bad, kG, 0.05) == Vec3::Zero());
}

TEST(PositionLoop, GroundTiltLimitOutsideItsRangeIsInvalid) {
    PositionLoopParams p = table2();
    CHECK(positionLoopParamsValid(p));
    p.ground_tilt_limit = kMaxGroundTilt;
    CHECK(positionLoopParamsValid(p));
    for (double bad : {-1e-3, kMaxGroundTilt * 1.01, double(NAN)}) {
        p.ground_tilt_limit = bad;
        CHECK_FALSE(positionLoopParamsValid(p));
    }
}
