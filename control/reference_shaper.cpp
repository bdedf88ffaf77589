#include "control/reference_shaper.hpp"

namespace rigidlift::control {

namespace {

// Substeps per position-loop period: w dt = 0.04 at w = 4, dt = 10 ms; ten
// substeps of the jerk held keep the discrete poles within 0.1 % of -w.
constexpr int kSubsteps = 10;

}  // namespace

void ReferenceShaper::reset(const ReferenceSample& reference) noexcept {
    state_ = reference;
    started_ = true;
}

ReferenceSample ReferenceShaper::step(const ReferenceSample& in) noexcept {
    if (!enabled()) return in;
    const bool finite = in.position.allFinite() && in.velocity.allFinite() &&
                        in.acceleration.allFinite() && in.jerk.allFinite();
    if (!finite) return state_;  // hold: the position loop has its own fault handling
    if (!started_) reset(in);
    const double w = params_.bandwidth;
    const double h = params_.dt / kSubsteps;
    ReferenceSample& s = state_;
    for (int k = 0; k < kSubsteps; ++k) {
        // The input's own motion over the substep, from its derivatives.
        const double t = h * k;
        const Vec3 p = in.position + in.velocity * t + in.acceleration * (t * t / 2);
        const Vec3 v = in.velocity + in.acceleration * t;
        s.jerk = in.jerk + 3 * w * (in.acceleration - s.acceleration) +
                 3 * w * w * (v - s.velocity) + w * w * w * (p - s.position);
        // Exact over the substep for the jerk held (a cubic passes unchanged).
        s.position += s.velocity * h + s.acceleration * (h * h / 2) + s.jerk * (h * h * h / 6);
        s.velocity += s.acceleration * h + s.jerk * (h * h / 2);
        s.acceleration += s.jerk * h;
    }
    s.yaw = in.yaw;
    s.yaw_rate = in.yaw_rate;
    return s;
}

}  // namespace rigidlift::control
