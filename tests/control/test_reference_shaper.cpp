// Reference shaper (issue 10): a smooth reference passes unchanged, a velocity
// step becomes a critically damped transient at the configured bandwidth.
#include <cmath>

#include "control/reference_shaper.hpp"

// CppUTest last: its leak detector redefines `new` for everything after it.
#include <CppUTest/TestHarness.h>

using namespace rigidlift::control;

TEST_GROUP(ReferenceShaper){};

TEST(ReferenceShaper, OffPassesTheReferenceThrough) {
    ReferenceShaper s(ReferenceShaperParams{0.0, 0.01});
    ReferenceSample r;
    r.position = Vec3(1, 2, 3);
    r.velocity = Vec3(0.1, 0, 0);
    const ReferenceSample out = s.step(r);
    CHECK(out.position == r.position);
    CHECK(out.velocity == r.velocity);
}

TEST(ReferenceShaper, ConstantAccelerationPassesUnchanged) {
    // p = a t^2 / 2 with consistent derivatives: the error dynamics start at
    // zero and stay there: each substep integrates the jerk held exactly.
    ReferenceShaper s(ReferenceShaperParams{4.0, 0.01});
    const double a = 0.5;
    double worst = 0.0;
    for (int k = 0; k <= 200; ++k) {
        const double t = 0.01 * k;
        ReferenceSample r;
        r.position = Vec3(a * t * t / 2, 0, 0.6);
        r.velocity = Vec3(a * t, 0, 0);
        r.acceleration = Vec3(a, 0, 0);
        if (k == 0) s.reset(r);
        const ReferenceSample out = s.step(r);
        // The step advances the state one period: compare with the input at t + dt.
        const double next = a * (t + 0.01) * (t + 0.01) / 2;
        worst = std::max(worst, std::abs(out.position.x() - next));
    }
    CHECK(worst < 1e-9);  // round-off over a 1 m move
}

TEST(ReferenceShaper, VelocityStepDecaysAtTheBandwidth) {
    // A ramp of 0.18 m/s from rest (paper-y-linear). The shaped error e = p_s - p
    // obeys the triple pole with e(0) = 0, e'(0) = -v, e''(0) = 0, so
    //   e(t) = -v (t + w t^2) e^{-wt},  a_s = e'' = v w x (3 - x) e^{-x}, x = w t,
    // whose peak is at x = (5 - sqrt 13) / 2: 0.7995 v w, reached smoothly.
    const double w = 3.0, v = 0.18, dt = 0.01;
    ReferenceShaper s(ReferenceShaperParams{w, dt});
    ReferenceSample rest;
    rest.position = Vec3(0, 0, 0.6);
    s.reset(rest);
    double peak_accel = 0.0, error_at_3s = 0.0;
    for (int k = 0; k < 300; ++k) {
        const double t = dt * k;
        ReferenceSample r;
        r.position = Vec3(0, v * t, 0.6);
        r.velocity = Vec3(0, v, 0);
        const ReferenceSample out = s.step(r);
        peak_accel = std::max(peak_accel, std::abs(out.acceleration.y()));
        error_at_3s = std::abs(out.position.y() - v * (t + dt));
    }
    DOUBLES_EQUAL(0.7995 * v * w, peak_accel, 0.01 * v * w);
    // |e(3 s)| = 0.18 (3 + 27) e^{-9} = 0.67 mm.
    CHECK(error_at_3s < 1e-3);
}
