#include "drivers/dronecan_escs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "drivers/dronecan/messages.hpp"

namespace rigidlift::drivers {

namespace dc = dronecan;

namespace {

const dc::DataTypeInfo kReceived[] = {
    {dc::kEscStatusId, dc::kEscStatusSignature},
    {dc::kNodeStatusId, dc::kNodeStatusSignature},
};

}  // namespace

bool checkDroneCanEscConfig(const DroneCanEscConfig& c, const char*& why) noexcept {
    if (c.node_id < 1 || c.node_id > 127) {
        why = "node id must be 1..127";
        return false;
    }
    std::array<bool, 4> used{};
    for (int index : c.esc_index) {
        if (index < 0 || index > 3 || used[index]) {
            why = "esc_index must be a permutation of 0..3";
            return false;
        }
        used[index] = true;
    }
    if (c.priority < 0 || c.priority > 31 || c.node_status_priority < 0 ||
        c.node_status_priority > 31) {
        why = "priorities must be 0..31";
        return false;
    }
    if (c.status_timeout <= 0 || c.node_status_period <= 0 || c.arming_status_period <= 0 ||
        c.error_window <= 0 || c.rpm_grace < 0) {
        why = "timeouts and periods must be positive";
        return false;
    }
    if (c.node_status_period > base::kNanosecondsPerSecond) {
        why = "NodeStatus must be sent at least every second";
        return false;
    }
    if (c.error_rises < 1 || c.error_rises > DroneCanEscs::kMaxErrorRises) {
        why = "error_rises must be 1..8";
        return false;
    }
    return true;
}

DroneCanEscs::DroneCanEscs(hal::CanBus& bus, const hal::Clock& clock,
                           const DroneCanEscConfig& config)
    : bus_(bus), clock_(clock), config_(config), receiver_(kReceived, 2), start_(clock.now()) {
    config_.node_id = std::clamp(config_.node_id, 1, 127);
    config_.error_rises = std::clamp(config_.error_rises, 1, kMaxErrorRises);
    rotor_of_index_.fill(-1);
    for (int k = 0; k < 4; ++k) {
        const int index = config_.esc_index[k];
        if (index >= 0 && index < 4 && rotor_of_index_[index] < 0) rotor_of_index_[index] = k;
    }
    for (int index = 0; index < 4; ++index)  // a bad table: identity for what is left
        if (rotor_of_index_[index] < 0) {
            for (int k = 0; k < 4; ++k) {
                bool taken = false;
                for (int i = 0; i < 4; ++i) taken = taken || rotor_of_index_[i] == k;
                if (!taken) {
                    rotor_of_index_[index] = k;
                    break;
                }
            }
        }
    for (int index = 0; index < 4; ++index) config_.esc_index[rotor_of_index_[index]] = index;
    health_ = {hal::EscFault::kMissing, 0};  // nothing heard yet
}

bool DroneCanEscs::sendTransfer(int data_type_id, std::uint64_t signature, int priority,
                                const std::uint8_t* payload, std::size_t size,
                                int& transfer_id) noexcept {
    std::array<hal::CanFrame, 6> frames;
    const std::uint32_t id = dc::composeMessageId(priority, data_type_id, config_.node_id);
    const int n = dc::encodeTransfer(id, signature, payload, size, transfer_id, frames.data(),
                                     static_cast<int>(frames.size()));
    transfer_id = (transfer_id + 1) % dc::kTransferIdCount;
    bool ok = n > 0;
    for (int k = 0; k < n && ok; ++k) ok = bus_.send(frames[k]);
    if (!ok) ++counters_.send_failures;
    return ok;
}

bool DroneCanEscs::sendRawCommand(const hal::RotorCommands& commands, bool armed) noexcept {
    std::array<int, 4> values{};
    for (int k = 0; k < 4; ++k) {
        double c = commands[k];
        if (!armed || !(c > 0.0)) c = 0.0;  // NaN too
        c = std::min(c, 1.0);
        values[config_.esc_index[k]] = static_cast<int>(std::lround(8191.0 * c));
    }
    last_raw_ = values;
    std::uint8_t payload[35];
    const std::size_t size = dc::encodeRawCommand(values.data(), 4, payload);
    ++counters_.raw_commands;
    return sendTransfer(dc::kRawCommandId, dc::kRawCommandSignature, config_.priority, payload,
                        size, tid_raw_);
}

bool DroneCanEscs::sendArming(bool armed, hal::Nanoseconds now) noexcept {
    std::uint8_t payload[1];
    dc::encodeArmingStatus(armed ? dc::kArmingFullyArmed : dc::kArmingDisarmed, payload);
    ++counters_.arming_statuses;
    // Only a status that left counts as said: a change lost to a full queue
    // is sent again next tick, not a period later.
    if (!sendTransfer(dc::kArmingStatusId, dc::kArmingStatusSignature, config_.priority, payload, 1,
                      tid_arming_))
        return false;
    arming_sent_ = true;
    armed_sent_ = armed;
    last_arming_ = now;
    return true;
}

void DroneCanEscs::sendNodeStatus(hal::Nanoseconds now) noexcept {
    dc::NodeStatus status;
    status.uptime_sec = static_cast<std::uint32_t>((now - start_) / base::kNanosecondsPerSecond);
    status.health = static_cast<std::uint8_t>(
        health_.fault == hal::EscFault::kNone ? dc::NodeHealth::kOk : dc::NodeHealth::kError);
    status.mode = static_cast<std::uint8_t>(dc::NodeMode::kOperational);
    std::uint8_t payload[dc::kNodeStatusSize];
    const std::size_t size = dc::encodeNodeStatus(status, payload);
    sendTransfer(dc::kNodeStatusId, dc::kNodeStatusSignature, config_.node_status_priority, payload,
                 size, tid_node_);
    ++counters_.node_statuses;
    node_status_sent_ = true;
    last_node_status_ = now;
}

void DroneCanEscs::write(const hal::RotorCommands& commands, bool armed) noexcept {
    const hal::Nanoseconds now = clock_.now();
    sendRawCommand(commands, armed);
    if (!arming_sent_ || armed != armed_sent_ || now - last_arming_ >= config_.arming_status_period)
        sendArming(armed, now);
    if (!node_status_sent_ || now - last_node_status_ >= config_.node_status_period)
        sendNodeStatus(now);
    drain(now);
    evaluate(commands, armed, now);
}

bool DroneCanEscs::stop() noexcept {
    const hal::Nanoseconds now = clock_.now();
    const bool zeros = sendRawCommand(hal::RotorCommands{}, false);
    return sendArming(false, now) && zeros;
}

void DroneCanEscs::drain(hal::Nanoseconds now) noexcept {
    int read = 0;
    hal::CanFrame frame;
    dc::Transfer transfer;
    while (read < hal::CanBus::kMaxFramesPerTick && bus_.receive(frame)) {
        ++read;
        ++counters_.frames_received;
        if (!receiver_.accept(frame, now, transfer)) continue;
        if (transfer.data_type_id == dc::kEscStatusId)
            onStatus(transfer, now);
        else
            ++counters_.other_transfers;
    }
    if (read == hal::CanBus::kMaxFramesPerTick) ++counters_.drain_limit_hits;
}

void DroneCanEscs::onStatus(const dc::Transfer& transfer, hal::Nanoseconds now) noexcept {
    dc::EscStatus status;
    if (!dc::decodeEscStatus(transfer.payload.data(), transfer.size, status) ||
        status.esc_index >= 4) {
        ++counters_.bad_status;
        return;
    }
    ++counters_.esc_statuses;
    EscState& esc = escs_[rotor_of_index_[status.esc_index]];
    EscTelemetry& t = esc.telemetry;
    if (t.seen && status.error_count > t.error_count) {
        esc.rises[esc.rise_count % kMaxErrorRises] = now;
        ++esc.rise_count;
    }
    t.seen = true;
    t.error_count = status.error_count;
    t.voltage = status.voltage;
    t.current = status.current;
    t.temperature = status.temperature;
    t.rpm = status.rpm;
    t.power_rating_pct = status.power_rating_pct;
    t.node_id = transfer.source_node;
    esc.last_status = now;
}

void DroneCanEscs::evaluate(const hal::RotorCommands& commands, bool armed,
                            hal::Nanoseconds now) noexcept {
    std::array<hal::EscFault, 4> faults{};
    for (int k = 0; k < 4; ++k) {
        EscState& esc = escs_[k];
        if (!esc.telemetry.seen || now - esc.last_status > config_.status_timeout) {
            faults[k] = hal::EscFault::kMissing;
            esc.mismatch_since = -1;
            continue;
        }
        const int n = config_.error_rises;
        if (esc.rise_count >= n) {
            const hal::Nanoseconds nth_last = esc.rises[(esc.rise_count - n) % kMaxErrorRises];
            if (now - nth_last <= config_.error_window) {
                faults[k] = hal::EscFault::kErrorCount;
                continue;
            }
        }
        const double c = std::clamp(commands[k], 0.0, 1.0);
        if (armed && config_.rpm_per_command > 0.0 && c >= config_.rpm_check_min_command) {
            const double expected = config_.rpm_per_command * c;
            if (std::abs(std::abs(static_cast<double>(esc.telemetry.rpm)) - expected) >
                config_.rpm_tolerance * expected) {
                if (esc.mismatch_since < 0) esc.mismatch_since = now;
                if (now - esc.mismatch_since > config_.rpm_grace)
                    faults[k] = hal::EscFault::kRpmMismatch;
            } else {
                esc.mismatch_since = -1;
            }
        } else {
            esc.mismatch_since = -1;
        }
    }
    health_ = {};
    if (bus_.status().bus_off) {
        health_ = {hal::EscFault::kBusOff, -1};
        return;
    }
    // One fault is reported: a rotor that delivers nothing (silent, or off
    // its command) before one that only counts errors, since the leader
    // allocates around the first kind (control/bounded_allocation.hpp).
    for (const bool dead_only : {true, false}) {
        for (int k = 0; k < 4; ++k) {
            if (faults[k] != hal::EscFault::kNone &&
                (hal::escFaultStopsRotor(faults[k]) || !dead_only)) {
                health_ = {faults[k], k};
                return;
            }
        }
    }
}

EscTelemetry DroneCanEscs::telemetry(int rotor) const noexcept {
    if (rotor < 0 || rotor >= 4) return {};
    EscTelemetry t = escs_[rotor].telemetry;
    t.age = t.seen ? clock_.now() - escs_[rotor].last_status : -1;
    return t;
}

}  // namespace rigidlift::drivers
