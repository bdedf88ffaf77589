#include "hal/host/esc_model.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace rigidlift::hal::host {

namespace {

// --- This model's own DroneCAN wire format (protocols.md A1-A4). ---
constexpr int kRawCommand = 1030;
constexpr int kEscStatus = 1034;
constexpr int kNodeStatus = 341;
constexpr int kArmingStatus = 1100;
constexpr std::uint64_t kEscStatusSignature = 0xA9AF28AEA2FBB254ULL;

std::uint16_t crcStep(std::uint16_t crc, std::uint8_t byte) {
    crc ^= static_cast<std::uint16_t>(byte << 8);
    for (int i = 0; i < 8; ++i)
        crc = static_cast<std::uint16_t>((crc << 1) ^ ((crc & 0x8000u) ? 0x1021u : 0u));
    return crc;
}

// A bit stream written MSB first; a field is its little-endian bytes, the
// last one cut to its low bits.
struct BitWriter {
    std::array<std::uint8_t, 16> bytes{};
    int bit = 0;
    void field(std::uint64_t value, int width) {
        while (width > 0) {
            const int take = width >= 8 ? 8 : width;
            const unsigned chunk = static_cast<unsigned>(value & ((1u << take) - 1u));
            for (int b = take - 1; b >= 0; --b, ++bit)
                if ((chunk >> b) & 1u)
                    bytes[bit >> 3] |= static_cast<std::uint8_t>(1u << (7 - (bit & 7)));
            value >>= 8;
            width -= take;
        }
    }
};

// Signed int14 number k of a tail-array-optimised RawCommand.
int rawCommandValue(const std::uint8_t* data, int k) {
    unsigned value = 0;
    int bit = 14 * k;
    unsigned low = 0, high = 0;
    for (int b = 0; b < 8; ++b, ++bit)
        low = (low << 1) | ((data[bit >> 3] >> (7 - (bit & 7))) & 1u);
    for (int b = 0; b < 6; ++b, ++bit)
        high = (high << 1) | ((data[bit >> 3] >> (7 - (bit & 7))) & 1u);
    value = low | (high << 8);
    return (value & 0x2000u) ? static_cast<int>(value) - 0x4000 : static_cast<int>(value);
}

std::uint16_t toHalf(double v) {
    const std::uint16_t sign = std::signbit(v) ? 0x8000 : 0;
    const double a = std::fabs(v);
    if (std::isnan(v)) return 0x7E00;
    if (a >= 65520.0) return sign | 0x7C00;
    if (a < std::ldexp(1.0, -14))
        return static_cast<std::uint16_t>(
            sign | static_cast<unsigned>(std::nearbyint(a * std::ldexp(1.0, 24))));
    int x;
    std::frexp(a, &x);  // a = f * 2^x, f in [0.5, 1)
    int e = x - 1;
    long m = std::lrint((a / std::ldexp(1.0, e) - 1.0) * 1024.0);
    if (m == 1024) {
        m = 0;
        ++e;
    }
    if (e > 15) return sign | 0x7C00;
    return static_cast<std::uint16_t>(sign | ((e + 15) << 10) | m);
}

std::uint32_t messageId(int priority, int type, int node) {
    return (static_cast<std::uint32_t>(priority) << 24) | (static_cast<std::uint32_t>(type) << 8) |
           static_cast<std::uint32_t>(node);
}

}  // namespace

EscModel::EscModel(SimCanBus& bus, RotorSink& rotors, const EscModelConfig& config)
    : bus_(bus), rotors_(rotors), config_(config) {
    bus_.attach(*this);
}

void EscModel::setFault(EscModelFault fault) noexcept {
    if (fault == EscModelFault::kStuckRpm) stuck_rpm_ = rpm_;
    fault_ = fault;
}

void EscModel::onFrame(const CanFrame& frame, Nanoseconds now) noexcept {
    if (frame.size == 0 || (frame.id & 0x80u)) return;  // empty, or a service frame
    const std::uint8_t tail = frame.data[frame.size - 1];
    if ((tail & 0xC0u) != 0xC0u) return;  // the ESC takes single-frame transfers only
    const int type = static_cast<int>((frame.id >> 8) & 0xFFFF);
    const int payload = frame.size - 1;
    if (type == kRawCommand) {
        const int count = payload * 8 / 14;
        if ((count * 14 + 7) / 8 != payload) return;  // padded: invalid, as dsdlc decoders say
        if (count <= config_.esc_index) return;       // not for this ESC: ignored
        last_value_ = std::max(0, rawCommandValue(frame.data.data(), config_.esc_index));
        have_command_ = true;
        last_command_ = now;
        ++commands_;
    } else if (type == kArmingStatus && payload == 1) {
        armed_ = frame.data[0] == 255;
    }
}

void EscModel::poll(Nanoseconds now) noexcept {
    if (start_ < 0) {
        start_ = now;
        next_status_ = now;
        next_node_status_ = now;
    }
    const double dt = last_poll_ < 0 ? 0.0 : toSeconds(now - last_poll_);
    last_poll_ = now;

    double throttle = have_command_ ? last_value_ / 8191.0 : 0.0;
    if (have_command_ && now - last_command_ > config_.command_timeout && !config_.hold_on_timeout)
        throttle = 0.0;
    if (config_.requires_arming && !armed_) throttle = 0.0;
    if (fault_ == EscModelFault::kSilent) throttle = 0.0;
    throttle_ = std::clamp(throttle, 0.0, 1.0);
    running_ = throttle_ > 0.0;
    rotors_.setRotor(config_.rotor, throttle_, running_);

    const double target = config_.rpm_per_command * throttle_;
    if (config_.rpm_time_constant > 0.0)
        rpm_ += (target - rpm_) * (1.0 - std::exp(-dt / config_.rpm_time_constant));
    else
        rpm_ = target;

    if (fault_ == EscModelFault::kSilent) return;
    if (now >= next_status_) {
        sendStatus();
        next_status_ += config_.status_period;
        if (next_status_ <= now) next_status_ = now + config_.status_period;
    }
    if (now >= next_node_status_) {
        sendNodeStatus(now);
        next_node_status_ += config_.node_status_period;
        if (next_node_status_ <= now) next_node_status_ = now + config_.node_status_period;
    }
}

void EscModel::sendStatus() noexcept {
    if (fault_ == EscModelFault::kErrorCount) ++error_count_;
    const double rpm = fault_ == EscModelFault::kStuckRpm ? stuck_rpm_ : rpm_;
    BitWriter w;
    w.field(error_count_, 32);
    w.field(toHalf(config_.voltage), 16);
    w.field(toHalf(config_.current_per_command * std::pow(throttle_, 1.5)), 16);
    w.field(toHalf(config_.temperature), 16);
    const long r = std::clamp<long>(std::lround(rpm), -131072, 131071);
    w.field(static_cast<std::uint64_t>(r) & 0x3FFFFu, 18);
    w.field(static_cast<std::uint64_t>(std::clamp(std::lround(100.0 * throttle_), 0L, 127L)), 7);
    w.field(static_cast<std::uint64_t>(config_.esc_index) & 0x1Fu, 5);
    // 110 bits -> 14 bytes; transfer CRC over signature (LSB first), then payload.
    std::uint16_t crc = 0xFFFF;
    for (int k = 0; k < 8; ++k)
        crc = crcStep(crc, static_cast<std::uint8_t>(kEscStatusSignature >> (8 * k)));
    for (int k = 0; k < 14; ++k) crc = crcStep(crc, w.bytes[k]);
    if (fault_ == EscModelFault::kCorruptCrc) crc ^= 0x0100;
    std::array<std::uint8_t, 16> stream{};
    stream[0] = static_cast<std::uint8_t>(crc);
    stream[1] = static_cast<std::uint8_t>(crc >> 8);
    std::copy(w.bytes.begin(), w.bytes.begin() + 14, stream.begin() + 2);
    // 16 stream bytes: 7 + 7 + 2, tails SOT|t0, t1, EOT|t0.
    const std::uint32_t id = messageId(config_.status_priority, kEscStatus, config_.node_id);
    int pos = 0;
    for (int n = 0; n < 3; ++n) {
        CanFrame f;
        f.id = id;
        const int chunk = n < 2 ? 7 : 2;
        for (int k = 0; k < chunk; ++k) f.data[k] = stream[pos++];
        f.data[chunk] = static_cast<std::uint8_t>((n == 0 ? 0x80 : 0) | (n == 2 ? 0x40 : 0) |
                                                  (n == 1 ? 0x20 : 0) | tid_status_);
        f.size = static_cast<std::uint8_t>(chunk + 1);
        bus_.transmit(f);
    }
    tid_status_ = (tid_status_ + 1) & 0x1F;
    ++statuses_;
}

void EscModel::sendNodeStatus(Nanoseconds now) noexcept {
    BitWriter w;
    w.field(static_cast<std::uint64_t>((now - start_) / base::kNanosecondsPerSecond), 32);
    w.field(error_count_ > 0 ? 1 : 0, 2);  // health: WARNING once errors were counted
    w.field(0, 3);                         // mode OPERATIONAL
    w.field(0, 3);
    w.field(static_cast<std::uint64_t>(commands_ & 0xFFFF), 16);
    CanFrame f;
    f.id = messageId(24, kNodeStatus, config_.node_id);
    std::copy(w.bytes.begin(), w.bytes.begin() + 7, f.data.begin());
    f.data[7] = static_cast<std::uint8_t>(0xC0 | tid_node_);
    f.size = 8;
    tid_node_ = (tid_node_ + 1) & 0x1F;
    bus_.transmit(f);
}

}  // namespace rigidlift::hal::host
