#include "firmware/leader.hpp"

#include <algorithm>
#include <cmath>

#include "base/time.hpp"

namespace rigidlift::firmware {
namespace {

using control::Vec3;
using control::Vec4;

link::Mode wireMode(Mode m) {
    return static_cast<link::Mode>(static_cast<std::uint8_t>(m));
}

Vec3 fromWire(const link::Vec3Wire& v) {
    return Vec3(v[0], v[1], v[2]);
}
link::Vec3Wire toWire(const Vec3& v) {
    return {v.x(), v.y(), v.z()};
}

// A command cannot be lost to the 100 Hz slot: the most safety-relevant wins
// when two arrive between slots.
int priority(GroundCommandKind k) {
    switch (k) {
        case GroundCommandKind::kKill:
            return 5;
        case GroundCommandKind::kLand:
            return 4;
        case GroundCommandKind::kDisarm:
            return 3;
        case GroundCommandKind::kTakeoff:
            return 2;
        case GroundCommandKind::kArm:
            return 1;
        case GroundCommandKind::kNone:
            return 0;
    }
    return 0;
}

// The motion-capture acceleration observers' bandwidth (any positive value
// when accel_filter_w0 = 0 turns them off: they are then never run).
double accelFilterBandwidth(const BoardConfig& config) {
    return config.gains.accel_filter_w0 > 0 ? config.gains.accel_filter_w0 : 1.0;
}

}  // namespace

LeaderCore::LeaderCore(const BoardConfig& config, const VehicleIo& io)
    : config_(config),
      io_(io),
      setup_(makeControlSetup(config)),
      team_hash_(link::teamFileHash(config.text)),
      own_id_(config.vehicles[config.leader_index].id),
      own_index_(config.leader_index),
      stamp_(static_cast<std::uint16_t>(own_id_), team_hash_),
      position_loop_(setup_.position),
      kinematic_(accelFilterBandwidth(config), 1.0 / kSlowRateHz),
      accel_match_(config.gains.accel_match > 0.5),
      matched_(accelFilterBandwidth(config), 1.0 / kSlowRateHz),
      estimator_(setup_.estimator),
      attitude_loop_(setup_.attitude),
      own_mixer_(setup_.mixer),
      shaper_(setup_.shaper),
      bounded_(setup_.model.effectiveness, allocationWeights(config), setup_.allocation,
               own_mixer_.effectiveness(), setup_.bounded),
      ground_rx_(link::ReceiverConfig{link::kGroundStationId, team_hash_}) {
    for (int i = 0; i < config.vehicle_count; ++i) {
        if (i == own_index_) continue;
        FollowerLink& f = followers_[follower_count_];
        f.id = config.vehicles[i].id;
        f.team_index = i;
        follower_rx_[follower_count_] =
            link::LinkReceiver(link::ReceiverConfig{static_cast<std::uint16_t>(f.id), team_hash_});
        ++follower_count_;
    }
}

void LeaderCore::tick() noexcept {
    const hal::Nanoseconds now = io_.clock->now();
    const bool slow_slot_0 = base::inSlowSlot(status_.ticks, 0);
    const bool slow_slot_5 = base::inSlowSlot(status_.ticks, 5);
    receiveLinks(now);
    estimateAttitude();
    if (slow_slot_0) updateModeAndPosition(now);
    attitudeAndAllocation();
    actuate(now);
    if (slow_slot_5) sendTelemetry(now);
    ++status_.ticks;
}

void LeaderCore::requestCommand(GroundCommandKind command) noexcept {
    if (priority(command) >= priority(pending_command_)) pending_command_ = command;
}

void LeaderCore::receiveLinks(hal::Nanoseconds now) noexcept {
    if (io_.ground != nullptr) {
        link::drain(*io_.ground, ground_rx_, buffer_, now, [&](const link::DecodeResult& d) {
            if (const auto* g = d.get<link::GroundToLeader>()) {
                ground_ = *g;
                if (g->mocap_valid) {
                    new_mocap_ = true;
                    mocap_ever_ = true;
                    // Age on our own clock: time since receipt plus the age the
                    // ground station measured on its clock (a duration, so the
                    // unsynchronised clocks do not matter).
                    mocap_received_ = now - g->mocap_age;
                    status_.position = fromWire(g->mocap_position);
                }
            } else if (const auto* c = d.get<link::GroundCommand>()) {
                // The ground station repeats commands; a sequence number runs once.
                if (!command_seen_ || c->command_sequence != last_command_sequence_) {
                    command_seen_ = true;
                    last_command_sequence_ = c->command_sequence;
                    requestCommand(c->command);
                }
            }
        });
    }
    for (int k = 0; k < follower_count_; ++k) {
        if (io_.peers[k] == nullptr) continue;
        link::drain(*io_.peers[k], follower_rx_[k], buffer_, now, [&](const link::DecodeResult& d) {
            if (const auto* h = d.get<link::FollowerHealth>()) {
                followers_[k].health = *h;
                followers_[k].heard = true;
            }
        });
    }
    // Judged by our own clock: how long since each follower was last heard.
    bool ok = true;
    bool follower_saturated = false;
    for (int k = 0; k < follower_count_; ++k) {
        const FollowerLink& f = followers_[k];
        const bool alive =
            f.heard && !follower_rx_[k].stale(link::MessageType::kFollowerHealth, now,
                                              hal::toNanoseconds(config_.timeouts.follower));
        ok = ok && alive && f.health.protocol_version == link::kProtocolVersion &&
             f.health.imu_healthy;
        follower_saturated = follower_saturated || (alive && f.health.mixer_saturated);
    }
    status_.followers_ok = ok;
    status_.mocap_fresh =
        mocap_ever_ && now - mocap_received_ <= hal::toNanoseconds(config_.timeouts.mocap);
    status_.any_saturated =
        status_.own_saturated || follower_saturated || status_.allocation_saturated;
}

void LeaderCore::estimateAttitude() noexcept {
    hal::ImuSample sample;
    const bool fresh = io_.imu->read(sample);
    if (fresh) {
        double dt = 1.0 / kFastRateHz;
        if (imu_ever_) dt = std::clamp(base::toSeconds(sample.time - imu_.time), 1e-5, 0.05);
        if (!imu_ever_ && mocap_ever_) {
            // Start from the accelerometer's gravity direction (the team rests
            // level-ish) and the mocap yaw, so the estimator converges in a
            // fraction of a second. Averaged over the first kInitialAccelSamples
            // samples: one sample's noise (about 6 mg, i.e. 6 mrad of tilt, for
            // the BMI160 at 1 kHz) would otherwise be the initial tilt error,
            // which the estimator then takes about 1/estimator_kp seconds to
            // shed, some of it after the take-off.
            initial_accel_sum_ += sample.accel;
            if (++initial_accel_count_ >= kInitialAccelSamples) {
                const Vec3 up = setup_.model.rotations[own_index_] *
                                (initial_accel_sum_ / initial_accel_count_);  // system body axes
                const double roll = std::atan2(up.y(), up.z());
                const double pitch = std::atan2(-up.x(), std::hypot(up.y(), up.z()));
                estimator_.reset(control::rotationFromRollPitchYaw(roll, pitch, ground_.mocap_yaw));
                imu_ever_ = true;
            }
        }
        if (imu_ever_) {
            control::AttitudeEstimatorInput in;
            in.gyro = sample.gyro;
            in.specific_force = sample.accel;
            if (accel_match_) {
                // The accelerometer in the world frame, by the estimate before
                // this step, summed over the slot for the matched filter below.
                accel_world_sum_ += estimate_.leader_rotation * sample.accel;
                ++accel_world_count_;
            }
            if (matched_valid_) {
                // Delay-matched: the accelerometer through the same filter as
                // the motion-capture acceleration it is compared with, turned
                // back into the leader frame by the current estimate.
                in.specific_force = estimate_.leader_rotation.transpose() * matched_force_world_;
            }
            in.dt = dt;
            in.mocap_valid = new_mocap_;
            in.mocap_yaw = ground_.mocap_yaw;
            in.inertial_acceleration = inertial_acceleration_;
            estimate_ = estimator_.step(in);
            new_mocap_ = false;
        }
        imu_ = sample;
        ticks_without_imu_ = 0;
    } else {
        ++ticks_without_imu_;
    }
    status_.imu_healthy =
        imu_ever_ && ticks_without_imu_ <= imuTickLimit(config_.timeouts.imu) && !estimate_.fault;
    status_.estimator_converged = imu_ever_ && estimate_.converged;
    status_.rotation = estimate_.rotation;
}

void LeaderCore::updateMatchedForce(bool started, bool airborne) noexcept {
    // The slot's mean world-frame accelerometer reading less gravity: what the
    // accelerometer says the acceleration of C was.
    const Vec3 gravity(0.0, 0.0, config_.team.gravity);
    const Vec3 measured = accel_world_count_ > 0
                              ? Vec3(accel_world_sum_ / accel_world_count_ - gravity)
                              : Vec3::Zero();
    accel_world_sum_.setZero();
    accel_world_count_ = 0;
    if (!started) {
        matched_.reset(Vec3::Zero());
    } else {
        // The same observer as kinematic_, fed the accelerometer as its model
        // input and a position held at zero: its disturbance is then -H(s)
        // times that input, H(s) = w^3 / (s + w)^3 being exactly the lag the
        // motion-capture acceleration (kinematic_'s disturbance) carries.
        matched_.predict(measured);
    }
    matched_.correct(Vec3::Zero());
    matched_force_world_ = gravity - matched_.disturbance();
    // On the ground the raw accelerometer reads gravity alone: compared unfiltered.
    matched_valid_ = airborne;
}

control::ReferenceSample LeaderCore::descentReference(hal::Nanoseconds now) const noexcept {
    // Straight down from where the descent began, at land_speed, to the ground
    // height measured at arming; yaw held.
    control::ReferenceSample ref;
    const double elapsed = base::toSeconds(now - descent_started_);
    const double speed = config_.timeouts.land_speed;
    const double z = descent_start_.z() - speed * elapsed;
    ref.position = Vec3(descent_start_.x(), descent_start_.y(), std::max(z, ground_height_));
    if (z > ground_height_) ref.velocity.z() = -speed;
    ref.yaw = status_.reference.yaw;
    return ref;
}

void LeaderCore::enterMode(Mode next, hal::Nanoseconds now) noexcept {
    const Mode previous = status_.mode;
    status_.mode = next;
    switch (next) {
        case Mode::kArmed:
            ground_height_ = status_.position.z();
            kill_latched_ = false;
            break;
        case Mode::kFlying:
            position_loop_.reset(status_.position);
            attitude_loop_.reset(estimate_.angular_velocity);
            bounded_.reset();
            shaper_reset_ = true;
            break;
        case Mode::kLanding:
        case Mode::kFailsafe:
            if (previous != Mode::kLanding && previous != Mode::kFailsafe) {
                descent_start_ = status_.position;
                descent_started_ = now;
            }
            low_since_ = -1;
            break;
        case Mode::kDisarmed:
            break;
    }
}

void LeaderCore::updateModeAndPosition(hal::Nanoseconds now) noexcept {
    // Landed: the descent reference has reached the ground and the measured
    // height stayed within 5 cm of it, slowly, for 1 s. Without motion
    // capture: once the open-loop descent has had time to reach the ground.
    bool low = false;
    if (status_.mode == Mode::kLanding || status_.mode == Mode::kFailsafe) {
        const control::ReferenceSample ref = descentReference(now);
        const double height = status_.position.z() - ground_height_;
        if (status_.mocap_fresh) {
            low = ref.velocity.z() == 0.0 && height < 0.05 &&
                  std::abs(position_.velocity_estimate.z()) < 0.1;
        } else {
            const double elapsed = base::toSeconds(now - descent_started_);
            const double fall = descent_start_.z() - ground_height_;
            low = elapsed > fall / config_.timeouts.land_speed + 3.0;
        }
    }
    // The acceleration of C from motion capture alone (no model, no attitude).
    if (config_.gains.accel_filter_w0 > 0 && status_.mocap_fresh) {
        const bool started = kinematic_started_;
        if (!started) {
            kinematic_.reset(status_.position);
            kinematic_started_ = true;
        } else {
            kinematic_.predict(Vec3::Zero());
        }
        kinematic_.correct(status_.position);
        // While it rests on the ground the team cannot accelerate.
        const bool airborne = airborneMode(status_.mode);
        inertial_acceleration_ = airborne ? kinematic_.disturbance() : Vec3::Zero();
        if (accel_match_) updateMatchedForce(started, airborne);
    } else {
        inertial_acceleration_ = Vec3::Zero();
        matched_valid_ = false;
    }

    if (low && low_since_ < 0) low_since_ = now;
    if (!low) low_since_ = -1;
    status_.landed = low_since_ >= 0 && now - low_since_ >= hal::toNanoseconds(1.0);

    ModeConditions c;
    c.imu_healthy = status_.imu_healthy;
    c.mocap_fresh = status_.mocap_fresh;
    c.estimator_converged = status_.estimator_converged;
    c.followers_ok = status_.followers_ok;
    c.landed = status_.landed;
    const GroundCommandKind command = pending_command_;
    pending_command_ = GroundCommandKind::kNone;
    status_.failures = status_.mode == Mode::kDisarmed || status_.mode == Mode::kArmed
                           ? preArmFailures(c)
                           : inFlightFailures(c);
    const Mode next = nextMode(status_.mode, c, command);
    if (command == GroundCommandKind::kKill) kill_latched_ = true;
    if (next != status_.mode) enterMode(next, now);

    if (!airborneMode(status_.mode)) {
        setpoint_ = control::AttitudeSetpoint{};
        setpoint_.rotation = control::rotationFromRollPitchYaw(0, 0, ground_.mocap_yaw);
        status_.force = Vec3::Zero();
        return;
    }

    control::ReferenceSample ref;
    if (status_.mode == Mode::kFlying) {
        ref.position = fromWire(ground_.ref_position);
        ref.velocity = fromWire(ground_.ref_velocity);
        ref.acceleration = fromWire(ground_.ref_acceleration);
        ref.jerk = fromWire(ground_.ref_jerk);
        ref.yaw = ground_.ref_yaw;
        ref.yaw_rate = ground_.ref_yaw_rate;
    } else {
        ref = descentReference(now);
    }
    status_.reference = ref;
    // What the position loop tracks: the reference, shaped when it steps (the
    // status keeps the ground's, so errors are against what was asked).
    if (shaper_reset_) shaper_.reset(ref);
    shaper_reset_ = false;
    ref = shaper_.step(ref);

    if (status_.mocap_fresh) {
        control::PositionLoopInput in;
        in.measured_position = status_.position;
        in.reference.position = ref.position;
        in.reference.velocity = ref.velocity;
        in.reference.acceleration = ref.acceleration;
        in.reference.jerk = ref.jerk;
        in.reference.yaw = ref.yaw;
        in.reference.yaw_rate = ref.yaw_rate;
        in.output_saturated = status_.any_saturated;
        in.applied_force = applied_force_world_;
        position_ = position_loop_.step(in);
    } else {
        // Failsafe without motion capture: hold level, and descend open loop
        // with the ESO's last disturbance estimate frozen: accelerate down at
        // 0.5 m/s^2 until land_speed is reached, then hover-thrust.
        const double m = setup_.model.mass, g = config_.team.gravity;
        const double elapsed = base::toSeconds(now - descent_started_);
        const double accel = elapsed < config_.timeouts.land_speed / 0.5 ? 0.5 : 0.0;
        position_.force = Vec3(0, 0, m * (g - accel)) - m * position_.disturbance_estimate;
        position_.force.x() = 0.0;
        position_.force.y() = 0.0;
        position_.force_rate = Vec3::Zero();
        position_.force_acceleration = Vec3::Zero();
    }
    status_.force = position_.force;
    status_.velocity = position_.velocity_estimate;

    control::AttitudeReferenceInput ar;
    ar.force = position_.force;
    ar.force_rate = position_.force_rate;
    ar.force_acceleration = position_.force_acceleration;
    ar.yaw = ref.yaw;
    ar.yaw_rate = ref.yaw_rate;
    setpoint_ = control::attitudeSetpoint(setup_.reference, ar);
}

control::Vec4 LeaderCore::idleInput() const noexcept {
    // Armed on the ground: every rotor at idle_command, no torque.
    return Vec4(control::kRotors * rotorThrustAt(config_, config_.rotors.idle_command), 0, 0, 0);
}

void LeaderCore::attitudeAndAllocation() noexcept {
    control::InputVector& u = status_.u;
    if (airborneMode(status_.mode)) {
        control::AttitudeLoopInput in;
        in.rotation = estimate_.rotation;
        in.angular_velocity = estimate_.angular_velocity;
        in.rotation_desired = setpoint_.rotation;
        in.angular_velocity_desired = setpoint_.angular_velocity;
        in.angular_acceleration_desired = setpoint_.angular_acceleration;
        in.applied_torque = applied_torque_;
        attitude_ = attitude_loop_.step(in);
        // Section 3.2: f = R^T f_d; eq. 27: u = K [f; tau].
        status_.wrench.head<3>() = control::bodyForce(estimate_.rotation, position_.force);
        status_.wrench.tail<3>() = attitude_.torque;
        if (config_.allocator == AllocatorKind::kBounded) {
            const control::BoundedAllocationOutput& a = bounded_.allocate(status_.wrench);
            u = a.u;
            status_.allocation_saturated = a.saturated;
        } else {
            control::allocate(setup_.allocation, status_.wrench, u);
        }
    } else {
        u.setZero();
        status_.wrench.setZero();
        status_.allocation_saturated = false;
        if (status_.mode == Mode::kArmed) {
            for (int i = 0; i < config_.vehicle_count; ++i) u.segment<4>(4 * i) = idleInput();
        }
    }
}

void LeaderCore::actuate(hal::Nanoseconds now) noexcept {
    const bool enabled = motorsEnabled(status_.mode);
    own_mix_ = own_mixer_.step(control::MixerInput{status_.u.segment<4>(4 * own_index_)});
    hal::RotorCommands commands{};
    for (int k = 0; k < hal::kRotorsPerVehicle; ++k)
        commands[k] = enabled ? own_mix_.command(k) : 0.0;
    io_.motors->write(commands, enabled);
    status_.own_saturated = enabled && own_mix_.saturated;

    // What the team actually produces, as far as the leader knows: its own
    // achieved input and the followers' commanded ones. Fed back to the
    // disturbance observer (eq. 16 needs the applied tau) and the ESO.
    control::InputVector applied = status_.u;
    applied.segment<4>(4 * own_index_) = own_mix_.achieved;
    const control::Wrench produced = setup_.model.effectiveness * applied;
    applied_torque_ = produced.tail<3>();
    applied_force_world_ = estimate_.rotation * produced.head<3>();

    for (int k = 0; k < follower_count_; ++k) {
        if (io_.peers[k] == nullptr) continue;
        link::FollowerCommand cmd;
        cmd.target_id = static_cast<std::uint16_t>(followers_[k].id);
        const Vec4 ui = status_.u.segment<4>(4 * followers_[k].team_index);
        for (int j = 0; j < 4; ++j) cmd.u[j] = ui(j);
        cmd.leader_mode = wireMode(status_.mode);
        cmd.motors_enabled = enabled;
        cmd.kill = kill_latched_ && status_.mode == Mode::kDisarmed;
        const std::size_t size =
            link::encode(cmd, stamp_.next(link::MessageType::kFollowerCommand, now), buffer_);
        if (size > 0) io_.peers[k]->send(std::span<const std::uint8_t>(buffer_.data(), size));
    }
}

void LeaderCore::sendTelemetry(hal::Nanoseconds now) noexcept {
    if (io_.ground == nullptr) return;
    link::Telemetry t;
    t.mode = wireMode(status_.mode);
    t.position = toWire(status_.position);
    t.velocity = toWire(status_.velocity);
    t.attitude = toWire(control::rollPitchYawFromRotation(status_.rotation));
    t.position_error = toWire(status_.position - status_.reference.position);
    t.follower_count = static_cast<std::uint8_t>(follower_count_);
    for (int k = 0; k < follower_count_; ++k) {
        link::FollowerLinkStatus& s = t.followers[k];
        s.id = static_cast<std::uint16_t>(followers_[k].id);
        const hal::Nanoseconds age = follower_rx_[k].age(link::MessageType::kFollowerHealth, now);
        s.alive = followers_[k].heard && age <= hal::toNanoseconds(config_.timeouts.follower);
        s.last_heard_age_ms = followers_[k].heard
                                  ? static_cast<std::uint32_t>(
                                        std::min<hal::Nanoseconds>(age / 1'000'000, 0xFFFFFFFEll))
                                  : link::kNeverHeardMs;
    }
    const link::LinkCounters& g = ground_rx_.counters();
    t.links.accepted = g.accepted;
    t.links.duplicates = g.duplicates;
    t.links.out_of_order = g.out_of_order;
    t.links.foreign = g.foreign;
    t.links.malformed = g.malformed;
    t.links.lost = g.lost;
    t.timing = loop_timing_;
    t.timing.tick_count = status_.ticks;
    const std::size_t size =
        link::encode(t, stamp_.next(link::MessageType::kTelemetry, now), buffer_);
    if (size > 0) io_.ground->send(std::span<const std::uint8_t>(buffer_.data(), size));
}

}  // namespace rigidlift::firmware
