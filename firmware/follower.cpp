#include "firmware/follower.hpp"

#include <algorithm>
#include <cmath>

#include "base/time.hpp"
#include "firmware/control_setup.hpp"

namespace rigidlift::firmware {
namespace {}  // namespace

const char* followerStateName(FollowerState s) noexcept {
    switch (s) {
        case FollowerState::kIdle:
            return "idle";
        case FollowerState::kFollowing:
            return "following";
        case FollowerState::kCommandLoss:
            return "command_loss";
        case FollowerState::kStopped:
            return "stopped";
        case FollowerState::kKilled:
            return "killed";
    }
    return "unknown";
}

FollowerCore::FollowerCore(const BoardConfig& config, int vehicle_id, const VehicleIo& io)
    : config_(config),
      io_(io),
      id_(vehicle_id),
      team_hash_(link::teamFileHash(config.text)),
      stamp_(static_cast<std::uint16_t>(vehicle_id), team_hash_),
      mixer_(makeMixerParams(config)),
      rx_(link::ReceiverConfig{static_cast<std::uint16_t>(config.vehicles[config.leader_index].id),
                               team_hash_}) {}

void FollowerCore::tick() noexcept {
    const hal::Nanoseconds now = io_.clock->now();
    receiveCommands(now);
    checkImu();
    actuate(now);
    if (base::inSlowSlot(status_.ticks, 0)) sendHealth(now);
    ++status_.ticks;
}

void FollowerCore::receiveCommands(hal::Nanoseconds now) noexcept {
    hal::DatagramLink* link = io_.peers[0];
    if (link == nullptr) return;
    link::drain(*link, rx_, buffer_, now, [&](const link::DecodeResult& d) {
        const auto* c = d.get<link::FollowerCommand>();
        if (c == nullptr || c->target_id != id_) return;  // someone else's command
        command_ = *c;
        command_sequence_ = d.header.sequence;
        command_time_ = now;
        command_ever_ = true;
        ++status_.commands_received;
    });
    status_.command_age = command_ever_ ? now - command_time_ : link::kNoCommandYet;
}

void FollowerCore::checkImu() noexcept {
    // A follower flies no loop of its own, but the leader's pre-arm check
    // wants every IMU of the team alive (a dead board is a dead vehicle).
    hal::ImuSample sample;
    if (io_.imu != nullptr && io_.imu->read(sample)) {
        ticks_without_imu_ = 0;
        imu_ever_ = true;
    } else {
        ++ticks_without_imu_;
    }
    status_.imu_healthy = imu_ever_ && ticks_without_imu_ <= imuTickLimit(config_.timeouts.imu);
}

void FollowerCore::actuate(hal::Nanoseconds now) noexcept {
    const bool fresh =
        command_ever_ && status_.command_age <= hal::toNanoseconds(config_.timeouts.command);
    FollowerState& state = status_.state;
    control::Vec4 u = control::Vec4::Zero();
    bool enabled = false;

    if (fresh && command_.kill) {
        state = FollowerState::kKilled;
    } else if (state == FollowerState::kKilled) {
        // Latched until the leader says disarmed with its motors off.
        if (fresh && !command_.motors_enabled && command_.leader_mode == link::Mode::kDisarmed)
            state = FollowerState::kIdle;
    } else if (fresh) {
        state = command_.motors_enabled ? FollowerState::kFollowing : FollowerState::kIdle;
        for (int j = 0; j < 4; ++j) u(j) = command_.u[j];
        enabled = command_.motors_enabled;
    } else if (state == FollowerState::kFollowing) {
        state = FollowerState::kCommandLoss;
        loss_started_ = now;
        loss_start_u_ = status_.u;
    }

    if (local_stop_) {
        state = FollowerState::kStopped;
        enabled = false;
        u.setZero();
    }

    if (state == FollowerState::kCommandLoss) {
        const double hold = config_.timeouts.command_hold;
        const double elapsed = base::toSeconds(now - loss_started_);
        const double fraction = std::clamp(1.0 - elapsed / hold, 0.0, 1.0);
        u = control::Vec4(fraction * loss_start_u_(0), 0.0, 0.0, 0.0);
        enabled = fraction > 0.0;
        if (!enabled) state = FollowerState::kStopped;
    }

    mix_ = mixer_.step(control::MixerInput{u});
    hal::RotorCommands commands{};
    for (int k = 0; k < hal::kRotorsPerVehicle; ++k) commands[k] = enabled ? mix_.command(k) : 0.0;
    io_.motors->write(commands, enabled);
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
    h.last_command_sequence = command_sequence_;
    h.commands_received = status_.commands_received;
    h.command_age = status_.command_age;
    const std::size_t size =
        link::encode(h, stamp_.next(link::MessageType::kFollowerHealth, now), buffer_);
    if (size > 0) link->send(std::span<const std::uint8_t>(buffer_.data(), size));
}

}  // namespace rigidlift::firmware
