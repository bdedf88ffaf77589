#include "firmware/leader.hpp"

#include <algorithm>
#include <limits>

#include "base/rates.hpp"
#include "firmware/leader_wire.hpp"
#include "firmware/reference_wire.hpp"
#include "firmware/team_links.hpp"

namespace rigidlift::firmware {
namespace {

using control::Vec3;
using control::Vec4;
using leader_wire::kParamChangedRounds;
using leader_wire::sendEncoded;
using leader_wire::wireMode;

// Slot 2 of every 100 Hz cycle pushes; of those slots, every 10th (10 Hz) goes
// to unconfirmed followers and every 100th (1 Hz) to confirmed ones too.
constexpr int kParamPushSlot = 2;
constexpr std::uint64_t kUnconfirmedPushEverySlots = 10;
constexpr std::uint64_t kConfirmedPushEverySlots = 100;

link::ReceiverConfig receiverFor(const TeamIdentity& team, std::uint16_t peer) {
    return linkConfig(team, static_cast<std::uint16_t>(team.ids[team.leader_index]), peer);
}

// R_i of the standby lane's vehicle: the first follower in the team file
// (followers_[0]); the leader's own for a team of one, whose lane then never
// hears a sample.
const control::Mat3& standbyMounting(const LeaderParams& p) {
    for (int i = 0; i < p.team.vehicle_count; ++i)
        if (i != p.team.leader_index) return p.control.model.rotations[i];
    return p.estimation.mounting;
}

// The values a follower runs on, without the revision.
bool samePushValues(const FollowerTunables& a, const FollowerTunables& b) {
    return a.machine.command_timeout == b.machine.command_timeout &&
           a.machine.command_hold == b.machine.command_hold && a.idle_command == b.idle_command;
}

// The rotor an ESC fault says delivers nothing (hal::escFaultStopsRotor).
void markRotorOut(control::RotorsOut& out, int vehicle, hal::EscFault fault, int rotor) noexcept {
    if (hal::escFaultStopsRotor(fault) && rotor >= 0 && rotor < hal::kRotorsPerVehicle)
        out[vehicle] = static_cast<std::uint8_t>(out[vehicle] | (1u << rotor));
}

}  // namespace

LeaderCore::LeaderCore(const LeaderParams& params, const VehicleIo& io)
    : params_(params),
      tunables_(params.tunables),
      io_(io),
      own_index_(params.team.leader_index),
      stamp_(static_cast<std::uint16_t>(params.team.ids[params.team.leader_index]),
             params.team.team_hash),
      estimation_(params.estimation),
      standby_(params.estimation, standbyMounting(params)),
      supervisor_(params.supervisor),
      own_mixer_(params.mixer),
      controller_(params.control, own_mixer_.effectiveness()),
      ground_rx_(receiverFor(params.team, link::kGroundStationId)) {
    for (int i = 0; i < params.team.vehicle_count; ++i) {
        if (i == own_index_) continue;
        FollowerLink& f = followers_[follower_count_];
        f.id = params.team.ids[i];
        f.team_index = i;
        follower_rx_[follower_count_] =
            link::LinkReceiver(receiverFor(params.team, static_cast<std::uint16_t>(f.id)));
        follower_stamps_[follower_count_] = stamp_;
        ++follower_count_;
    }
    applyTunables();
}

void LeaderCore::applyTunables() noexcept {
    const LeaderTunables& t = tunables_.current();
    controller_.setGains(t.control);
    estimation_.setGains(t.estimation);
    standby_.setGains(t.estimation);
    supervisor_.setParams(t.supervisor);
    tunables_tick_ = status_.ticks;
    // A new revision is pushed only when a follower's value changed.
    if (pushed_.revision == 0 || !samePushValues(t.followers, pushed_)) {
        pushed_ = t.followers;
        // Salted with this boot's session: a follower still on a revision of
        // an earlier boot of the leader (its link was down meanwhile) reports
        // a number this boot never pushes, and is not taken as confirmed.
        if (params_.session != 0)
            pushed_.revision = (static_cast<std::uint32_t>(params_.session) << 16) |
                               (t.followers.revision & 0xFFFFu);
    }
    status_.params_revision = pushed_.revision;
    param_changes_left_ = kParamChangedRounds * std::clamp(t.changes.count, 0, kMaxParamChanges);
}

void LeaderCore::tick() noexcept {
    // A set that changes a parameter refused while armed is taken only while
    // disarmed: the console checked the mode, but the team may have armed since.
    if (tunables_.swapAtBoundaryIf([this](const LeaderTunables& t) {
            return !t.requires_disarmed || status_.mode == Mode::kDisarmed;
        }))
        applyTunables();
    const hal::Nanoseconds now = io_.clock->now();
    receiveLinks(now);
    estimateAttitude();
    if (base::inSlowSlot(status_.ticks, 0)) superviseAndPosition(now);
    attitudeAndAllocation();
    actuate(now);
    if (base::inSlowSlot(status_.ticks, kParamPushSlot)) pushFollowerParams(now);
    if (io_.peer_batch != nullptr) io_.peer_batch->flush();
    if (base::inSlowSlot(status_.ticks, 5)) sendTelemetry(now);
    ++status_.ticks;
}

void LeaderCore::receiveLinks(hal::Nanoseconds now) noexcept {
    // Receive loops of ours that stopped at their bound so far (PROTOCOL.md,
    // receive loops): one more after the drains below means this tick hit it.
    const auto drains_at_bound = [&] {
        std::uint32_t n = ground_rx_.counters().drains_at_bound;
        for (int k = 0; k < follower_count_; ++k) n += follower_rx_[k].counters().drains_at_bound;
        return n;
    };
    const std::uint32_t drains_at_bound_before = drains_at_bound();
    // The batch's one read is bounded as the drains are: stopping at its
    // bound makes this a tick at the bound too.
    const bool batch_at_bound = io_.peer_batch != nullptr && io_.peer_batch->poll();
    if (io_.ground != nullptr) {
        link::drain(*io_.ground, ground_rx_, buffer_, now, [&](const link::DecodeResult& d) {
            if (const auto* g = d.get<link::GroundToLeader>()) {
                ground_ = *g;
                if (g->mocap_valid) {
                    estimation_.noteMocap();
                    standby_.noteMocap();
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
                    supervisor_.request(c->command);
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
            } else if (const auto* m = d.get<link::FollowerInertial>()) {
                // The standby lane steps on every sample, in arrival order
                // (the link may bunch a few into one tick).
                if (k == 0) standby_.sample(*m, d.header.timestamp, ground_.mocap_yaw);
            }
        });
    }
    if (batch_at_bound || drains_at_bound() != drains_at_bound_before) ++drain_bound_ticks_;
    // Judged by our own clock: how long since each follower was last heard.
    const hal::Nanoseconds follower_timeout = tunables_.current().follower_timeout;
    bool ok = true;
    bool follower_saturated = false;
    status_.unconfirmed_follower = 0;
    status_.own_esc = io_.motors->health();
    status_.esc_fault_vehicle =
        status_.own_esc.fault != hal::EscFault::kNone ? params_.team.ids[own_index_] : 0;
    // Rotors out, latched until disarmed: a rotor whose ESC dropped out once
    // is not trusted again in this flight (a flapping ESC would otherwise
    // flap the allocation).
    control::RotorsOut rotors_out =
        status_.mode == Mode::kDisarmed ? control::RotorsOut{} : controller_.rotorsOut();
    markRotorOut(rotors_out, own_index_, status_.own_esc.fault, status_.own_esc.rotor);
    for (int k = 0; k < follower_count_; ++k) {
        FollowerLink& f = followers_[k];
        const bool alive = f.heard && !follower_rx_[k].stale(link::MessageType::kFollowerHealth,
                                                             now, follower_timeout);
        f.params_confirmed = alive && f.health.params_revision == pushed_.revision;
        if (!f.params_confirmed && status_.unconfirmed_follower == 0)
            status_.unconfirmed_follower = f.id;
        ok = ok && alive && f.health.protocol_version == link::kProtocolVersion &&
             f.health.imu_healthy;
        follower_saturated = follower_saturated || (alive && f.health.mixer_saturated);
        // A follower not heard from is a follower fault, not an ESC fault: its
        // last report counts only while it is alive.
        if (alive && f.health.esc_fault != hal::EscFault::kNone && status_.esc_fault_vehicle == 0)
            status_.esc_fault_vehicle = f.id;
        if (alive)
            markRotorOut(rotors_out, f.team_index, f.health.esc_fault,
                         static_cast<int>(f.health.esc_rotor) - 1);
    }
    controller_.setRotorsOut(rotors_out);
    status_.rotors_out = rotors_out;
    status_.followers_ok = ok;
    status_.params_confirmed = status_.unconfirmed_follower == 0;
    status_.escs_ok = status_.esc_fault_vehicle == 0;
    status_.mocap_fresh = mocap_ever_ && now - mocap_received_ <= tunables_.current().mocap_timeout;
    status_.any_saturated =
        status_.own_saturated || follower_saturated || status_.allocation_saturated;
}

void LeaderCore::estimateAttitude() noexcept {
    hal::ImuSample sample;
    const bool fresh = io_.imu->read(sample);
    estimation_.imuTick(fresh ? &sample : nullptr, ground_.mocap_yaw);
    status_.imu_fault = io_.imu->fault();
    status_.imu_healthy = estimation_.imuHealthy() && status_.imu_fault == hal::ImuFault::kNone;
    status_.estimator_converged = estimation_.converged();
    standby_.endTick(ground_.mocap_yaw);
    selectLane();
    status_.rotation = estimate().rotation;
}

void LeaderCore::selectLane() noexcept {
    // The header comment's rule. The mode is last slot's: on the ground no
    // attitude loop runs, and a new flight starts on the own lane.
    status_.standby_ready = standby_.ready();
    if (!airborneMode(status_.mode))
        status_.lane = AttitudeLane::kOwn;
    else if (status_.lane == AttitudeLane::kStandby)
        status_.lane = standby_.usable() ? AttitudeLane::kStandby : AttitudeLane::kOwn;
    else if (!status_.imu_healthy && status_.standby_ready)
        status_.lane = AttitudeLane::kStandby;
}

void LeaderCore::superviseAndPosition(hal::Nanoseconds now) noexcept {
    // The motion-capture acceleration with the mode as it was before this
    // slot's update (what the team was doing while it was measured).
    estimation_.motionCaptureSlot(status_.mocap_fresh, status_.position,
                                  airborneMode(supervisor_.mode()));
    standby_.motionCaptureSlot(status_.mocap_fresh, status_.position,
                               airborneMode(supervisor_.mode()));

    SupervisorInput in;
    in.now = now;
    in.health.imu_healthy = status_.imu_healthy;
    in.health.mocap_fresh = status_.mocap_fresh;
    in.health.estimator_converged = status_.estimator_converged;
    in.health.followers_ok = status_.followers_ok;
    in.health.escs_ok = status_.escs_ok;
    in.health.followers_configured = status_.params_confirmed;
    in.position = status_.position;
    in.position_time = mocap_received_;
    supervisor_.step(in);
    status_.mode = supervisor_.mode();
    status_.failures = supervisor_.failures();
    status_.landed = supervisor_.landed();
    if (supervisor_.tookOff())
        controller_.resetForTakeoff(status_.position, estimate().angular_velocity,
                                    estimate().rotation);

    if (!airborneMode(status_.mode)) {
        controller_.holdLevel(ground_.mocap_yaw);
        status_.force = Vec3::Zero();
        return;
    }
    // Errors are logged against what was asked (the controller may shape it).
    status_.reference = status_.mode == Mode::kFlying
                            ? referenceFromWire(ground_)
                            : supervisor_.descentReference(
                                  now, status_.reference.yaw,
                                  status_.mocap_fresh ? status_.position.z()
                                                      : std::numeric_limits<double>::quiet_NaN());
    control::TeamPositionInput p;
    p.reference = status_.reference;
    // A descent that may have touched down open loop stays open loop (flight_supervisor.hpp).
    p.mocap_fresh = status_.mocap_fresh && !supervisor_.openLoopLatched();
    p.measured_position = status_.position;
    p.output_saturated = status_.any_saturated;
    p.open_loop_descent_acceleration = supervisor_.openLoopDescentAcceleration(now);
    controller_.positionStep(p);
    status_.force = controller_.position().force;
    status_.velocity = controller_.position().velocity_estimate;
}

void LeaderCore::attitudeAndAllocation() noexcept {
    if (airborneMode(status_.mode)) {
        const control::AttitudeEstimatorOutput& e = estimate();
        controller_.attitudeStep(e.rotation, e.angular_velocity);
    } else {
        controller_.groundStep(status_.mode == Mode::kArmed, tunables_.current().idle_input);
    }
    status_.u = controller_.u();
    status_.wrench = controller_.wrench();
    status_.allocation_saturated = controller_.allocationSaturated();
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
    controller_.recordApplied(applied, estimate().rotation);

    for (int k = 0; k < follower_count_; ++k) {
        if (io_.peers[k] == nullptr) continue;
        link::FollowerCommand cmd;
        cmd.target_id = static_cast<std::uint16_t>(followers_[k].id);
        const Vec4 ui = status_.u.segment<4>(4 * followers_[k].team_index);
        for (int j = 0; j < 4; ++j) cmd.u[j] = ui(j);
        cmd.leader_mode = wireMode(status_.mode);
        cmd.motors_enabled = enabled;
        cmd.kill = supervisor_.killLatched() && status_.mode == Mode::kDisarmed;
        const std::size_t size = link::encode(cmd,
                                              follower_rx_[k].sign(follower_stamps_[k].next(
                                                  link::MessageType::kFollowerCommand, now)),
                                              buffer_);
        sendEncoded(*io_.peers[k], buffer_, size, follower_send_failures_[k]);
    }
}

void LeaderCore::pushFollowerParams(hal::Nanoseconds now) noexcept {
    const std::uint64_t slot = status_.ticks / base::kTicksPerSlowTick;
    const bool unconfirmed_due = slot % kUnconfirmedPushEverySlots == 0;
    const bool confirmed_due = slot % kConfirmedPushEverySlots == 0;
    if (!unconfirmed_due && !confirmed_due) return;
    link::FollowerParams p;
    p.revision = pushed_.revision;
    p.command_timeout = pushed_.machine.command_timeout;
    p.command_hold = pushed_.machine.command_hold;
    p.idle_command = pushed_.idle_command;
    for (int k = 0; k < follower_count_; ++k) {
        if (io_.peers[k] == nullptr) continue;
        if (!(followers_[k].params_confirmed ? confirmed_due : unconfirmed_due)) continue;
        p.target_id = static_cast<std::uint16_t>(followers_[k].id);
        link::SendHeader h = follower_stamps_[k].next(link::MessageType::kFollowerParams, now);
        h.sequence = params_sequence_[k]++;
        const std::size_t size = link::encode(p, follower_rx_[k].sign(h), buffer_);
        sendEncoded(*io_.peers[k], buffer_, size, follower_send_failures_[k]);
    }
}

}  // namespace rigidlift::firmware
