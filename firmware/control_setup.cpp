#include "firmware/control_setup.hpp"

namespace rigidlift::firmware {

ControlSetup makeControlSetup(const BoardConfig& config) {
    ControlSetup s;
    s.model = control::buildTeamModel(config.team);
    s.allocation = control::computeAllocation(s.model.effectiveness, allocationWeights(config),
                                              s.model.vehicle_count, config.allocation);
    const ControlGains& g = config.gains;

    s.position.mass = s.model.mass;
    s.position.gravity = config.team.gravity;
    s.position.dt = 1.0 / kSlowRateHz;
    s.position.w0 = g.w0;
    s.position.kp = g.kp;
    s.position.ki = g.ki;
    s.position.kd = g.kd;
    s.position.integral_limit = g.integral_limit;
    s.position.disturbance_limit = g.disturbance_limit;
    s.position.max_force = g.max_force;

    s.reference.max_tilt = g.max_tilt;
    // Below 5 % of the team's weight f_d has no usable direction (eq. 15 divides by it).
    s.reference.min_force = 0.05 * s.model.mass * config.team.gravity;

    s.attitude.inertia = s.model.inertia;
    s.attitude.k_r = g.k_r;
    s.attitude.k_omega = g.k_omega;
    s.attitude.gamma = g.gamma;
    s.attitude.dt = 1.0 / kFastRateHz;

    s.estimator.leader_mounting = s.model.rotations[config.leader_index];
    s.estimator.gravity = config.team.gravity;
    s.estimator.k_acc = g.estimator_kp;
    s.estimator.k_acc_bias = g.estimator_ki;
    s.estimator.k_yaw = g.estimator_kp;
    s.estimator.k_yaw_bias = g.estimator_ki;
    s.estimator.accel_reject_threshold = g.accel_rejection;
    s.estimator.yaw_timeout = config.timeouts.mocap;

    s.mixer = makeMixerParams(config);
    s.bounded.min_rotor_thrust = g.min_rotor_thrust;
    s.bounded.max_rotor_thrust = config.team.max_thrust / control::kRotors;
    s.shaper.bandwidth = g.reference_bandwidth;
    s.shaper.dt = 1.0 / kSlowRateHz;
    return s;
}

control::MixerParams makeMixerParams(const BoardConfig& config) {
    control::MixerParams m;
    const RotorLayout& r = config.rotors;
    m.max_thrust = config.team.max_thrust;
    m.arm_length = r.arm_length;
    m.yaw_moment_per_thrust = r.yaw_moment_per_thrust;
    m.thrust_model_factor = r.thrust_model_factor;
    for (int k = 0; k < control::kRotors; ++k) {
        m.rotor_angle[k] = r.rotor_azimuth(k);
        m.rotor_spin[k] = r.rotor_spin(k) > 0 ? 1 : -1;
    }
    m.exact_when_feasible = config.allocator == AllocatorKind::kBounded;
    return m;
}

}  // namespace rigidlift::firmware
