#include "control/trajectory.hpp"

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

ReferenceSample Trajectory::sample(double t) const noexcept {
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
