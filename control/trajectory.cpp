#include "control/trajectory.hpp"

#include <cmath>

namespace rigidlift::control {

Trajectory::Trajectory(const Vec3& start_position, double start_yaw) noexcept {
    start_.t = 0.0;
    start_.position = start_position;
    start_.yaw = start_yaw;
}

bool Trajectory::add(const Setpoint& setpoint) noexcept {
    const double previous_t = count_ == 0 ? start_.t : setpoints_[count_ - 1].t;
    if (count_ >= kMaxSetpoints || !(setpoint.t > previous_t)) return false;
    setpoints_[count_++] = setpoint;
    return true;
}

namespace {

// The velocity a segment (from -> to) has at its start and at its end: a
// linear ramp's constant rate, zero for a minimum-jerk move (rest to rest) and
// for a step (it jumps, it does not move).
Vec3 segmentVelocity(const Setpoint& from, const Setpoint& to) noexcept {
    if (to.shape != SetpointShape::kLinear) return Vec3::Zero();
    return (to.position - from.position) / (to.t - from.t);
}

double segmentYawRate(const Setpoint& from, const Setpoint& to) noexcept {
    if (to.shape != SetpointShape::kLinear) return 0.0;
    return (to.yaw - from.yaw) / (to.t - from.t);
}

// The corner blend of a unit velocity step at s = 0 with half-width T: the
// raw reference max(s, 0) convolved with the kernel k(s) = 30 u^2 (1 - u)^2 / (2T),
// u = (s + T) / (2T) on [-T, T] (the minimum-jerk profile's rate), minus the
// raw one. Its value, rate, acceleration (k itself) and jerk (k'); all four
// are zero outside [-T, T], and value and rate are continuous at the ends.
struct BlendJet {
    double value = 0.0, rate = 0.0, acceleration = 0.0, jerk = 0.0;
};

BlendJet unitCornerBlend(double s, double half_width) noexcept {
    BlendJet b;
    if (!(std::abs(s) < half_width)) return b;
    const double w = 2.0 * half_width;
    const double u = (s + half_width) / w;
    const double u2 = u * u, u3 = u2 * u, u4 = u3 * u;
    const double ramp = s > 0.0 ? s : 0.0;
    const double step = s >= 0.0 ? 1.0 : 0.0;  // sampleRaw(t_k) is already the next segment
    b.value = w * (2.5 * u4 - 3.0 * u4 * u + u4 * u2) - ramp;
    b.rate = 10.0 * u3 - 15.0 * u4 + 6.0 * u4 * u - step;
    b.acceleration = (30.0 * u2 - 60.0 * u3 + 30.0 * u4) / w;
    b.jerk = (60.0 * u - 180.0 * u2 + 120.0 * u3) / (w * w);
    return b;
}

}  // namespace

ReferenceSample Trajectory::sample(double t) const noexcept {
    ReferenceSample out = sampleRaw(t);
    if (!(corner_blend_ > 0.0)) return out;
    // Each velocity jump dv at a setpoint's time t_k adds dv times the unit
    // corner's blend (convolution is linear, so the corners superpose).
    for (int k = 0; k < count_; ++k) {
        const double s = t - setpoints_[k].t;
        const BlendJet b = unitCornerBlend(s, corner_blend_);
        if (b.value == 0.0 && b.rate == 0.0 && b.acceleration == 0.0) continue;
        const Setpoint& before_from = k == 0 ? start_ : setpoints_[k - 1];
        const Setpoint& at = setpoints_[k];
        Vec3 dv = -segmentVelocity(before_from, at);
        double dyaw_rate = -segmentYawRate(before_from, at);
        if (k + 1 < count_) {
            dv += segmentVelocity(at, setpoints_[k + 1]);
            dyaw_rate += segmentYawRate(at, setpoints_[k + 1]);
        }
        out.position += b.value * dv;
        out.velocity += b.rate * dv;
        out.acceleration += b.acceleration * dv;
        out.jerk += b.jerk * dv;
        out.yaw += b.value * dyaw_rate;
        out.yaw_rate += b.rate * dyaw_rate;
    }
    return out;
}

ReferenceSample Trajectory::sampleRaw(double t) const noexcept {
    const Setpoint* from = &start_;
    int k = 0;
    while (k < count_ && t >= setpoints_[k].t) from = &setpoints_[k++];
    ReferenceSample out;
    out.position = from->position;
    out.yaw = from->yaw;
    if (k == count_) return out;  // past the last setpoint: hold it

    const Setpoint& to = setpoints_[k];
    const double duration = to.t - from->t;
    const double tau = (t - from->t) / duration;  // in [0, 1)
    // Normalised progress s(tau) and its derivatives with respect to time.
    double s = 0.0, ds = 0.0, dds = 0.0, ddds = 0.0;
    switch (to.shape) {
        case SetpointShape::kStep:
            // Jumps at to.t: until then the reference stays at `from`.
            break;
        case SetpointShape::kLinear:
            s = tau;
            ds = 1.0 / duration;
            break;
        case SetpointShape::kMinJerk: {
            // s = 10 tau^3 - 15 tau^4 + 6 tau^5: rest-to-rest with zero
            // velocity and acceleration at both ends (Flash and Hogan).
            const double t2 = tau * tau, t3 = t2 * tau, t4 = t3 * tau, t5 = t4 * tau;
            s = 10 * t3 - 15 * t4 + 6 * t5;
            ds = (30 * t2 - 60 * t3 + 30 * t4) / duration;
            dds = (60 * tau - 180 * t2 + 120 * t3) / (duration * duration);
            ddds = (60 - 360 * tau + 360 * t2) / (duration * duration * duration);
            break;
        }
    }
    const Vec3 dp = to.position - from->position;
    const double dyaw = to.yaw - from->yaw;
    out.position = from->position + s * dp;
    out.velocity = ds * dp;
    out.acceleration = dds * dp;
    out.jerk = ddds * dp;
    out.yaw = from->yaw + s * dyaw;
    out.yaw_rate = ds * dyaw;
    return out;
}

}  // namespace rigidlift::control
