#include "hal/host/sim_devices.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace rigidlift::hal::host {

namespace {

// Distinct, well-mixed seeds for the sub-streams of one object (splitmix64's
// finaliser), so "seed" and "seed + 1" do not give overlapping streams.
std::uint64_t mixSeed(std::uint64_t seed, std::uint64_t stream) {
    std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (stream + 1);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

Nanoseconds periodOf(double rate_hz) {
    return rate_hz > 0.0 ? std::max<Nanoseconds>(1, toNanoseconds(1.0 / rate_hz))
                         : kNanosecondsPerSecond;
}

double wrapAngle(double a) {
    a = std::remainder(a, 2.0 * M_PI);  // [-pi, pi]
    return a <= -M_PI ? a + 2.0 * M_PI : a;
}

}  // namespace

// ---------------------------------------------------------------- SimMocap

SimMocap::SimMocap(const World& world, const Clock& clock, const SimParams& params,
                   std::uint64_t seed)
    : world_(world),
      clock_(clock),
      rng_(mixSeed(seed, 1)),
      period_(periodOf(params.mocap_rate)),
      latency_(std::max<Nanoseconds>(0, toNanoseconds(params.mocap_latency))),
      position_noise_(params.mocap_position_noise),
      yaw_noise_(params.mocap_yaw_noise),
      next_capture_(clock.now()) {}

bool SimMocap::setDropout(double from, double to) noexcept {
    if (dropout_count_ >= kMaxDropouts) return false;
    dropouts_[dropout_count_++] = {toNanoseconds(from), toNanoseconds(to)};
    return true;
}

bool SimMocap::inDropout(Nanoseconds t) const noexcept {
    for (int k = 0; k < dropout_count_; ++k)
        if (t >= dropouts_[k][0] && t < dropouts_[k][1]) return true;
    return false;
}

void SimMocap::tick() noexcept {
    const Nanoseconds now = clock_.now();
    if (now < next_capture_) return;
    next_capture_ += ((now - next_capture_) / period_ + 1) * period_;
    if (inDropout(now)) return;
    MocapSample s;
    s.time = now;
    const Vec3 truth = world_.position() + world_.rotation() * marker_offset_;
    for (int k = 0; k < 3; ++k) s.position[k] = truth[k] + position_noise_ * rng_.normal();
    s.yaw = wrapAngle(world_.yaw() + yaw_noise_ * rng_.normal());
    if (count_ == kQueueDepth) {
        // Nobody read for kQueueDepth frames: the oldest is overwritten.
        head_ = (head_ + 1) % kQueueDepth;
        --count_;
        ++overflows_;
    }
    // Saturating: a latency at its cap (or any) cannot wrap the due time.
    queue_[(head_ + count_) % kQueueDepth] = Entry{base::addSaturating(now, latency_), s};
    ++count_;
}

bool SimMocap::read(MocapSample& sample) noexcept {
    const Nanoseconds now = clock_.now();
    bool got = false;
    // Due times grow with capture times, so the queue is FIFO.
    while (count_ > 0 && queue_[head_].due <= now) {
        sample = queue_[head_].sample;
        head_ = (head_ + 1) % kQueueDepth;
        --count_;
        got = true;
    }
    return got;
}

// ---------------------------------------------------------------- SimLinkPair

LinkParams followerLinkParams(const SimParams& p) noexcept {
    return LinkParams{p.follower_latency, p.follower_jitter, p.follower_loss};
}

LinkParams groundLinkParams(const SimParams& p) noexcept {
    return LinkParams{p.ground_latency, p.ground_jitter, p.ground_loss};
}

SimLinkPair::SimLinkPair(const Clock& clock, const LinkParams& params, std::uint64_t seed)
    : clock_(clock),
      latency_(std::max<Nanoseconds>(0, toNanoseconds(params.latency))),
      jitter_(std::max<Nanoseconds>(0, toNanoseconds(params.jitter))),
      loss_(params.loss),
      ab_(mixSeed(seed, 2)),
      ba_(mixSeed(seed, 3)),
      a_(*this, ab_, ba_),
      b_(*this, ba_, ab_) {}

bool SimLinkPair::Endpoint::send(std::span<const std::uint8_t> datagram) noexcept {
    Direction& d = out_;
    if (datagram.empty() || datagram.size() > kDatagramSize || d.count == kQueueDepth) {
        ++d.stats.rejected;
        return false;
    }
    ++d.stats.sent;
    // Draw both numbers for every datagram so the stream (hence every later
    // delay) does not depend on the link state or the loss outcome.
    const double u_loss = d.rng.uniform();
    const double u_jitter = d.rng.uniform();
    if (pair_.down_) {
        ++d.stats.lost_down;
        return true;
    }
    if (u_loss < pair_.loss_) {
        ++d.stats.lost;
        return true;
    }
    const Nanoseconds now = pair_.clock_.now();
    const double offset = (2.0 * u_jitter - 1.0) * static_cast<double>(pair_.jitter_);
    // Saturating sums: a latency or jitter at any size cannot wrap the due time.
    Nanoseconds due = base::addSaturating(base::addSaturating(now, pair_.latency_),
                                          base::roundNanosecondsSaturating(offset));
    due = std::max({due, now, d.last_due});  // causal and FIFO
    d.last_due = due;
    Slot& slot = d.slots[(d.head + d.count) % kQueueDepth];
    slot.due = due;
    slot.size = static_cast<std::uint16_t>(datagram.size());
    std::memcpy(slot.data.data(), datagram.data(), datagram.size());
    ++d.count;
    return true;
}

int SimLinkPair::Endpoint::receive(std::span<std::uint8_t> buffer) noexcept {
    Direction& d = in_;
    const Nanoseconds now = pair_.clock_.now();
    while (d.count > 0 && d.slots[d.head].due <= now) {
        const Slot& slot = d.slots[d.head];
        d.head = (d.head + 1) % kQueueDepth;
        --d.count;
        if (pair_.down_) {
            ++d.stats.lost_down;
            continue;
        }
        if (slot.size > buffer.size()) {
            ++d.stats.too_large;
            return kDroppedOversize;
        }
        std::memcpy(buffer.data(), slot.data.data(), slot.size);
        ++d.stats.delivered;
        return slot.size;
    }
    return 0;
}

}  // namespace rigidlift::hal::host
