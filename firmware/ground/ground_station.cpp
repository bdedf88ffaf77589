#include "firmware/ground/ground_station.hpp"

#include "base/time.hpp"
#include "firmware/reference_wire.hpp"
#include "firmware/team_links.hpp"

namespace rigidlift::firmware {

GroundStation::GroundStation(const BoardConfig& config, const control::Trajectory& trajectory,
                             hal::DatagramLink& leader, const hal::Clock& clock, MocapSource& mocap,
                             hal::Nanoseconds start, const link::Credentials& credentials)
    : clock_(clock),
      leader_(leader),
      mocap_(mocap),
      trajectory_(trajectory),
      start_(start),
      team_hash_(link::teamFileHash(config.text)),
      stamp_(link::kGroundStationId, team_hash_),
      rx_(linkConfig(team_hash_, credentials, link::kGroundStationId,
                     static_cast<std::uint16_t>(config.vehicles[config.leader_index].id))) {}

void GroundStation::command(link::Command c) noexcept {
    command_ = c;
    ++command_sequence_;
    command_repeats_left_ = 20;  // 0.2 s at 100 Hz
}

control::ReferenceSample GroundStation::reference() const noexcept {
    return trajectory_.sample(base::toSeconds(clock_.now() - start_));
}

control::ReferenceSample GroundStation::plannedReference() const noexcept {
    return trajectory_.sampleRaw(base::toSeconds(clock_.now() - start_));
}

void GroundStation::noteParamChange(const link::ParamChanged& p) noexcept {
    for (std::size_t k = 0; k < seen_count_; ++k)
        if (seen_[k].revision == p.revision && seen_[k].name == p.name) return;  // a repeat
    seen_[seen_next_] = ParamKey{p.revision, p.name};
    seen_next_ = (seen_next_ + 1) % kSeenKeys;
    if (seen_count_ < kSeenKeys) ++seen_count_;
    if (param_count_ == kParamQueue) {
        ++param_dropped_;
        return;
    }
    param_queue_[(param_head_ + param_count_) % kParamQueue] = p;
    ++param_count_;
}

bool GroundStation::nextParamChange(link::ParamChanged& out) noexcept {
    if (param_count_ == 0) return false;
    out = param_queue_[param_head_];
    param_head_ = (param_head_ + 1) % kParamQueue;
    --param_count_;
    return true;
}

void GroundStation::tick() noexcept {
    const hal::Nanoseconds now = clock_.now();
    MocapFix latest;
    while (mocap_.poll(latest)) fix_ = latest;

    link::drain(leader_, rx_, buffer_, now, [&](const link::DecodeResult& d) {
        if (const auto* t = d.get<link::Telemetry>()) {
            telemetry_ = *t;
            telemetry_seen_ = true;
        } else if (const auto* p = d.get<link::ParamChanged>()) {
            noteParamChange(*p);
        }
    });

    // 100 Hz from here on, on the clock rather than by counting ticks, so a
    // real-time loop that skips late 1 kHz ticks still streams at 100 Hz (in
    // lockstep, where every tick is exactly 1 ms, the two are the same slots).
    if (streamed_ && now < next_stream_) return;
    if (!streamed_) {
        streamed_ = true;
        next_stream_ = now;
    }
    next_stream_ += kStreamPeriod;
    // More than a period late: skip the missed slots instead of bursting.
    if (next_stream_ <= now)
        next_stream_ += ((now - next_stream_) / kStreamPeriod + 1) * kStreamPeriod;
    link::GroundToLeader g;
    // A fix from the future (a mocap clock ahead of ours) is no fix either:
    // the age on the wire is 0..kMaxMocapAge.
    g.mocap_valid = fix_.valid && fix_.time <= now && now - fix_.time < hal::kNanosecondsPerSecond;
    g.mocap_position = toWire(fix_.position);
    g.mocap_yaw = fix_.yaw;
    g.mocap_age = g.mocap_valid ? now - fix_.time : 0;
    referenceToWire(reference(), g);
    std::size_t size =
        link::encode(g, rx_.sign(stamp_.next(link::MessageType::kGroundToLeader, now)), buffer_);
    if (size == 0 || !leader_.send(std::span<const std::uint8_t>(buffer_.data(), size)))
        ++send_failures_;

    if (command_repeats_left_ > 0) {
        --command_repeats_left_;
        link::GroundCommand c;
        c.command = command_;
        c.command_sequence = command_sequence_;
        size =
            link::encode(c, rx_.sign(stamp_.next(link::MessageType::kGroundCommand, now)), buffer_);
        if (size == 0 || !leader_.send(std::span<const std::uint8_t>(buffer_.data(), size)))
            ++send_failures_;
    }
}

}  // namespace rigidlift::firmware
