#include "firmware/gcs/world_mocap.hpp"

namespace rigidlift::firmware {

namespace wire = hal::host::wire;

void WorldMocapSource::tick() noexcept {
    const hal::Nanoseconds now = clock_.now();
    // At most hal::kMaxDatagramsPerTick reads a tick (the world sends one
    // frame per 10 ms): a flood at the ground station's port costs each tick
    // a bounded time, and what it leaves waits for the next tick.
    int reads = 0;
    for (; reads < hal::kMaxDatagramsPerTick; ++reads) {
        const int n = world_.receive(buffer_);
        if (n == 0) break;
        if (n < 0) {
            // A stranger's datagram is the link's to count.
            if (n == hal::kDroppedOversize) ++counters_.oversize;
            continue;
        }
        const std::span<const std::uint8_t> datagram(buffer_.data(), static_cast<std::size_t>(n));
        wire::Type type{};
        wire::Status status = wire::peek(datagram, type);
        wire::MocapFrame frame;
        if (status == wire::Status::kOk) {
            status =
                type == wire::Type::kMocap ? wire::decode(datagram, frame) : wire::Status::kBadType;
        }
        if (status != wire::Status::kOk) {
            ++counters_.bad;
            counters_.last_bad = status;
            continue;
        }
        ++counters_.frames;
        last_ = frame;
        pending_.valid = true;
        pending_.time = now;
        pending_.position = control::Vec3(frame.position[0], frame.position[1], frame.position[2]);
        pending_.yaw = frame.yaw;
        has_pending_ = true;
        if (!started_) {
            started_ = true;
            first_frame_time_ = now;
        }
    }
    if (reads == hal::kMaxDatagramsPerTick) ++counters_.ticks_at_bound;
    if (!started_ && (!start_sent_once_ || now >= next_start_)) {
        start_sent_once_ = true;
        next_start_ = now + kStartRepeatPeriod;
        wire::StartFrame start;
        start.slot = 0;  // kGroundSlot
        const std::size_t size = wire::encode(start, buffer_);
        const bool sent =
            size > 0 && world_.send(std::span<const std::uint8_t>(buffer_.data(), size));
        ++(sent ? counters_.start_sent : counters_.send_failures);
    }
}

bool WorldMocapSource::poll(MocapFix& fix) noexcept {
    if (!has_pending_) return false;
    fix = pending_;
    has_pending_ = false;
    return true;
}

}  // namespace rigidlift::firmware
