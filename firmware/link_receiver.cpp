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
    : config_(config),
      rx_key_(deriveMacKey(config.credentials.key, config.peer_id, config.own_id)),
      tx_key_(deriveMacKey(config.credentials.key, config.own_id, config.peer_id)),
      offset_(config.offset_window) {}

LinkReceiver::Reception LinkReceiver::receive(std::span<const std::uint8_t> datagram,
                                              hal::Nanoseconds now) noexcept {
    Reception r{Verdict::kMalformed, decode(datagram, config_.team_hash, rx_key_)};
    r.verdict = judge(r.decoded, now);
    return r;
}

SendHeader LinkReceiver::sign(SendHeader h) const noexcept {
    h.key = &tx_key_;
    h.auth.session = config_.credentials.session;
    h.auth.echo_session = echo_session_;
    h.auth.echo_timestamp = echo_timestamp_;
    return h;
}

bool LinkReceiver::fresh(const AuthFields& a, hal::Nanoseconds now) const noexcept {
    // Written without now - echo_timestamp: the echo is the peer's number
    // (authentic, but a buggy peer's all the same), so no subtraction of it
    // may overflow. `now` is our monotonic clock, far from INT64_MIN.
    return a.echo_session == config_.credentials.session && a.echo_timestamp <= now &&
           a.echo_timestamp >= now - config_.max_echo_age;
}

bool LinkReceiver::retired(std::uint64_t session) const noexcept {
    return std::find(retired_.begin(), retired_.end(), session) != retired_.end();
}

void LinkReceiver::adoptSession(std::uint64_t session) noexcept {
    if (accepted_session_ != 0) {
        retired_[next_retired_] = accepted_session_;
        next_retired_ = (next_retired_ + 1) % retired_.size();
    }
    accepted_session_ = session;
    ++counters_.sessions;
    // A new boot of the peer: new sequence numbers and a new clock.
    for (Stream& s : streams_) s.baseline = false;
    offset_.reset();
}

void LinkReceiver::learnEcho(std::uint64_t session, hal::Nanoseconds timestamp) noexcept {
    if (session != echo_session_) {
        echo_session_ = session;
        echo_timestamp_ = timestamp;
    } else {
        echo_timestamp_ = std::max(echo_timestamp_, timestamp);
    }
}

void LinkReceiver::countOversize() noexcept {
    ++counters_.datagrams;
    ++counters_.malformed;
    ++counters_.rejected[static_cast<std::size_t>(DecodeStatus::kTooLong)];
}

Verdict LinkReceiver::judgeRejected(const DecodeResult& decoded) noexcept {
    ++counters_.rejected[static_cast<std::size_t>(decoded.status)];
    switch (decoded.status) {
        case DecodeStatus::kUnauthenticated:
            ++counters_.unauthenticated;
            return Verdict::kUnauthenticated;
        case DecodeStatus::kBadMac:
            // The key is the peer's: another sender's datagram fails the MAC
            // too, and is counted for what it is.
            if (decoded.header.sender_id != config_.peer_id) {
                ++counters_.foreign;
                ++counters_.foreign_sender;
                return Verdict::kForeign;
            }
            ++counters_.bad_mac;
            return Verdict::kUnauthenticated;
        case DecodeStatus::kUnsupportedVersion:
            ++counters_.foreign;
            ++counters_.foreign_version;
            return Verdict::kForeign;
        case DecodeStatus::kForeignTeamHash:
            ++counters_.foreign;
            ++counters_.foreign_team;
            return Verdict::kForeign;
        default:
            ++counters_.malformed;
            return Verdict::kMalformed;
    }
}

Verdict LinkReceiver::judge(const DecodeResult& decoded, hal::Nanoseconds now) noexcept {
    ++counters_.datagrams;
    if (!decoded.ok()) return judgeRejected(decoded);
    const Header& h = decoded.header;
    if (h.sender_id != config_.peer_id) {
        ++counters_.foreign;
        ++counters_.foreign_sender;
        return Verdict::kForeign;
    }
    // The MAC verified (decode): the header and auth fields are the peer's.
    const AuthFields& a = decoded.auth;
    if (retired(a.session)) {
        ++counters_.replayed;
        return Verdict::kReplayed;
    }
    if (!fresh(a, now)) {
        ++counters_.stale;
        // Not acted on; but while nothing is accepted this is how the peer's
        // session and clock are learnt, so that our next datagram echoes them.
        const bool silent = !any_accepted_ || now - last_accepted_ > config_.relearn_after;
        if (silent) learnEcho(a.session, h.timestamp);
        return Verdict::kStale;
    }
    // Fresh, so made after the peer heard us within max_echo_age: a session we
    // have not retired is the peer's newest boot.
    if (a.session != accepted_session_) adoptSession(a.session);
    Stream& s = streams_[static_cast<std::size_t>(h.type)];  // decode() vouched for the type
    if (s.baseline) {
        // RFC 1982 serial-number arithmetic: the signed 32-bit difference says
        // newer (> 0), same (0) or older (< 0) across the wrap at 2^32. The
        // ambiguous difference of exactly 2^31 comes out negative: dropped.
        // Within a session sequence numbers never go back, so there is no
        // window for reordering: an older one is a replay or too late anyway.
        const auto diff = static_cast<std::int32_t>(h.sequence - s.last_sequence);
        if (diff == 0) {
            ++counters_.duplicates;
            return Verdict::kDuplicate;
        }
        if (diff < 0 || h.timestamp < s.last_timestamp) {
            ++counters_.out_of_order;
            return Verdict::kOutOfOrder;
        }
        counters_.lost += static_cast<std::uint32_t>(diff - 1);
    }
    s.heard = true;
    s.baseline = true;
    s.last_sequence = h.sequence;
    s.last_timestamp = h.timestamp;
    s.last_accepted = now;
    learnEcho(a.session, h.timestamp);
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

hal::Nanoseconds LinkReceiver::age(hal::Nanoseconds now) const noexcept {
    return any_accepted_ ? now - last_accepted_ : kNeverAccepted;
}

hal::Nanoseconds LinkReceiver::age(MessageType type, hal::Nanoseconds now) const noexcept {
    const auto slot = static_cast<std::size_t>(type);
    if (slot >= streams_.size() || !streams_[slot].heard) return kNeverAccepted;
    return now - streams_[slot].last_accepted;
}

}  // namespace rigidlift::firmware::link
