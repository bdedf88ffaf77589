#include "control/mixer.hpp"

#include <Eigen/LU>

namespace rigidlift::control {

namespace {

// Largest lambda in [0, 1] with 0 <= base + lambda * delta <= limit for every
// rotor, given base itself within the bounds: each rotor bounds lambda from
// above on the side delta pushes it towards.
double maxScale(const Vec4& base, const Vec4& delta, double limit) {
    double lambda = 1.0;
    for (int i = 0; i < kRotors; ++i) {
        if (delta(i) > 0.0) lambda = std::min(lambda, (limit - base(i)) / delta(i));
        if (delta(i) < 0.0) lambda = std::min(lambda, -base(i) / delta(i));
    }
    return std::clamp(lambda, 0.0, 1.0);
}

}  // namespace

Mixer::Mixer(const MixerParams& params) : params_(params) {
    const double k = params.thrust_model_factor;
    valid_ = std::isfinite(params.max_thrust) && params.max_thrust > 0.0 &&
             std::isfinite(params.arm_length) && params.arm_length > 0.0 &&
             std::isfinite(params.yaw_moment_per_thrust) && params.yaw_moment_per_thrust > 0.0 &&
             std::isfinite(k) && k >= 0.0 && k <= 1.0;
    for (int i = 0; i < kRotors; ++i) {
        valid_ = valid_ && std::isfinite(params.rotor_angle[i]) &&
                 (params.rotor_spin[i] == 1 || params.rotor_spin[i] == -1);
    }
    if (!valid_) return;
    rotor_max_ = params.max_thrust / kRotors;
    const double l = params.arm_length;
    for (int i = 0; i < kRotors; ++i) {
        const double a = params.rotor_angle[i];
        // [f; tau] of one rotor of thrust 1 (see the frame note in the header).
        effectiveness_.col(i) << 1.0, l * std::sin(a), -l * std::cos(a),
            -params.rotor_spin[i] * params.yaw_moment_per_thrust;
    }
    // The four columns must span all four axes (an X with two spins each does).
    Eigen::FullPivLU<Eigen::Matrix4d> lu(effectiveness_);
    if (lu.rank() < kRotors) {
        valid_ = false;
        return;
    }
    inverse_ = lu.inverse();
    // A pure collective f needs thrusts f * inverse_.col(0); every rotor must
    // share it positively (true whenever the centre lies inside the rotors).
    const Vec4 share = inverse_.col(0);
    if (share.minCoeff() <= 0.0) {
        valid_ = false;
        return;
    }
    collective_max_ = rotor_max_ / share.maxCoeff();
}

double Mixer::commandFromThrust(double thrust) const noexcept {
    // Invert T / T_max = (1 - k) c + k c^2 for c >= 0. The root
    //   c = (-(1 - k) + sqrt((1 - k)^2 + 4 k t)) / (2 k)
    // cancels for small k t; multiplied through by its conjugate it becomes
    //   c = 2 t / ((1 - k) + sqrt((1 - k)^2 + 4 k t)),
    // exact for k = 0 (c = t) and k = 1 (c = sqrt(t)), zero only at t = 0.
    if (!valid_) return 0.0;
    const double t = std::clamp(thrust / rotor_max_, 0.0, 1.0);
    const double k = params_.thrust_model_factor;
    const double denominator = (1.0 - k) + std::sqrt((1.0 - k) * (1.0 - k) + 4.0 * k * t);
    return denominator > 0.0 ? std::min(2.0 * t / denominator, 1.0) : 0.0;
}

MixerOutput Mixer::step(const MixerInput& in) noexcept {
    if (!valid_ || !in.u.allFinite()) {
        MixerOutput held = last_;
        held.fault = true;
        return held;
    }
    MixerOutput out;
    Vec4 thrust = inverse_ * in.u;
    // The link carries u_i as float32 (PROTOCOL.md): a T_i on a bound comes
    // back up to about 1e-6 of the rotor's range outside it.
    const double tolerance = 1e-5 * rotor_max_;
    const bool exact = params_.exact_when_feasible && thrust.minCoeff() >= -tolerance &&
                       thrust.maxCoeff() <= rotor_max_ + tolerance;
    if (!exact) {
        // 1. Thrust first: clamp the collective to what four rotors can carry
        //    with zero torque (and rotors cannot push down).
        const double f = std::clamp(in.u(0), 0.0, collective_max_);
        out.thrust_saturated = f != in.u(0);
        thrust = inverse_.col(0) * f;
        // 2. Roll and pitch next, scaled together so the torque keeps its direction.
        const Vec4 roll_pitch = inverse_.col(1) * in.u(1) + inverse_.col(2) * in.u(2);
        out.roll_pitch_scale = maxScale(thrust, roll_pitch, rotor_max_);
        thrust += out.roll_pitch_scale * roll_pitch;
        // 3. Yaw last, with whatever room remains: it is the first to give, as its
        //    authority (k T, k ~ 0.016 m) is an order below roll/pitch (L T).
        const Vec4 yaw = inverse_.col(3) * in.u(3);
        out.yaw_scale = maxScale(thrust, yaw, rotor_max_);
        thrust += out.yaw_scale * yaw;
    }
    // Round-off (or the link's float32) can leave a thrust just outside the bounds.
    out.thrust = thrust.cwiseMax(0.0).cwiseMin(rotor_max_);
    out.roll_pitch_saturated = out.roll_pitch_scale < 1.0;
    out.yaw_saturated = out.yaw_scale < 1.0;
    out.saturated = out.thrust_saturated || out.roll_pitch_saturated || out.yaw_saturated;
    out.achieved = effectiveness_ * out.thrust;
    out.unallocated = in.u - out.achieved;
    for (int i = 0; i < kRotors; ++i) out.command(i) = commandFromThrust(out.thrust(i));
    out.fault = false;
    last_ = out;
    return out;
}

}  // namespace rigidlift::control
