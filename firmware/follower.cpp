#include "firmware/follower.hpp"

#include <algorithm>

#include "base/rates.hpp"
#include "firmware/team_links.hpp"

namespace rigidlift::firmware {

FollowerCore::FollowerCore(const FollowerParams& params, const VehicleIo& io)
    : params_(params),
      tunables_(params.tunables),
      io_(io),
      stamp_(static_cast<std::uint16_t>(params.own_id), params.team.team_hash),
      mixer_(params.mixer),
      rx_(linkConfig(params.team, static_cast<std::uint16_t>(params.own_id),
                     static_cast<std::uint16_t>(params.team.ids[params.team.leader_index]))) {}

void FollowerCore::tick() noexcept {
    tunables_.swapAtBoundary();
    const hal::Nanoseconds now = io_.clock->now();
    receiveCommands(now);
    checkImu();
    sendInertial(now);
    actuate(now);
    if (base::inSlowSlot(status_.ticks, 0)) sendHealth(now);
    ++status_.ticks;
}

void FollowerCore::receiveCommands(hal::Nanoseconds now) noexcept {
    hal::DatagramLink* link = io_.peers[0];
    if (link == nullptr) return;
    link::drain(*link, rx_, buffer_, now, [&](const link::DecodeResult& d) {
        if (const auto* p = d.get<link::FollowerParams>()) {
            if (p->target_id == params_.own_id) takeParams(*p, now);
            return;
        }
        const auto* c = d.get<link::FollowerCommand>();
        if (c == nullptr || c->target_id != params_.own_id) return;  // someone else's command
        command_ = *c;
        command_sequence_ = d.header.sequence;
        command_time_ = now;
        command_ever_ = true;
        ++status_.commands_received;
    });
    status_.command_age = command_ever_ ? now - command_time_ : link::kNoCommandYet;
}

bool FollowerCore::motorsOff(hal::Nanoseconds now) const noexcept {
    if (status_.motors_enabled) return false;  // running last tick (following, or the ramp)
    // An enabled command received this tick is followed in this tick's actuate.
    const bool fresh =
        command_ever_ && now - command_time_ <= tunables_.current().machine.command_timeout;
    return !(fresh && command_.motors_enabled);
}

void FollowerCore::takeParams(const link::FollowerParams& p, hal::Nanoseconds now) noexcept {
    // The decoder has checked the ranges (PROTOCOL.md, FollowerParams).
    if (p.revision == tunables_.current().revision) return;  // in force already: the 1 Hz repeat
    if (!motorsOff(now)) {
        ++status_.params_refused;
        return;
    }
    FollowerTunables t;
    t.machine.command_timeout = p.command_timeout;
    t.machine.command_hold = p.command_hold;
    t.idle_command = p.idle_command;
    t.revision = p.revision;
    // Refused only while a proposal is pending (swapped at the next boundary): the leader repeats.
    if (tunables_.propose(t)) ++status_.params_applied;
}

void FollowerCore::checkImu() noexcept {
    // A follower flies no loop of its own, but the leader's pre-arm check
    // wants every IMU of the team alive (a dead board is a dead vehicle).
    sample_fresh_ = io_.imu != nullptr && io_.imu->read(sample_);
    if (sample_fresh_) {
        ticks_without_imu_ = 0;
        imu_ever_ = true;
        ++sample_sequence_;
    } else {
        ++ticks_without_imu_;
    }
    status_.imu_fault = io_.imu != nullptr ? io_.imu->fault() : hal::ImuFault::kNotFound;
    status_.imu_healthy = imu_ever_ && ticks_without_imu_ <= params_.imu_tick_limit &&
                          status_.imu_fault == hal::ImuFault::kNone;
}

void FollowerCore::sendInertial(hal::Nanoseconds now) noexcept {
    hal::DatagramLink* link = io_.peers[0];
    if (!params_.streams_inertial || link == nullptr || !sample_fresh_) return;
    // The sample as the driver gave it, in this vehicle's body frame: the
    // leader knows our mounting R_i from the team file (eq. 21).
    link::FollowerInertial m;
    for (int k = 0; k < 3; ++k) {
        m.gyro[k] = sample_.gyro(k);
        m.accel[k] = sample_.accel(k);
    }
    m.sample_age = std::max<hal::Nanoseconds>(now - sample_.time, 0);
    m.sample_sequence = sample_sequence_;
    m.imu_healthy = status_.imu_healthy;
    // A sample beyond the wire's ranges (an age past kMaxInertialAge, a
    // reading past full scale) is refused by the encoder and counted.
    const std::size_t size =
        link::encode(m, rx_.sign(stamp_.next(link::MessageType::kFollowerInertial, now)), buffer_);
    if (size == 0 || !link->send(std::span<const std::uint8_t>(buffer_.data(), size)))
        ++inertial_send_failures_;
}

void FollowerCore::actuate(hal::Nanoseconds now) noexcept {
    const FollowerMachineOutput& out =
        machine_.step(tunables_.current().machine, now, command_ever_ ? &command_ : nullptr,
                      status_.command_age, local_stop_);
    const control::Vec4 u = out.u;
    const bool enabled = out.motors_enabled;
    status_.state = out.state;
    mix_ = mixer_.step(control::MixerInput{u});
    hal::RotorCommands commands{};
    for (int k = 0; k < hal::kRotorsPerVehicle; ++k) commands[k] = enabled ? mix_.command(k) : 0.0;
    io_.motors->write(commands, enabled);
    status_.esc = io_.motors->health();
    status_.u = u;
    status_.motors_enabled = enabled;
    status_.saturated = enabled && mix_.saturated;
}

void FollowerCore::sendHealth(hal::Nanoseconds now) noexcept {
    hal::DatagramLink* link = io_.peers[0];
    if (link == nullptr) return;
    link::FollowerHealth h;
    switch (status_.state) {
        case FollowerState::kFollowing:
            h.mode = command_.leader_mode;
            break;
        case FollowerState::kCommandLoss:
        case FollowerState::kKilled:
            h.mode = link::Mode::kFailsafe;
            break;
        default:
            h.mode = link::Mode::kDisarmed;
            break;
    }
    h.protocol_version = link::kProtocolVersion;
    h.imu_healthy = status_.imu_healthy;
    h.mixer_saturated = status_.saturated;
    h.esc_fault = status_.esc.fault;
    h.esc_rotor = status_.esc.rotor >= 0 && status_.esc.rotor < hal::kRotorsPerVehicle
                      ? static_cast<std::uint8_t>(status_.esc.rotor + 1)
                      : 0;
    h.last_command_sequence = command_sequence_;
    h.commands_received = status_.commands_received;
    // Saturated to the wire's range: a follower left waiting for hours still reports.
    h.command_age = std::min(status_.command_age, link::kMaxReportedAge);
    h.params_revision = tunables_.current().revision;
    h.link_dropped = rx_.counters().dropped();
    h.link_unauthenticated = rx_.counters().unauthenticatedTotal();
    h.send_failures = send_failures_;
    const std::size_t size =
        link::encode(h, rx_.sign(stamp_.next(link::MessageType::kFollowerHealth, now)), buffer_);
    if (size == 0 || !link->send(std::span<const std::uint8_t>(buffer_.data(), size)))
        ++send_failures_;
}

}  // namespace rigidlift::firmware
