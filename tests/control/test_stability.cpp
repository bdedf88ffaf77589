// The stability report behind rigidlift-inspect (Theorems 4 and 8).
#include <cmath>

#include "control/stability.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::control;

TEST_GROUP(Stability){};

TEST(Stability, PositionPolesSolveTheCharacteristicPolynomialOfEq14) {
    // det(sI - A) = s^3 + (Kd/m) s^2 + ((Kp+Ki)/m) s + Ki/m for each axis.
    const Vec3 kp(6.9, 5.56, 35), ki(0.492, 0.588, 2.8), kd(10.8, 7.87, 23.3);
    const double m = 2.695;
    const auto poles = positionPoles(kp, ki, kd, m);
    for (int axis = 0; axis < 3; ++axis) {
        for (const auto& s : poles[axis]) {
            const std::complex<double> p =
                s * s * s + (kd(axis) / m) * s * s + ((kp(axis) + ki(axis)) / m) * s + ki(axis) / m;
            DOUBLES_EQUAL(0.0, std::abs(p), 1e-10);
            CHECK(s.real() < 0.0);
        }
        // Vieta: the product of the roots is -Ki/m.
        const std::complex<double> product = poles[axis][0] * poles[axis][1] * poles[axis][2];
        DOUBLES_EQUAL(-ki(axis) / m, product.real(), 1e-12);
    }
    // The remark: Table 2's x loop has a slow pole near -0.075 1/s.
    // For a slow real root s ~ -Ki/(Kp+Ki) = -0.0666 to first order; the exact
    // roots (numpy.roots of the cubic) are x: -3.1569, -0.7760, -0.074521;
    // y: -1.4610, -1.3485, -0.11075; z: -6.5183, -2.0496, -0.077769.
    DOUBLES_EQUAL(-0.074521, poles[0][2].real(), 1e-6);
    DOUBLES_EQUAL(-3.156892, poles[0][0].real(), 1e-6);
    DOUBLES_EQUAL(-0.110745, poles[1][2].real(), 1e-6);
    DOUBLES_EQUAL(-6.518313, poles[2][0].real(), 1e-6);
    DOUBLES_EQUAL(1.0 / 0.074521, slowestTimeConstant(poles), 1e-3);
}

TEST(Stability, UnstableGainsAreVisible) {
    // Routh-Hurwitz for s^3 + a2 s^2 + a1 s + a0 requires a2 a1 > a0: with
    // Kd tiny and Ki large that fails and a pole crosses into Re > 0.
    const auto poles = positionPoles(Vec3(1, 1, 1), Vec3(50, 50, 50), Vec3(0.1, 0.1, 0.1), 1.0);
    CHECK(poles[0][2].real() > 0.0);
}

TEST(Stability, AttitudeLinearPolesOfTableTwo) {
    // Principal moment 0.0177 kg m^2 (the pair's y axis, about its length):
    // 0.0177 s^2 + 1.3 s + 7.8 = 0 -> s = -6.60 and -66.9 1/s (over-damped).
    // Principal moment 0.79: 0.79 s^2 + 1.3 s + 7.8 -> -0.823 +- 3.03 i (tau 1.22 s).
    Mat3 j = Vec3(0.7897, 0.0177, 0.7792).asDiagonal();
    const auto poles = attitudeLinearPoles(3.9, 1.3, j);
    DOUBLES_EQUAL(-66.9, poles[0][0].real(), 0.1);
    DOUBLES_EQUAL(-6.60, poles[0][1].real(), 0.02);
    DOUBLES_EQUAL(-1.3 / (2 * 0.7897), poles[2][0].real(), 1e-9);
    DOUBLES_EQUAL(std::sqrt(7.8 / 0.7897 - std::pow(1.3 / (2 * 0.7897), 2)),
                  std::abs(poles[2][0].imag()), 1e-9);
    DOUBLES_EQUAL(2 * 0.7897 / 1.3, slowestTimeConstant(poles), 1e-9);
}

TEST(Stability, AttitudePolesWithAnAxisScaleAreThoseOfTheScaledQuadratic) {
    // Diagonal J: each axis obeys J_k s^2 + s_k (k_Omega s + 2 k_R) = 0, so
    // the poles are the roots of that quadratic. The tuned board's pitch
    // (J 0.0177, k_R 10, k_Omega 3, s 0.3): 0.0177 s^2 + 0.9 s + 6 = 0,
    // s = -7.89 and -43.0 1/s; unscaled it would be -6.95 and -162.3.
    const Mat3 j = Vec3(0.7897, 0.0177, 0.7792).asDiagonal();
    const auto poles = attitudeLinearPoles(10.0, 3.0, j, Vec3(1.0, 0.3, 1.0));
    // J' = S^-1/2 J S^-1/2 = diag(0.7897, 0.059, 0.7792): its smallest moment is pitch's.
    const double a = 0.0177, b = 0.9, c = 6.0, d = std::sqrt(b * b - 4 * a * c);
    DOUBLES_EQUAL((-b - d) / (2 * a), poles[0][0].real(), 1e-9);
    DOUBLES_EQUAL((-b + d) / (2 * a), poles[0][1].real(), 1e-9);
    DOUBLES_EQUAL(-43.0, poles[0][0].real(), 0.1);
    DOUBLES_EQUAL(-7.89, poles[0][1].real(), 0.01);
    // The other axes are unscaled: 0.7792 s^2 + 3 s + 20 = 0.
    DOUBLES_EQUAL(-3.0 / (2 * 0.7792), poles[1][0].real(), 1e-9);
    DOUBLES_EQUAL(std::sqrt(20.0 / 0.7792 - std::pow(3.0 / (2 * 0.7792), 2)),
                  std::abs(poles[1][0].imag()), 1e-9);
    // A uniform scale of 1 is the scalar form exactly.
    const auto plain = attitudeLinearPoles(3.9, 1.3, j);
    const auto ones = attitudeLinearPoles(3.9, 1.3, j, Vec3::Ones());
    for (int k = 0; k < 3; ++k)
        for (int r = 0; r < 2; ++r) DOUBLES_EQUAL(0.0, std::abs(plain[k][r] - ones[k][r]), 1e-12);
}

TEST(Stability, SampledAttitudePolesTendToExpOfTheContinuousOnesAndCatchARateBeyondTheLoop) {
    // At 1 kHz with Table 2 on the pair's moments the fastest pole is -66.9
    // 1/s: p dt = 0.067, where the zero-order hold's sampled pole differs from
    // e^{p dt} by O((p dt)^2 / 2) = 2e-3 of it. Assert 5e-3.
    const Mat3 j = Vec3(0.7897, 0.0177, 0.7792).asDiagonal();
    const double dt = 0.001;
    const auto continuous = attitudeLinearPoles(3.9, 1.3, j);
    const auto sampled = sampledAttitudePoles(3.9, 1.3, j, Vec3::Ones(), dt);
    for (int k = 0; k < 3; ++k) {
        for (int r = 0; r < 2; ++r) {
            const std::complex<double> want = std::exp(continuous[k][r] * dt);
            // Both lists are ordered per axis the same way (the smaller root first
            // for real pairs); a complex pair may come in either order.
            const double err =
                std::min(std::abs(sampled[k][r] - want), std::abs(sampled[k][1 - r] - want));
            CHECK(err < 5e-3 * std::abs(want));
        }
    }
    // A rate loop beyond the sampling: a pure rate feedback's sampled pole is
    // 1 - dt k_Omega s / lambda, which leaves the unit circle at dt k_Omega s /
    // lambda = 2. The tuned gains (k_Omega 3) on pitch (0.0177) with s = 20 give
    // 3.4: unstable; s = 1 (0.17) and 0.3 stay inside.
    const auto max_abs = [](const auto& poles) {
        double m = 0.0;
        for (const auto& axis : poles)
            for (const auto& z : axis) m = std::max(m, std::abs(z));
        return m;
    };
    CHECK(max_abs(sampledAttitudePoles(10.0, 3.0, j, Vec3(1.0, 20.0, 1.0), dt)) > 1.0);
    CHECK(max_abs(sampledAttitudePoles(10.0, 3.0, j, Vec3::Ones(), dt)) < 1.0);
    CHECK(max_abs(sampledAttitudePoles(10.0, 3.0, j, Vec3(1.0, 0.3, 1.0), dt)) < 1.0);
}

TEST(Stability, SampledPolesTendToExpOfTheContinuousOnesAndCatchGainsBeyondTheRate) {
    // Table 2 on the paper's pair (m = 2.695 kg): the sampled loop's poles
    // tend to exp(s T) of eq. 14's as T -> 0 (the hold adds a half-period
    // delay). At 10 ms, where the fastest |s| T is 0.065, each lies within
    // 1 % of the unit circle's radius of exp(s T); at 1 ms within 0.1 %; all
    // inside the unit circle.
    const Vec3 kp(6.9, 5.56, 35.0), ki(0.492, 0.588, 2.8), kd(10.8, 7.87, 23.3);
    const double m = 2.695;
    const auto s = positionPoles(kp, ki, kd, m);
    for (const double t : {0.01, 0.001}) {
        const auto z = sampledPositionPoles(kp, ki, kd, m, t);
        for (int axis = 0; axis < 3; ++axis) {
            for (const auto& p : s[axis]) {
                const std::complex<double> expected = std::exp(p * t);
                double nearest = 1e9;
                for (const auto& q : z[axis]) nearest = std::min(nearest, std::abs(q - expected));
                CHECK_TEXT(nearest < t, std::to_string(nearest).c_str());
            }
            for (const auto& q : z[axis]) CHECK(std::abs(q) < 1.0);
        }
    }
    const double t = 0.01;
    // No gain: the bare triple integrator, all three poles at z = 1.
    const auto bare = sampledPositionPoles(Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), m, t);
    for (const auto& q : bare[0]) DOUBLES_EQUAL(1.0, std::abs(q), 1e-5);
    // Kd T / m = 371: stable in continuous time, not at 100 Hz. The large
    // real pole is the trace of F - G K less the two near 1: 3 - Kd T / m -
    // (Kp + Ki) T^2 / (2 m) - Ki T^3 / (6 m) - (about 2) = 1 - 371.06 - 1.86.
    const Vec3 big(1e5, 1e5, 1e5), small(0.5, 0.5, 0.5);
    // Hurwitz in continuous time (Routh: Kd (Kp + Ki) > m Ki, all positive);
    // an eigen solver on this stiff companion matrix can round the slow
    // pole (about -5e-6) either way, so the condition itself is checked.
    CHECK(big.x() * (big.x() + small.x()) > m * small.x());
    const auto hi = sampledPositionPoles(big, small, big, m, t);
    DOUBLES_EQUAL(1.0 - 1e5 * t / m - (1e5 + 0.5) * t * t / (2 * m), std::real(hi[0][2]), 0.05);
}
