#include "hal/host/world.hpp"

#include <cmath>

namespace rigidlift::hal::host {

namespace {

// m (|r|^2 I - r r^T) = -m r^x r^x: the parallel-axis term of eqs. A.1-A.2.
Mat3 parallelAxis(double mass, const Vec3& r) {
    return mass * (r.squaredNorm() * Mat3::Identity() - r * r.transpose());
}

// exp of a rotation vector as a unit quaternion; the series keeps it exact to
// round-off for tiny angles, where the axis is undefined.
Eigen::Quaterniond quaternionExp(const Vec3& theta) {
    const double angle = theta.norm();
    if (angle < 1e-8) {
        // cos(a/2) ~ 1 - a^2/8, sin(a/2)/a ~ 1/2 - a^2/48: error O(a^4) < 1e-32.
        const double s = 0.5 - angle * angle / 48.0;
        return Eigen::Quaterniond(1.0 - angle * angle / 8.0, s * theta.x(), s * theta.y(),
                                  s * theta.z());
    }
    const double s = std::sin(0.5 * angle) / angle;
    return Eigen::Quaterniond(std::cos(0.5 * angle), s * theta.x(), s * theta.y(), s * theta.z());
}

double yawOf(const Mat3& r) {
    return std::atan2(r(1, 0), r(0, 0));
}

bool finite(const Vec3& v) {
    return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

}  // namespace

double SimRandom::normal() noexcept {
    if (has_spare_) {
        has_spare_ = false;
        return spare_;
    }
    // Box-Muller: u1 in (0, 1] so the log is finite.
    const double u1 = 1.0 - uniform();
    const double u2 = uniform();
    const double radius = std::sqrt(-2.0 * std::log(u1));
    const double angle = 2.0 * M_PI * u2;
    spare_ = radius * std::sin(angle);
    has_spare_ = true;
    return radius * std::cos(angle);
}

RotorGeometry RotorGeometry::quadX(double arm_length, double yaw_moment_per_thrust,
                                   double thrust_model_factor) {
    RotorGeometry g;
    const double d = arm_length / std::sqrt(2.0);
    // x forward, y left, z up: right is -y, rear is -x.
    g.positions = {Vec3(d, -d, 0.0), Vec3(-d, d, 0.0), Vec3(d, d, 0.0), Vec3(-d, -d, 0.0)};
    g.spin = {+1.0, +1.0, -1.0, -1.0};
    g.yaw_moment_per_thrust = yaw_moment_per_thrust;
    g.thrust_model_factor = thrust_model_factor;
    return g;
}

double rotorThrust(double command, double rotor_max_thrust, double thrust_model_factor) noexcept {
    if (!(command > 0.0)) return 0.0;  // also NaN
    const double c = std::min(command, 1.0);
    const double kf = std::clamp(thrust_model_factor, 0.0, 1.0);
    return rotor_max_thrust * ((1.0 - kf) * c + kf * c * c);
}

control::TeamDescription trueTeam(const control::TeamDescription& nominal, const SimParams& params,
                                  std::uint64_t seed, Vec3 com_direction) {
    control::TeamDescription t = nominal;
    const double scale = 1.0 + params.mass_error;
    // Same shapes, denser: masses and inertias scale together, the CoM stays.
    t.payload_mass *= scale;
    t.payload_inertia *= scale;
    t.airframe_mass *= scale;
    t.airframe_inertia *= scale;

    // Moving the payload CoM by delta moves C by delta m_p / m; solve for a
    // total shift of com_error along com_direction.
    if (t.payload_mass > 0.0 && com_direction.norm() > 0.0) {
        const double total = t.payload_mass + t.vehicle_count * t.airframe_mass;
        t.payload_center +=
            com_direction.normalized() * (params.com_error * total / t.payload_mass);
    }

    SimRandom rng(seed);
    const auto sign = [&rng] { return rng.uniform() < 0.5 ? -1.0 : 1.0; };
    const double e = params.mounting_error;
    for (int i = 0; i < t.vehicle_count; ++i) {
        const double roll = sign() * e;
        const double pitch = sign() * e;
        const double yaw = sign() * e;
        // The vehicle sits turned on its mount: perturbation in its own frame.
        t.vehicles[i].rotation =
            nominal.vehicles[i].rotation * control::rotationFromRollPitchYaw(roll, pitch, yaw);
    }
    return t;
}

MassProperties massProperties(const control::TeamDescription& team) {
    MassProperties p;
    const int n = team.vehicle_count;
    p.mass = team.payload_mass + n * team.airframe_mass;
    Vec3 moment = team.payload_mass * team.payload_center;
    for (int i = 0; i < n; ++i) moment += team.airframe_mass * team.vehicles[i].position_design;
    p.com_design = moment / p.mass;
    // eq. A.2 and A.1 summed as eq. A.3, all about C in system axes.
    p.inertia =
        team.payload_inertia + parallelAxis(team.payload_mass, team.payload_center - p.com_design);
    for (int i = 0; i < n; ++i) {
        const control::VehicleMount& v = team.vehicles[i];
        p.offsets[i] = v.position_design - p.com_design;
        p.inertia += v.rotation * team.airframe_inertia * v.rotation.transpose() +
                     parallelAxis(team.airframe_mass, p.offsets[i]);
    }
    p.inertia = (0.5 * (p.inertia + p.inertia.transpose())).eval();
    return p;
}

const char* crashReasonName(CrashReason reason) noexcept {
    switch (reason) {
        case CrashReason::kNone:
            return "none";
        case CrashReason::kHardLanding:
            return "hard landing";
        case CrashReason::kTiltedLanding:
            return "tilted landing";
        case CrashReason::kFlipped:
            return "flipped";
        case CrashReason::kNonFinite:
            return "non-finite state";
    }
    return "unknown";
}

World::World(const control::TeamDescription& true_team, const SimParams& params,
             const Vec3& start_position, double start_yaw)
    : params_(params),
      n_(std::clamp(true_team.vehicle_count, 0, kMaxVehicles)),
      gravity_(true_team.gravity),
      rotor_max_thrust_(true_team.max_thrust / kRotorsPerVehicle),
      props_(massProperties(true_team)) {
    if (params_.physics_substeps < 1) params_.physics_substeps = 1;
    inertia_inv_ = props_.inertia.inverse();
    const RotorGeometry g = RotorGeometry::quadX(params.arm_length, params.yaw_moment_per_thrust,
                                                 params.thrust_model_factor);
    for (int i = 0; i < n_; ++i) {
        mounting_[i] = true_team.vehicles[i].rotation;
        geometry_[i] = g;
        precomputeRotor(i);
        thrust_[i].fill(0.0);
        thrust_target_[i].fill(0.0);
        thrust_asked_[i].fill(0.0);
        thrust_scale_[i].fill(1.0);
    }
    position_ = start_position;
    ground_height_ = start_position.z();
    ground_tilt_ = Eigen::Quaterniond(Eigen::AngleAxisd(params.ground_pitch, Vec3::UnitY()) *
                                      Eigen::AngleAxisd(params.ground_roll, Vec3::UnitX()));
    restOnGround(start_yaw);
    updateDerivatives();
}

void World::restOnGround(double yaw) noexcept {
    attitude_ =
        (ground_tilt_ * Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Vec3::UnitZ()))).normalized();
    rotation_ = attitude_.toRotationMatrix();
}

void World::precomputeRotor(int i) noexcept {
    // Each rotor pushes along its vehicle's z_i at its own hub: in system axes
    // the direction is R_i z and the hub sits at r_i + R_i rho_k from the TRUE
    // CoM, so its torque is (r_i + R_i rho_k) x (R_i z) T minus the reaction
    // spin k T R_i z (RotorGeometry's sign convention).
    const Vec3 axis = mounting_[i].col(2);
    const RotorGeometry& g = geometry_[i];
    for (int k = 0; k < kRotorsPerVehicle; ++k) {
        const Vec3 hub = props_.offsets[i] + mounting_[i] * g.positions[k];
        unit_force_[i][k] = axis;
        unit_torque_[i][k] = hub.cross(axis) - g.spin[k] * g.yaw_moment_per_thrust * axis;
    }
}

void World::setRotorGeometry(int vehicle, const RotorGeometry& geometry) noexcept {
    if (vehicle < 0 || vehicle >= n_) return;
    geometry_[vehicle] = geometry;
    precomputeRotor(vehicle);
}

void World::setRotorCommands(int vehicle, const RotorCommands& commands, bool armed) noexcept {
    if (vehicle < 0 || vehicle >= n_) return;
    const double kf = geometry_[vehicle].thrust_model_factor;
    for (int k = 0; k < kRotorsPerVehicle; ++k) {
        thrust_asked_[vehicle][k] = armed ? rotorThrust(commands[k], rotor_max_thrust_, kf) : 0.0;
        thrust_target_[vehicle][k] = thrust_asked_[vehicle][k] * thrust_scale_[vehicle][k];
    }
}

void World::setRotorCommand(int vehicle, int rotor, double command, bool armed) noexcept {
    if (vehicle < 0 || vehicle >= n_ || rotor < 0 || rotor >= kRotorsPerVehicle) return;
    const double kf = geometry_[vehicle].thrust_model_factor;
    thrust_asked_[vehicle][rotor] = armed ? rotorThrust(command, rotor_max_thrust_, kf) : 0.0;
    thrust_target_[vehicle][rotor] = thrust_asked_[vehicle][rotor] * thrust_scale_[vehicle][rotor];
}

void World::setRotorThrustScale(int vehicle, int rotor, double scale) noexcept {
    if (vehicle < 0 || vehicle >= n_ || rotor < 0 || rotor >= kRotorsPerVehicle) return;
    const double s = std::isfinite(scale) ? std::clamp(scale, 0.0, 1.0) : 1.0;
    thrust_scale_[vehicle][rotor] = s;
    // The command already given now pushes the rotor towards its new thrust.
    thrust_target_[vehicle][rotor] = thrust_asked_[vehicle][rotor] * s;
}

void World::kill(int vehicle) noexcept {
    if (vehicle < 0 || vehicle >= n_) return;
    thrust_[vehicle].fill(0.0);
    thrust_target_[vehicle].fill(0.0);
    thrust_asked_[vehicle].fill(0.0);
}

void World::setDisturbance(const Vec3& force_world, const Vec3& torque_body) noexcept {
    disturbance_force_ = force_world;
    disturbance_torque_ = torque_body;
}

void World::setState(const Vec3& position, const Vec3& velocity, const Mat3& rotation,
                     const Vec3& omega) noexcept {
    position_ = position;
    // Through the quaternion so a slightly non-orthonormal input lands on SO(3).
    attitude_ = Eigen::Quaterniond(rotation).normalized();
    rotation_ = attitude_.toRotationMatrix();
    if (position.z() <= ground_height_) {
        position_.z() = ground_height_;
        velocity_.setZero();
        omega_.setZero();
        restOnGround(yawOf(rotation_));
        on_ground_ = true;
    } else {
        velocity_ = velocity;
        omega_ = omega;
        on_ground_ = false;
    }
    updateDerivatives();
}

void World::settleMotors() noexcept {
    thrust_ = thrust_target_;
    updateDerivatives();
}

double World::yaw() const noexcept {
    return yawOf(rotation_);
}

double World::tilt() const noexcept {
    return std::acos(std::clamp(rotation_(2, 2), -1.0, 1.0));
}

void World::rotorWrench(Vec3& force_body, Vec3& torque_body) const noexcept {
    force_body.setZero();
    torque_body.setZero();
    for (int i = 0; i < n_; ++i)
        for (int k = 0; k < kRotorsPerVehicle; ++k) {
            force_body += thrust_[i][k] * unit_force_[i][k];
            torque_body += thrust_[i][k] * unit_torque_[i][k];
        }
}

void World::step() noexcept {
    const double h = params_.physics_step / params_.physics_substeps;
    for (int s = 0; s < params_.physics_substeps; ++s) substep(h);
    ++steps_;
    time_ = static_cast<double>(steps_) * params_.physics_step;
    checkState();
    updateDerivatives();
}

void World::substep(double h) noexcept {
    // Motor lag, exact for a command held over the substep:
    // T(h) = T* + (T0 - T*) e^{-h/tau}; the forces use its mean over the
    // substep, T* + (T0 - T*) (tau/h)(1 - e^{-h/tau}), so the impulse is exact.
    const double tau = params_.motor_time_constant;
    const double alpha = tau > 0.0 ? std::exp(-h / tau) : 0.0;
    const double mean_factor = tau > 0.0 ? tau / h * (1.0 - alpha) : 0.0;
    Vec3 f = Vec3::Zero();
    Vec3 torque = disturbance_torque_;
    for (int i = 0; i < n_; ++i)
        for (int k = 0; k < kRotorsPerVehicle; ++k) {
            const double target = thrust_target_[i][k];
            const double delta = thrust_[i][k] - target;
            const double mean = target + delta * mean_factor;
            thrust_[i][k] = target + delta * alpha;
            f += mean * unit_force_[i][k];
            torque += mean * unit_torque_[i][k];
        }

    const double m = props_.mass;
    const Vec3 weight(0.0, 0.0, -m * gravity_);
    if (on_ground_) {
        // Resting: the ground holds position and attitude against everything
        // until the net upward force beats gravity (eq. 2 with a normal force).
        const Vec3 net = rotation_ * f + disturbance_force_ + weight;
        if (!(net.z() > 0.0)) {
            velocity_.setZero();
            omega_.setZero();
            return;
        }
        on_ground_ = false;
    }

    // eq. 4 by classical RK4 (torque held over the substep): energy of
    // torque-free tumbling drifts only at O(h^4).
    const Mat3& j = props_.inertia;
    const auto euler = [&](const Vec3& w) -> Vec3 {
        return inertia_inv_ * (torque - w.cross(j * w));
    };
    const Vec3 w0 = omega_;
    const Vec3 k1 = euler(w0);
    const Vec3 k2 = euler(w0 + 0.5 * h * k1);
    const Vec3 k3 = euler(w0 + 0.5 * h * k2);
    const Vec3 k4 = euler(w0 + h * k3);
    const Vec3 w1 = w0 + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    // Omega at mid-substep by cubic Hermite interpolation (error O(h^4)).
    const Vec3 wm = 0.5 * (w0 + w1) + (h / 8.0) * (k1 - euler(w1));

    // eq. 3 on SO(3): R <- R exp(theta^x) with the rotation vector of the
    // substep: Simpson's integral of Omega plus the coning term
    // (h^2/12) w0 x w1, the first commutator term of the Magnus series (exact
    // for Omega linear in time; local error O(h^4) or better). Kept as a unit
    // quaternion, renormalised, so R is orthonormal to round-off forever.
    const Vec3 theta = (h / 6.0) * (w0 + 4.0 * wm + w1) + (h * h / 12.0) * w0.cross(w1);
    const Mat3 r0 = rotation_;
    attitude_ = (attitude_ * quaternionExp(theta)).normalized();
    rotation_ = attitude_.toRotationMatrix();
    omega_ = w1;

    // eqs. 1-2: a(t) taken linear between the start and end attitudes, and
    // integrated exactly: v += h (a0 + a1)/2, p += h v0 + h^2 (2 a0 + a1)/6.
    const Vec3 a0 = (r0 * f + disturbance_force_ + weight) / m;
    const Vec3 a1 = (rotation_ * f + disturbance_force_ + weight) / m;
    position_ += h * velocity_ + (h * h / 6.0) * (2.0 * a0 + a1);
    velocity_ += 0.5 * h * (a0 + a1);

    if (position_.z() < ground_height_) {
        // Touch-down: the landing gear (folded into the CoM height) stops the
        // fall; the team settles on the ground with its yaw kept.
        last_touchdown_.time = static_cast<double>(steps_) * params_.physics_step;
        last_touchdown_.vertical_speed = std::max(0.0, -velocity_.z());
        last_touchdown_.tilt = tilt();
        ++touchdowns_;
        if (crash_ == CrashReason::kNone) {
            if (last_touchdown_.vertical_speed > params_.crash_touchdown_speed)
                crash_ = CrashReason::kHardLanding;
            else if (last_touchdown_.tilt > params_.crash_tilt)
                crash_ = CrashReason::kTiltedLanding;
        }
        position_.z() = ground_height_;
        velocity_.setZero();
        omega_.setZero();
        restOnGround(yawOf(rotation_));
        on_ground_ = true;
    }
}

void World::checkState() noexcept {
    if (crash_ != CrashReason::kNone) return;
    const bool ok = finite(position_) && finite(velocity_) && finite(omega_) &&
                    std::isfinite(attitude_.w()) && finite(attitude_.vec());
    if (!ok)
        crash_ = CrashReason::kNonFinite;
    else if (!on_ground_ && rotation_(2, 2) < 0.0)
        crash_ = CrashReason::kFlipped;  // system z below the horizon: beyond 90 deg
}

void World::updateDerivatives() noexcept {
    if (on_ground_) {
        accel_.setZero();
        omega_dot_.setZero();
        return;
    }
    Vec3 f;
    Vec3 torque;
    rotorWrench(f, torque);
    accel_ = (rotation_ * f + disturbance_force_) / props_.mass - gravity_ * Vec3::UnitZ();
    omega_dot_ =
        inertia_inv_ * (torque + disturbance_torque_ - omega_.cross(props_.inertia * omega_));
}

ImuTruth World::imuTruth(int vehicle) const noexcept {
    ImuTruth t;
    if (vehicle < 0 || vehicle >= n_) return t;
    const Mat3& ri = mounting_[vehicle];
    const Vec3& r = props_.offsets[vehicle];
    t.gyro = ri.transpose() * omega_;
    // Rigid-body acceleration of the vehicle's CoM minus gravity, in its own
    // axes: R_i^T (R^T (a_C + g z_I) + Omega-dot x r_i + Omega x (Omega x r_i)).
    // At rest a_C = 0 and this is +g along world z: the normal force.
    const Vec3 body = rotation_.transpose() * (accel_ + gravity_ * Vec3::UnitZ()) +
                      omega_dot_.cross(r) + omega_.cross(omega_.cross(r));
    t.accel = ri.transpose() * body;
    return t;
}

}  // namespace rigidlift::hal::host
