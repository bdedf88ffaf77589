#include "firmware/config/role_params.hpp"

#include <cmath>
#include <string>

#include "base/rates.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/link_protocol.hpp"

namespace rigidlift::firmware {

std::int64_t imuTickLimit(double imu_timeout_s) noexcept {
    return static_cast<std::int64_t>(imu_timeout_s * base::kFastRateHz + 0.5);
}

TeamIdentity makeTeamIdentity(const BoardConfig& config) {
    TeamIdentity t;
    t.team_hash = link::teamFileHash(config.text);
    t.vehicle_count = config.vehicle_count;
    t.leader_index = config.leader_index;
    for (int i = 0; i < config.vehicle_count; ++i) t.ids[i] = config.vehicles[i].id;
    return t;
}

control::TeamControllerParams makeTeamControllerParams(const BoardConfig& config) {
    control::TeamControllerParams s;
    s.model = control::buildTeamModel(config.team);
    s.weights = allocationWeights(config);
    s.allocation = control::computeAllocation(s.model.effectiveness, s.weights,
                                              s.model.vehicle_count, config.allocation);
    s.allocator = config.allocator;
    const ControlGains& g = config.gains;

    s.position.mass = s.model.mass;
    s.position.gravity = config.team.gravity;
    s.position.dt = 1.0 / base::kSlowRateHz;
    s.position.w0 = g.w0;
    s.position.kp = g.kp;
    s.position.ki = g.ki;
    s.position.kd = g.kd;
    s.position.integral_limit = g.integral_limit;
    s.position.disturbance_limit = g.disturbance_limit;
    s.position.max_force = g.max_force;
    s.position.predict_with_applied_force = g.eso_applied_force > 0.5;
    s.position.ground_tilt_limit = g.ground_tilt_limit;

    s.reference.max_tilt = g.max_tilt;
    s.reference.tilt_trim_rate = g.tilt_trim_rate;
    // Below 5 % of the team's weight f_d has no usable direction (eq. 15 divides by it).
    s.reference.min_force = 0.05 * s.model.mass * config.team.gravity;

    s.attitude.inertia = s.model.inertia;
    s.attitude.k_r = g.k_r;
    s.attitude.k_omega = g.k_omega;
    s.attitude.axis_scale = g.attitude_axis_scale;
    s.attitude.gamma = g.gamma;
    s.attitude.takeoff_gamma = g.takeoff_gamma;
    s.attitude.takeoff_time = g.takeoff_gamma_time;
    s.attitude.dt = 1.0 / base::kFastRateHz;

    s.bounded.min_rotor_thrust = g.min_rotor_thrust;
    s.bounded.max_rotor_thrust = config.team.max_thrust / control::kRotors;
    s.shaper.bandwidth = g.reference_bandwidth;
    s.shaper.dt = 1.0 / base::kSlowRateHz;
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

LeaderParams makeLeaderParams(const BoardConfig& config) {
    LeaderParams p;
    p.team = makeTeamIdentity(config);
    p.control = makeTeamControllerParams(config);
    p.mixer = makeMixerParams(config);
    const ControlGains& g = config.gains;

    LeaderEstimationParams& e = p.estimation;
    e.mounting = p.control.model.rotations[config.leader_index];
    e.estimator.leader_mounting = e.mounting;
    e.estimator.gravity = config.team.gravity;
    e.estimator.k_acc = g.estimator_kp;
    e.estimator.k_acc_bias = g.estimator_ki;
    e.estimator.k_yaw = g.estimator_kp;
    e.estimator.k_yaw_bias = g.estimator_ki;
    e.estimator.accel_reject_threshold = g.accel_rejection;
    e.estimator.yaw_timeout = config.timeouts.mocap;
    e.gravity = config.team.gravity;
    e.accel_filter_w0 = g.accel_filter_w0;
    e.accel_match = g.accel_match;
    e.imu_tick_limit = imuTickLimit(config.timeouts.imu);

    p.supervisor.land_speed = config.timeouts.land_speed;
    p.tunables = makeLeaderTunables(p, config);
    return p;
}

FollowerTunables makeFollowerTunables(const BoardConfig& config) {
    FollowerTunables t;
    t.machine.command_timeout = hal::toNanoseconds(config.timeouts.command);
    t.machine.command_hold = config.timeouts.command_hold;
    t.idle_command = config.rotors.idle_command;
    return t;
}

LeaderTunables makeLeaderTunables(const LeaderParams& boot, const BoardConfig& config) {
    LeaderTunables t;
    t.control =
        control::TeamControllerGains(boot.control, control::Mixer(boot.mixer).effectiveness());
    t.estimation = LeaderEstimationGains(boot.estimation);
    t.supervisor = boot.supervisor;
    t.mocap_timeout = hal::toNanoseconds(config.timeouts.mocap);
    t.follower_timeout = hal::toNanoseconds(config.timeouts.follower);
    t.idle_input = control::Vec4(
        control::kRotors * rotorThrustAt(config, config.rotors.idle_command), 0, 0, 0);
    t.attitude_log_every =
        static_cast<std::uint32_t>(std::lround(1000.0 / config.log.attitude_rate));
    t.followers = makeFollowerTunables(config);
    t.followers.revision = t.revision;
    return t;
}

FollowerParams makeFollowerParams(const BoardConfig& config, int vehicle_id) {
    FollowerParams p;
    p.team = makeTeamIdentity(config);
    p.own_id = vehicle_id;
    p.mixer = makeMixerParams(config);
    p.imu_tick_limit = imuTickLimit(config.timeouts.imu);
    // The standby lane's vehicle (leader.cpp, standbyMounting): the first
    // follower in file order.
    for (int i = 0; i < config.vehicle_count; ++i) {
        if (i == config.leader_index) continue;
        p.streams_inertial = config.vehicles[i].id == vehicle_id;
        break;
    }
    p.tunables = makeFollowerTunables(config);
    return p;
}

VehicleParams makeVehicleParams(const BoardConfig& config, int vehicle_id) {
    const VehicleEntry* me = config.findVehicle(vehicle_id);
    if (me == nullptr) {
        throw ConfigError(config.file, "vehicle",
                          "no vehicle with id " + std::to_string(vehicle_id) + " in the team file");
    }
    VehicleParams v;
    v.id = vehicle_id;
    v.role = me->role;
    if (v.role == Role::kLeader) {
        v.leader = makeLeaderParams(config);
    } else {
        v.follower = makeFollowerParams(config, vehicle_id);
    }
    return v;
}

void setCredentials(VehicleParams& v, const link::Credentials& credentials) {
    v.leader.team.credentials = credentials;
    v.follower.team.credentials = credentials;
}

}  // namespace rigidlift::firmware
