#include "control/team_controller.hpp"

namespace rigidlift::control {

PositionReference positionReference(const ReferenceSample& sample) noexcept {
    PositionReference r;
    r.position = sample.position;
    r.velocity = sample.velocity;
    r.acceleration = sample.acceleration;
    r.jerk = sample.jerk;
    r.yaw = sample.yaw;
    r.yaw_rate = sample.yaw_rate;
    return r;
}

TeamController::TeamController(const TeamControllerParams& params, const Mat4& rotor_effectiveness)
    : params_(params),
      shaper_(params.shaper),
      position_loop_(params.position),
      attitude_loop_(params.attitude),
      bounded_(params.model.effectiveness, params.weights, params.allocation, rotor_effectiveness,
               params.bounded),
      trim_axes_(tiltTrimAxes(params.allocation)) {}

unsigned tiltTrimAxes(const Allocation& allocation) noexcept {
    return ~directForceAxes(allocation) & 0b011u;
}

TeamControllerGains::TeamControllerGains(const TeamControllerParams& params,
                                         const Mat4& rotor_effectiveness)
    : position(params.position),
      reference(params.reference),
      attitude(params.attitude),
      bounded(params.bounded),
      shaper(params.shaper),
      weights(params.weights),
      allocation(params.allocation),
      bounded_allocator(params.model.effectiveness, params.weights, params.allocation,
                        rotor_effectiveness, params.bounded),
      trim_axes(tiltTrimAxes(params.allocation)) {}

void TeamController::setGains(const TeamControllerGains& gains) noexcept {
    params_.position = gains.position.params;
    params_.reference = gains.reference;
    params_.attitude = gains.attitude.params;
    params_.bounded = gains.bounded;
    params_.shaper = gains.shaper;
    position_loop_.setGains(gains.position);
    attitude_loop_.setGains(gains.attitude);
    if (gains.weights != params_.weights) {
        params_.weights = gains.weights;
        params_.allocation = gains.allocation;
        const RotorsOut out = bounded_.rotorsOut();
        bounded_ = gains.bounded_allocator;  // a copy: everything was computed off this thread
        bounded_.setRotorsOut(out);          // the health of the rotors is not a gain
        trim_axes_ = gains.trim_axes;
    }
    bounded_.setParams(gains.bounded);
    shaper_.setParams(gains.shaper);
}

Mat3 levelTakeoffAttitude(const Mat3& ground_attitude, unsigned channel_axes) noexcept {
    const Vec3 rpy = rollPitchYawFromRotation(ground_attitude);
    // Roll tilts the thrust axis along body y, pitch along body x.
    const double roll = (channel_axes & 0b010u) ? rpy.x() : 0.0;
    const double pitch = (channel_axes & 0b001u) ? rpy.y() : 0.0;
    return rotationFromRollPitchYaw(roll, pitch, rpy.z());
}

void TeamController::resetForTakeoff(const Vec3& position, const Vec3& angular_velocity,
                                     const Mat3& ground_attitude) noexcept {
    position_loop_.reset(position, levelTakeoffAttitude(ground_attitude, lateralChannelAxes()));
    blind_ = false;
    attitude_loop_.reset(angular_velocity);
    bounded_.reset();
    shaper_reset_ = true;
    applied_force_sum_.setZero();
    applied_force_count_ = 0;
    deficit_sum_.setZero();
    deficit_count_ = 0;
    trim_.setZero();
    trim_rotation_.setIdentity();
    takeoff_height_ = position.z();
    lifted_off_ = false;
}

void TeamController::updateTrim() noexcept {
    Vec3 deficit = deficit_count_ > 0 ? Vec3(deficit_sum_ / deficit_count_) : Vec3::Zero();
    // Only the body-lateral axes no pure force reaches (body x on the paper's
    // pair): where there is a force channel the deficit is a saturation, and
    // trimming it adds lag to the tilt path the channel's loop falls back on
    // (docs/robustness.md, cause 6).
    for (int axis = 0; axis < 2; ++axis) {
        if (!(trim_axes_ & (1u << axis))) deficit(axis) = 0.0;
    }
    deficit_sum_.setZero();
    deficit_count_ = 0;
    const double rate = params_.reference.tilt_trim_rate;
    const double f = position_.force.norm();
    if (!(rate > 0.0) || !(f > params_.reference.min_force) || !deficit.allFinite()) return;
    // At the tilt limit (or with no usable f_d) R_d cannot lie along f_d by
    // design, and the deficit that leaves is not a held attitude error: the
    // trim holds, so that it never takes R_d past max_tilt's intent.
    if (setpoint_.tilt_limited || setpoint_.degenerate || setpoint_.fault) return;
    // A body-x force F is a tilt of the thrust axis about body y by F / |f|;
    // a body-y force one about body x by -F / |f| (R_y(a) e3 = (sin a, 0, cos a)).
    const Vec3 rho(-deficit.y() / f, deficit.x() / f, 0.0);
    trim_ += params_.position.dt * rate * rho;
    const double n = trim_.norm();
    if (n > kMaxTiltTrim) trim_ *= kMaxTiltTrim / n;
    const double a = trim_.norm();
    trim_rotation_ = a > 0.0 ? Mat3(Eigen::AngleAxisd(a, trim_ / a)) : Mat3::Identity();
}

void TeamController::positionStep(const TeamPositionInput& input) noexcept {
    // What the position loop tracks: the reference, shaped when it steps.
    if (shaper_reset_) shaper_.reset(input.reference);
    shaper_reset_ = false;
    const ReferenceSample ref = shaper_.step(input.reference);
    const Vec3 applied_sum = applied_force_sum_;
    const int applied_count = applied_force_count_;
    applied_force_sum_.setZero();
    applied_force_count_ = 0;

    if (input.mocap_fresh) {
        if (blind_) {
            position_loop_.resync(input.measured_position, blind_velocity_);
            deficit_sum_.setZero();  // recorded before the fixes came back
            deficit_count_ = 0;
        }
        blind_ = false;
        PositionLoopInput in;
        in.measured_position = input.measured_position;
        in.reference = positionReference(ref);
        in.output_saturated = input.output_saturated;
        in.applied_force = applied_force_world_;
        if (params_.position.predict_with_applied_force && applied_count > 0) {
            // The ESO's input over the period just ended is held (zero-order)
            // in its prediction: the mean of the 1 kHz applied force is the
            // held value with the same velocity change.
            in.applied_force = applied_sum / applied_count;
            in.applied_force_valid = true;
        }
        position_ = position_loop_.step(in);
        updateTrim();
        if (!lifted_off_ && input.measured_position.z() > takeoff_height_ + kLiftoffHeight) {
            lifted_off_ = true;
            attitude_loop_.liftedOff();
        }
    } else {
        deficit_sum_.setZero();  // held: nothing to learn from an open loop
        deficit_count_ = 0;
        if (!blind_) blind_velocity_ = position_.velocity_estimate;
        blind_ = true;
        // The ESO's own model (eq. 9) through the open loop: level with no
        // horizontal force, so the disturbance estimate accelerates the team
        // sideways; vertically the descent's acceleration.
        const Vec3& q3 = position_.disturbance_estimate;
        blind_velocity_ +=
            params_.position.dt * Vec3(q3.x(), q3.y(), -input.open_loop_descent_acceleration);
        // f_d = m (g - a) z_I - m q3-hat with the last q3-hat: level, and
        // only the vertical part (no position to correct sideways).
        const double m = params_.model.mass, g = params_.position.gravity;
        position_.force = Vec3(0, 0, m * (g - input.open_loop_descent_acceleration)) -
                          m * position_.disturbance_estimate;
        position_.force.x() = 0.0;
        position_.force.y() = 0.0;
        position_.force_rate = Vec3::Zero();
        position_.force_acceleration = Vec3::Zero();
    }

    AttitudeReferenceInput ar;
    ar.force = position_.force;
    ar.force_rate = position_.force_rate;
    ar.force_acceleration = position_.force_acceleration;
    ar.yaw = ref.yaw;
    ar.yaw_rate = ref.yaw_rate;
    setpoint_ = attitudeSetpoint(params_.reference, ar);  // eq. 15
}

void TeamController::holdLevel(double yaw) noexcept {
    applied_force_sum_.setZero();  // on the ground: nothing for the ESO to predict with
    applied_force_count_ = 0;
    deficit_sum_.setZero();
    deficit_count_ = 0;
    setpoint_ = AttitudeSetpoint{};
    setpoint_.rotation = rotationFromRollPitchYaw(0, 0, yaw);
}

void TeamController::attitudeStep(const Mat3& rotation, const Vec3& angular_velocity) noexcept {
    AttitudeLoopInput in;
    in.rotation = rotation;
    in.angular_velocity = angular_velocity;
    // R_d trimmed in its own frame; Omega_d and its rate in the trimmed frame.
    in.rotation_desired = setpoint_.rotation * trim_rotation_;
    in.angular_velocity_desired = trim_rotation_.transpose() * setpoint_.angular_velocity;
    in.angular_acceleration_desired = trim_rotation_.transpose() * setpoint_.angular_acceleration;
    in.applied_torque = applied_torque_;
    attitude_ = attitude_loop_.step(in);  // eq. 19
    // Section 3.2: f = R^T f_d; eq. 27: u = K [f; tau].
    wrench_.head<3>() = bodyForce(rotation, position_.force);
    wrench_.tail<3>() = attitude_.torque;
    demanded_body_force_ = wrench_.head<3>();
    if (params_.allocator == AllocatorKind::kBounded) {
        const BoundedAllocationOutput& a = bounded_.allocate(wrench_);
        u_ = a.u;
        allocation_saturated_ = a.saturated;
    } else {
        allocate(params_.allocation, wrench_, u_);
    }
}

void TeamController::groundStep(bool armed, const Vec4& idle_input) noexcept {
    u_.setZero();
    wrench_.setZero();
    allocation_saturated_ = false;
    if (armed) {
        for (int i = 0; i < params_.model.vehicle_count; ++i) u_.segment<4>(4 * i) = idle_input;
    }
}

void TeamController::recordApplied(const InputVector& applied, const Mat3& rotation) noexcept {
    const Wrench produced = params_.model.effectiveness * applied;
    applied_torque_ = produced.tail<3>();
    deficit_sum_ += demanded_body_force_ - produced.head<3>();
    ++deficit_count_;
    applied_force_world_ = rotation * produced.head<3>();
    applied_force_sum_ += applied_force_world_;
    ++applied_force_count_;
}

}  // namespace rigidlift::control
