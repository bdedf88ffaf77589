#include "control/attitude_loop.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace rigidlift::control {

namespace {

// phi1(x) = (1 - e^-x) / x, with phi1(0) = 1; expm1 keeps it exact for small x.
double phi1(double x) {
    return x < 1e-12 ? 1.0 - 0.5 * x : -std::expm1(-x) / x;
}

// phi2(x) = (1 - e^-x (1 + x)) / x^2, with phi2(0) = 1/2. The closed form
// cancels catastrophically for small x (Table 2's Gamma dt = 5e-7), so below
// 0.1 use its Taylor series sum_n (-x)^n (n + 1) / (n + 2)!, which converges
// to round-off in 14 terms there (0.1^14 / 14! ~ 1e-25).
double phi2(double x) {
    if (x >= 0.1) return (1.0 - std::exp(-x) * (1.0 + x)) / (x * x);
    double sum = 0.0, power = 1.0, factorial = 2.0;  // (n + 2)! for n = 0
    for (int n = 0; n < 14; ++n) {
        sum += power * (n + 1) / factorial;
        power *= -x;
        factorial *= n + 3;
    }
    return sum;
}

bool finite(const AttitudeLoopInput& in) {
    return in.rotation.allFinite() && in.angular_velocity.allFinite() &&
           in.rotation_desired.allFinite() && in.angular_velocity_desired.allFinite() &&
           in.angular_acceleration_desired.allFinite() && in.applied_torque.allFinite();
}

bool symmetricPositiveDefinite(const Mat3& j) {
    if (!j.allFinite()) return false;
    if ((j - j.transpose()).cwiseAbs().maxCoeff() > 1e-9 * j.cwiseAbs().maxCoeff()) return false;
    return Eigen::LLT<Mat3>(j).info() == Eigen::Success;
}

}  // namespace

AttitudeLoopGains::AttitudeLoopGains(const AttitudeLoopParams& p) : params(p) {
    const double h = params.dt;
    const auto rate = [](double g) { return std::isfinite(g) && g >= 0.0; };
    valid = symmetricPositiveDefinite(params.inertia) && std::isfinite(params.k_r) &&
            params.k_r >= 0.0 && std::isfinite(params.k_omega) && params.k_omega >= 0.0 &&
            params.axis_scale.allFinite() && (params.axis_scale.array() > 0.0).all() &&
            rate(params.gamma) && rate(params.takeoff_gamma) && rate(params.takeoff_time) &&
            params.takeoff_time <= kMaxTakeoffObserverTime && std::isfinite(h) && h > 0.0;
    if (!valid) return;
    inertia_inverse = params.inertia.inverse();
    observer = observerDiscretisation(params.gamma, h);
    takeoff_observer = observerDiscretisation(params.takeoff_gamma, h);
    // takeoff_time <= kMaxTakeoffObserverTime, so for any dt >= 1e-12 s the
    // tick count is below 3e13 and fits a long.
    const bool takeoff_on = params.takeoff_gamma > 0.0 && h >= 1e-12;
    takeoff_ticks = takeoff_on ? std::lround(params.takeoff_time / h) : 0;
    takeoff_ground_ticks = takeoff_ticks > 0 ? std::lround(kMaxTakeoffObserverTime / h) : 0;
}

ObserverDiscretisation observerDiscretisation(double g, double h) noexcept {
    // Discretisation of eq. 16. Per axis (Gamma is a scalar, so the axes
    // decouple once the model term is a known input), with x = [Omega-hat; d2-hat]:
    //   x-dot = F x + [2 Gamma; Gamma^2] Omega + [1; 0] a,
    //   F = [-2 Gamma, 1; -Gamma^2, 0],   a = J^-1 (tau - Omega x J Omega).
    // The applied torque is zero-order-held by the actuators over the period,
    // so the exact ZOH discretisation is the sound one: it maps the double
    // pole -Gamma of eqs. 17-18 to exactly z = e^{-Gamma dt} for ANY Gamma dt
    // (forward Euler would give 1 - Gamma dt and go unstable past Gamma dt = 2).
    // With u = Gamma dt: F = -Gamma I + N and N^2 = 0, so
    //   Phi = e^{F dt} = e^-u [1 - u, dt; -Gamma u, 1 + u].
    // Omega enters through -F e1, so its column is (I - Phi) e1; a enters through
    // e1, so its column is int_0^dt e^{F s} e1 ds = [dt (phi1 - u phi2); -u^2 phi2].
    // The sample used for Omega is the newest one, Omega_k: holding Omega over
    // the period biases Omega-hat by half a step of motion but leaves d2-hat
    // unbiased for a constant disturbance (the steady-state of the error
    // equation under a ramp is [s dt / 2; 0]), and uses no stale data.
    ObserverDiscretisation d;
    const double u = g * h, e = std::exp(-u);
    d.phi[0][0] = e * (1.0 - u);
    d.phi[0][1] = e * h;
    d.phi[1][0] = -e * g * u;
    d.phi[1][1] = e * (1.0 + u);
    d.psi_omega[0] = -std::expm1(-u) + u * e;  // 1 - Phi_00, without cancellation
    d.psi_omega[1] = e * g * u;                // -Phi_10
    d.psi_a[0] = h * (phi1(u) - u * phi2(u));
    d.psi_a[1] = -u * u * phi2(u);
    return d;
}

AttitudeLoop::AttitudeLoop(const AttitudeLoopParams& params) : gains_(params) {}

void AttitudeLoop::reset(const Vec3& angular_velocity) noexcept {
    omega_hat_ = angular_velocity.allFinite() ? angular_velocity : Vec3::Zero();
    d2_hat_.setZero();
    takeoff_ticks_left_ = gains_.takeoff_ground_ticks;
    last_ = AttitudeLoopOutput{};
}

AttitudeLoopOutput AttitudeLoop::step(const AttitudeLoopInput& in) noexcept {
    if (!gains_.valid || !finite(in)) {
        AttitudeLoopOutput held = last_;
        held.fault = true;
        return held;
    }
    const Mat3& j = gains_.params.inertia;
    const Vec3& omega = in.angular_velocity;
    const Vec3 j_omega = j * omega;

    // Disturbance observer, eq. 16 (the sentence after eq. 19 cites "eq. 17" as
    // its update law: a misprint, eq. 17 is its error dynamics). Updated first,
    // so that the controller uses d2-hat at t_k.
    Vec3 omega_hat = omega_hat_, d2_hat = d2_hat_;
    // The take-off observer for its window, then eq. 16's Gamma from the
    // state it left (the two discretisations share the state). Turned off
    // (takeoff_ticks 0), the window ends at once.
    const bool takeoff = takeoffObserverActive();
    if (gains_.params.observer_enabled) {
        const ObserverDiscretisation& o = takeoff ? gains_.takeoff_observer : gains_.observer;
        const Vec3 a = gains_.inertia_inverse * (in.applied_torque - omega.cross(j_omega));
        omega_hat = o.phi[0][0] * omega_hat_ + o.phi[0][1] * d2_hat_ + o.psi_omega[0] * omega +
                    o.psi_a[0] * a;
        d2_hat = o.phi[1][0] * omega_hat_ + o.phi[1][1] * d2_hat_ + o.psi_omega[1] * omega +
                 o.psi_a[1] * a;
    }

    // Errors. q = R^T R_d. e_R exactly as the paper defines it, without Lee et
    // al.'s 1/2: (R_d^T R - R^T R_d)^vee = (q^T - q)^vee, so ||e_R|| = 2 sin Theta (eq. C.5).
    const Mat3 q = in.rotation.transpose() * in.rotation_desired;
    const Vec3 e_r = vee(q.transpose() - q);
    // The paper writes E_Omega = Omega - Omega_d, but Omega lives in the body
    // frame and Omega_d in the desired frame. As in Lee, Leok and McClamroch
    // (2010), compare them in the body frame: E_Omega = Omega - R^T R_d Omega_d.
    // eq. C.4 is unchanged by this: e_R is along the rotation axis of q, which
    // q leaves fixed, so e_R^T Omega_d = e_R^T q Omega_d.
    const Vec3 omega_d_body = q * in.angular_velocity_desired;
    const Vec3 e_omega = omega - omega_d_body;

    // eq. 19, with the feed-forward "J Omega_d-dot" in Lee et al.'s form:
    // d/dt (R^T R_d Omega_d) = q Omega_d-dot - Omega x (q Omega_d), so
    //   J (q Omega_d-dot - Omega x q Omega_d)
    // makes J E_Omega-dot = -k_R e_R - k_Omega E_Omega - J d2-hat + d2 (eq. C.1)
    // hold exactly. eq. 19 prints "- J d2-dot"; eq. C.1 and eq. 16 show it is
    // the estimate, "- J d2-hat" (issue 3's list of misprints).
    const Vec3 feed_forward = j * (q * in.angular_acceleration_desired - omega.cross(omega_d_body));
    // The feedback of eq. 19, scaled per body axis (AttitudeLoopParams::axis_scale;
    // (1, 1, 1) leaves eq. 19 unchanged).
    const Vec3 feedback = (gains_.params.k_r * e_r + gains_.params.k_omega * e_omega)
                              .cwiseProduct(gains_.params.axis_scale);
    const Vec3 tau = omega.cross(j_omega) - feedback + feed_forward - j * d2_hat;

    AttitudeLoopOutput out;
    out.torque = tau;
    out.rotation_error = e_r;
    out.rate_error = e_omega;
    out.disturbance_estimate = d2_hat;
    out.disturbance_torque = j * d2_hat;
    // cos Theta = (trace(q) - 1) / 2 and sin Theta = ||e_R|| / 2 (eq. C.5);
    // atan2 is accurate at both ends, unlike acos or asin alone.
    out.attitude_error_angle = std::atan2(0.5 * e_r.norm(), 0.5 * (q.trace() - 1.0));
    out.fault = false;
    if (!out.torque.allFinite() || !d2_hat.allFinite() || !omega_hat.allFinite()) {
        AttitudeLoopOutput held = last_;  // overflow from finite but absurd inputs
        held.fault = true;
        return held;
    }
    omega_hat_ = omega_hat;
    d2_hat_ = d2_hat;
    if (takeoff) --takeoff_ticks_left_;
    last_ = out;
    return out;
}

// Theorem 8. Write l = lambda_min(J^-1) = 1 / lambda_max(J) and
// L = lambda_max(J^-1) = 1 / lambda_min(J). The matrix of eq. 20,
//   [k_R mu l, -k_Omega mu L / 2; -k_Omega mu L / 2, k_Omega - 2 mu],
// is positive definite iff its (1,1) entry and its determinant are positive.
// (1,1) = k_R mu l > 0 for every mu > 0. The determinant is
//   k_R mu l (k_Omega - 2 mu) - k_Omega^2 mu^2 L^2 / 4
//   = mu [k_R l k_Omega - mu (2 k_R l + k_Omega^2 L^2 / 4)],
// positive for mu > 0 iff
//   mu < k_R k_Omega l / (2 k_R l + k_Omega^2 L^2 / 4) = 4 k_R k_Omega l / (8 k_R l + k_Omega^2
//   L^2),
// which is below k_Omega / 2, so the (2,2) entry is then positive too. With
// eq. C.8's condition the interval is (0, min(that, sqrt(k_R lambda_min(J) / 2))):
// never empty for positive gains, and its width is what tells the user something.
MuInterval attitudeMuInterval(double k_r, double k_omega, const Mat3& inertia) noexcept {
    MuInterval out;
    if (!(std::isfinite(k_r) && std::isfinite(k_omega) && k_r > 0.0 && k_omega > 0.0) ||
        !symmetricPositiveDefinite(inertia)) {
        return out;
    }
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(inertia, Eigen::EigenvaluesOnly);
    const double j_min = eig.eigenvalues()(0), j_max = eig.eigenvalues()(2);  // ascending
    if (!(j_min > 0.0)) return out;
    const double l = 1.0 / j_max, big_l = 1.0 / j_min;
    out.high_determinant =
        4.0 * k_r * k_omega * l / (8.0 * k_r * l + k_omega * k_omega * big_l * big_l);
    out.high_lyapunov = std::sqrt(k_r * j_min / 2.0);
    out.low = 0.0;
    out.high = std::min(out.high_determinant, out.high_lyapunov);
    out.valid = out.high > out.low;
    return out;
}

}  // namespace rigidlift::control
