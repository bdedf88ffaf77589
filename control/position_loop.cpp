#include "control/position_loop.hpp"

namespace rigidlift::control {

namespace {

// Beyond this many faulted ticks (10 s) the prediction stops growing; the
// firmware has long since acted on `fault` and will reset the loop.
constexpr int kMaxPendingTicks = 1000;

bool finite(const Vec3& v) noexcept {
    return v.allFinite();
}

bool finite(const PositionReference& r) noexcept {
    return finite(r.position) && finite(r.velocity) && finite(r.acceleration) && finite(r.jerk) &&
           finite(r.snap) && std::isfinite(r.yaw) && std::isfinite(r.yaw_rate) &&
           std::isfinite(r.yaw_acceleration);
}

bool positive(double x) noexcept {
    return std::isfinite(x) && x > 0.0;
}
bool positive(const Vec3& v) noexcept {
    return v.allFinite() && (v.array() > 0.0).all();
}

// A force and its first two time derivatives.
struct ForceJet {
    Vec3 value, rate, acceleration;
};

// The force limit with vertical priority, and its derivative along the
// trajectory (chain rule, so the rates stay those of the vector actually sent).
ForceJet limitForce(const ForceJet& f, double max_force, bool& saturated) noexcept {
    saturated = f.value.norm() > max_force;
    if (!saturated) return f;
    const double f3 = f.value.z();
    if (std::abs(f3) >= max_force) {
        // Vertical alone exceeds the limit: pure vertical at the limit, locally constant.
        return {Vec3(0.0, 0.0, std::copysign(max_force, f3)), Vec3::Zero(), Vec3::Zero()};
    }
    // Horizontal part h scaled to length r = sqrt(F^2 - f3^2): h_s = (h / |h|) r.
    // |f| > F implies |h| > r > 0, so both divisions are safe.
    const Eigen::Vector2d h = f.value.head<2>(), hd = f.rate.head<2>(),
                          hdd = f.acceleration.head<2>();
    const double rho = h.norm();
    const Eigen::Vector2d u = h / rho;
    const double rho_d = u.dot(hd);
    // u' = (I - u u^T) h' / rho;  u'' = [(I - u u^T) h'' - u (u' . h')] / rho - 2 u' rho' / rho.
    const Eigen::Vector2d ud = (hd - u * rho_d) / rho;
    const Eigen::Vector2d udd =
        (hdd - u * u.dot(hdd) - u * ud.dot(hd)) / rho - 2.0 * ud * rho_d / rho;
    const double f3d = f.rate.z(), f3dd = f.acceleration.z();
    const double r = std::sqrt(max_force * max_force - f3 * f3);
    // r r' = -f3 f3';  r'^2 + r r'' = -f3'^2 - f3 f3''.
    const double rd = -f3 * f3d / r;
    const double rdd = -(f3d * f3d + f3 * f3dd + rd * rd) / r;
    ForceJet out;
    out.value << u * r, f3;
    out.rate << ud * r + u * rd, f3d;
    out.acceleration << udd * r + 2.0 * ud * rd + u * rdd, f3dd;
    return out;
}

}  // namespace

// ---------------------------------------------------------------------------
// ESO gains. With a = z - 1 and K = F M (the gain of the equivalent predictor
// form, error map F - K C), det(zI - F + K C) = a^3 + k1 a^2 + (T k2 + T^2 k3 / 2) a + T^2 k3.
// Matching (z - p)^3 = (a + b)^3, b = 1 - p, gives k1 = 3b, k3 = b^3 / T^2,
// k2 = (3 b^2 - b^3 / 2) / T, and M = F^-1 K gives the closed form in the header.
// (I - M C) F is similar to F - F M C, so both have the poles p, p, p.
Vec3 esoCorrectionGains(double w0, double dt) noexcept {
    const double p = std::exp(-w0 * dt);
    const double b = 1.0 - p;
    return Vec3(1.0 - p * p * p, 1.5 * b * b * (1.0 + p) / dt, b * b * b / (dt * dt));
}

ExtendedStateObserver::ExtendedStateObserver(double w0, double dt) noexcept
    : dt_(dt), gain_(esoCorrectionGains(w0, dt)) {}

void ExtendedStateObserver::reset(const Vec3& position, const Vec3& velocity,
                                  const Vec3& disturbance) noexcept {
    q1_ = position;
    q2_ = velocity;
    q3_ = disturbance;
}

void ExtendedStateObserver::correct(const Vec3& measured_position) noexcept {
    const Vec3 innovation = measured_position - q1_;
    q1_ += gain_(0) * innovation;
    q2_ += gain_(1) * innovation;
    q3_ += gain_(2) * innovation;
}

bool ExtendedStateObserver::clampDisturbance(double limit) noexcept {
    const Vec3 clamped = q3_.cwiseMax(-limit).cwiseMin(limit);
    const bool clipped = clamped != q3_;
    q3_ = clamped;
    return clipped;
}

void ExtendedStateObserver::predict(const Vec3& acceleration_input, int ticks) noexcept {
    // Exact sample of r'' = a + d1/m over the interval with a and d1 held (eq. 8).
    const double t = dt_ * ticks;
    const Vec3 accel = acceleration_input + q3_;
    q1_ += t * q2_ + 0.5 * t * t * accel;
    q2_ += t * accel;
}

Mat3 esoErrorMatrix(double w0) noexcept {
    Mat3 a;
    a << -3.0 * w0, 1.0, 0.0, -3.0 * w0 * w0, 0.0, 1.0, -w0 * w0 * w0, 0.0, 0.0;
    return a;
}

Mat3 positionErrorMatrix(const PositionLoopParams& params, int axis) noexcept {
    const double m = params.mass;
    Mat3 a;
    a << 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -params.ki(axis) / m,
        -(params.kp(axis) + params.ki(axis)) / m, -params.kd(axis) / m;
    return a;
}

bool positionLoopParamsValid(const PositionLoopParams& p) noexcept {
    return positive(p.mass) && std::isfinite(p.gravity) && p.gravity >= 0.0 && positive(p.dt) &&
           positive(p.w0) && positive(p.kp) && positive(p.ki) && positive(p.kd) &&
           positive(p.integral_limit) && positive(p.disturbance_limit) && positive(p.max_force) &&
           p.ground_tilt_limit >= 0.0 && p.ground_tilt_limit <= kMaxGroundTilt;
}

PositionLoop::PositionLoop(const PositionLoopParams& params) noexcept
    : params_(params), eso_(params.w0, params.dt) {
    reset(Vec3::Zero(), Mat3::Identity());
}

void PositionLoop::setGains(const PositionLoopGains& gains) noexcept {
    params_ = gains.params;
    eso_.setGains(gains.eso_gain);
}

void PositionLoop::resync(const Vec3& position, const Vec3& velocity) noexcept {
    eso_.reset(position, velocity, eso_.disturbance());
    last_.position_estimate = position;
    last_.velocity_estimate = velocity;
    pending_ticks_ = 0;
}

Vec3 groundTiltDisturbance(const Mat3& ground_attitude, double gravity,
                           double tilt_limit) noexcept {
    const Vec3 axis = ground_attitude.col(2);  // R e3: where the thrust points
    if (!(tilt_limit > 0.0) || !axis.allFinite() || !(axis.z() > 0.0)) return Vec3::Zero();
    // lean = (r13, r23) / r33 = tan(tilt) along the heading, cut to tan(limit).
    // Compared without dividing, so a nearly horizontal axis cannot overflow.
    const double tan_limit = std::tan(tilt_limit);
    const double horizontal = std::hypot(axis.x(), axis.y());
    const double scale =
        horizontal > axis.z() * tan_limit ? tan_limit / horizontal : 1.0 / axis.z();
    return -gravity * Vec3(axis.x() * scale, axis.y() * scale, 0.0);
}

void PositionLoop::reset(const Vec3& position, const Mat3& ground_attitude) noexcept {
    Vec3 disturbance =
        groundTiltDisturbance(ground_attitude, params_.gravity, params_.ground_tilt_limit);
    // Inside disturbance_limit, scaled along its heading (the step's per-axis
    // clamp would turn it off R e3).
    const double largest = params_.mass * disturbance.cwiseAbs().maxCoeff();
    if (largest > params_.disturbance_limit) disturbance *= params_.disturbance_limit / largest;
    eso_.reset(position, Vec3::Zero(), disturbance);
    integral_.setZero();
    last_ = PositionLoopOutput{};
    last_.force = params_.mass * (Vec3(0.0, 0.0, params_.gravity) - disturbance);
    last_.disturbance_estimate = disturbance;
    last_.position_estimate = position;
    pending_ticks_ = 0;
}

PositionLoopOutput PositionLoop::step(const PositionLoopInput& in) noexcept {
    auto hold = [this]() {
        // The held output is what is sent this tick: the ESO predicts it later.
        pending_ticks_ = std::min(pending_ticks_ + 1, kMaxPendingTicks);
        PositionLoopOutput held = last_;
        held.fault = true;
        return held;
    };
    const bool use_applied =
        in.output_saturated || (params_.predict_with_applied_force && in.applied_force_valid);
    if (!finite(in.measured_position) || !finite(in.reference) ||
        (use_applied && !finite(in.applied_force))) {
        return hold();
    }
    const PositionLoopParams& p = params_;
    const double m = p.mass;
    const Vec3 gz(0.0, 0.0, p.gravity);
    const PositionReference& ref = in.reference;

    // Observer state before this tick, restored if the result is unusable.
    const ExtendedStateObserver eso_before = eso_;

    // Predict over the ticks since the last valid step with the force that
    // was actually applied (eq. 9's f_d/m - g z_I).
    if (pending_ticks_ > 0) {
        const Vec3 applied = use_applied ? in.applied_force : last_.force;
        eso_.predict(applied / m - gz, pending_ticks_);
    }
    eso_.correct(in.measured_position);
    const bool disturbance_limited = eso_.clampDisturbance(p.disturbance_limit / m);
    const Vec3& q2 = eso_.velocity();
    const Vec3& q3 = eso_.disturbance();

    // eq. 13, with v_c taken as q2-hat (see header).
    const Vec3 kpi = p.kp + p.ki;
    const Vec3 e = in.measured_position - ref.position;
    const Vec3 e_d = q2 - ref.velocity;
    ForceJet f;
    f.value = m * gz - kpi.cwiseProduct(e) - integral_ - p.kd.cwiseProduct(e_d) +
              m * ref.acceleration - m * q3;

    // Integral bookkeeping for this tick: which axes integrate (their Ki e
    // feeds d f_d/dt) is decided before the limit so the rate is consistent;
    // freezing on this loop's own limit is applied below.
    const Vec3 ki_e = p.ki.cwiseProduct(e);
    Eigen::Array3d integrating;
    for (int i = 0; i < 3; ++i) {
        const bool at_limit =
            std::abs(integral_(i)) >= p.integral_limit && ki_e(i) * integral_(i) > 0.0;
        integrating(i) = at_limit ? 0.0 : 1.0;
    }

    // The force limit, then the freeze decision it implies.
    bool saturated = false;
    const ForceJet sent_value =
        limitForce({f.value, Vec3::Zero(), Vec3::Zero()}, p.max_force, saturated);
    const bool frozen = saturated || in.output_saturated;
    const Eigen::Array3d on = frozen ? Eigen::Array3d::Zero() : integrating;

    // Derivatives of eq. 13 along the trajectory (see header). e'' uses the
    // force actually sent; e''' uses the rate of the force actually sent, i.e.
    // the unlimited rate mapped through the limit's derivative (which needs
    // only value and rate), so the rate is settled before the acceleration.
    const Vec3 e_dd = sent_value.value / m - gz + q3 - ref.acceleration;
    f.rate = -kpi.cwiseProduct(e_d) - (on * ki_e.array()).matrix() - p.kd.cwiseProduct(e_dd) +
             m * ref.jerk;
    f.acceleration.setZero();
    bool unused = false;
    const Vec3 rate_sent = limitForce(f, p.max_force, unused).rate;
    const Vec3 e_ddd = rate_sent / m - ref.jerk;
    f.acceleration = -kpi.cwiseProduct(e_dd) - (on * p.ki.array() * e_d.array()).matrix() -
                     p.kd.cwiseProduct(e_ddd) + m * ref.snap;
    const ForceJet sent = limitForce(f, p.max_force, unused);

    PositionLoopOutput out;
    out.force = sent.value;
    out.force_rate = sent.rate;
    out.force_acceleration = sent.acceleration;
    out.position_estimate = eso_.position();
    out.velocity_estimate = q2;
    out.disturbance_estimate = q3;
    out.integral_term = integral_;
    out.integral_frozen = frozen;
    out.disturbance_limited = disturbance_limited;
    out.saturated = saturated;

    if (!out.force.allFinite() || !out.force_rate.allFinite() ||
        !out.force_acceleration.allFinite() || !eso_.position().allFinite() || !q2.allFinite() ||
        !q3.allFinite()) {
        // Only reachable with inputs near overflow; keep the last valid state.
        eso_ = eso_before;
        return hold();
    }

    // Anti-windup: integrate Ki e (eq. 13) only while nothing saturates, and
    // keep each axis within +-integral_limit.
    if (!frozen) {
        integral_ =
            (integral_ + p.dt * ki_e).cwiseMax(-p.integral_limit).cwiseMin(p.integral_limit);
    }
    out.integral_limited = (integral_.cwiseAbs().array() >= p.integral_limit).any();

    pending_ticks_ = 1;
    last_ = out;
    return out;
}

}  // namespace rigidlift::control
