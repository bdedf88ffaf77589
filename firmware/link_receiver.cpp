#include "firmware/link_receiver.hpp"

#include <algorithm>

namespace rigidlift::firmware::link {

namespace {

// a - b without signed overflow: a sender timestamp is whatever the peer
// wrote, so the difference is taken modulo 2^64 (a wild timestamp gives a
// wild but defined sample, never undefined behaviour).
hal::Nanoseconds wrappingDifference(hal::Nanoseconds a, hal::Nanoseconds b) noexcept {
    return static_cast<hal::Nanoseconds>(static_cast<std::uint64_t>(a) -
                                         static_cast<std::uint64_t>(b));
}

}  // namespace

WindowedMinimum::WindowedMinimum(hal::Nanoseconds window) noexcept
    : width_(std::max<hal::Nanoseconds>(1, window / kBuckets)) {}

hal::Nanoseconds WindowedMinimum::add(hal::Nanoseconds now, hal::Nanoseconds value) noexcept {
    if (!started_) {
        started_ = true;
        origin_ = now;
        current_ = 0;
        used_.fill(false);
    }
    // Bucket index relative to the first sample; a clock that stepped back is
    // held at the current bucket rather than trusted.
    const std::int64_t index =
        std::max<std::int64_t>(current_, wrappingDifference(now, origin_) / width_);
    const std::int64_t steps = std::min<std::int64_t>(index - current_, kBuckets);
    for (std::int64_t k = 1; k <= steps; ++k)
        used_[static_cast<std::size_t>((current_ + k) % kBuckets)] = false;
    current_ = index;
    const auto slot = static_cast<std::size_t>(current_ % kBuckets);
    if (!used_[slot] || value < min_[slot]) {
        min_[slot] = value;
        used_[slot] = true;
    }
    hal::Nanoseconds result = min_[slot];
    for (std::size_t k = 0; k < kBuckets; ++k)
        if (used_[k]) result = std::min(result, min_[k]);
    return result;
}

LinkReceiver::LinkReceiver(const ReceiverConfig& config) noexcept
    : config_(config), offset_(config.offset_window) {}

LinkReceiver::Reception LinkReceiver::receive(std::span<const std::uint8_t> datagram,
                                              hal::Nanoseconds now) noexcept {
    Reception r{Verdict::kMalformed, decode(datagram, config_.team_hash)};
    r.verdict = judge(r.decoded, now);
    return r;
}

void LinkReceiver::countOversize() noexcept {
    ++counters_.datagrams;
    ++counters_.malformed;
    ++counters_.rejected[static_cast<std::size_t>(DecodeStatus::kTooLong)];
}

Verdict LinkReceiver::judge(const DecodeResult& decoded, hal::Nanoseconds now) noexcept {
    ++counters_.datagrams;
    if (!decoded.ok()) {
        ++counters_.rejected[static_cast<std::size_t>(decoded.status)];
        if (decoded.status == DecodeStatus::kUnsupportedVersion) {
            ++counters_.foreign;
            ++counters_.foreign_version;
            return Verdict::kForeign;
        }
        if (decoded.status == DecodeStatus::kForeignTeamHash) {
            ++counters_.foreign;
            ++counters_.foreign_team;
            return Verdict::kForeign;
        }
        ++counters_.malformed;
        return Verdict::kMalformed;
    }
    const Header& h = decoded.header;
    // decode() may have been called without the hash check; judge it here too.
    if (h.team_hash != config_.team_hash) {
        ++counters_.rejected[static_cast<std::size_t>(DecodeStatus::kForeignTeamHash)];
        ++counters_.foreign;
        ++counters_.foreign_team;
        return Verdict::kForeign;
    }
    if (h.sender_id != config_.peer_id) {
        ++counters_.foreign;
        ++counters_.foreign_sender;
        return Verdict::kForeign;
    }
    Stream& s = streams_[static_cast<std::size_t>(h.type)];  // decode() vouched for the type
    if (s.baseline) {
        // RFC 1982 serial-number arithmetic: the signed 32-bit difference says
        // newer (> 0), same (0) or older (< 0) across the wrap at 2^32. The
        // ambiguous difference of exactly 2^31 comes out negative: dropped.
        const auto diff = static_cast<std::int32_t>(h.sequence - s.last_sequence);
        const bool silent =
            config_.resync_after > 0 && now - s.last_accepted > config_.resync_after;
        if (diff <= 0 && silent) {
            ++counters_.resyncs;
        } else if (diff == 0) {
            ++counters_.duplicates;
            return Verdict::kDuplicate;
        } else if (diff < 0) {
            ++counters_.out_of_order;
            return Verdict::kOutOfOrder;
        } else {
            counters_.lost += static_cast<std::uint32_t>(diff - 1);
        }
    }
    s.heard = true;
    s.baseline = true;
    s.last_sequence = h.sequence;
    s.last_accepted = now;
    last_accepted_ = now;
    any_accepted_ = true;
    ++counters_.accepted;
    sampleLatency(now, h.timestamp);
    return Verdict::kAccepted;
}

void LinkReceiver::sampleLatency(hal::Nanoseconds now, hal::Nanoseconds sender_timestamp) noexcept {
    const hal::Nanoseconds d = wrappingDifference(now, sender_timestamp);
    offset_estimate_ = offset_.add(now, d);
    // The estimate includes this sample, so the excess is >= 0.
    const hal::Nanoseconds excess = d - offset_estimate_;
    if (samples_ == 0) {
        min_excess_ = excess;
        max_excess_ = excess;
    } else {
        min_excess_ = std::min(min_excess_, excess);
        max_excess_ = std::max(max_excess_, excess);
    }
    ++samples_;
    sum_excess_ += static_cast<double>(excess);
}

LatencyStats LinkReceiver::latency() const noexcept {
    LatencyStats s;
    s.samples = samples_;
    s.offset_estimate = offset_estimate_;
    s.min_excess = min_excess_;
    s.max_excess = max_excess_;
    s.mean_excess = samples_ > 0 ? sum_excess_ / samples_ : 0.0;
    return s;
}

void LinkReceiver::resetLatencyStats() noexcept {
    samples_ = 0;
    min_excess_ = 0;
    max_excess_ = 0;
    sum_excess_ = 0.0;
}

void LinkReceiver::resetSequences() noexcept {
    for (Stream& s : streams_) s.baseline = false;
}

hal::Nanoseconds LinkReceiver::age(hal::Nanoseconds now) const noexcept {
    return any_accepted_ ? now - last_accepted_ : kNeverAccepted;
}

hal::Nanoseconds LinkReceiver::age(MessageType type, hal::Nanoseconds now) const noexcept {
    const auto slot = static_cast<std::size_t>(type);
    if (slot >= streams_.size() || !streams_[slot].heard) return kNeverAccepted;
    return now - streams_[slot].last_accepted;
}

}  // namespace rigidlift::firmware::link
