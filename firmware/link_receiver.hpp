// Receive bookkeeping for one peer on one link (the leader keeps one per
// follower and one for the ground station; a follower one for its leader).
//
// The boards' clocks are not synchronised, so every judgement of freshness
// uses the RECEIVER's clock: age() is the time since the last accepted message
// by the receiver's own clock, and lost messages show as sequence gaps. The
// sender's timestamp is used only for latency statistics, through an estimated
// clock offset (LatencyStats). Runs on the 1 kHz path: fixed-size state, no
// heap, no exceptions, no locks.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <span>

#include "firmware/link_protocol.hpp"
#include "hal/clock.hpp"
#include "hal/datagram_link.hpp"

namespace rigidlift::firmware::link {

struct ReceiverConfig {
    std::uint16_t peer_id = 0;    // the only sender accepted on this link
    std::uint64_t team_hash = 0;  // teamFileHash() of our own team file
    // Window of the running minimum that estimates the clock offset. Longer
    // windows ride out longer latency bursts; shorter ones follow clock drift
    // more closely (the estimate lags drift by at most drift * window).
    hal::Nanoseconds offset_window = 2 * hal::kNanosecondsPerSecond;
    // After this long without an accepted message of a type, the next valid
    // one of that type is accepted whatever its sequence number, as a new
    // baseline: a rebooted sender starts again from 0 and would otherwise look
    // "out of order" for 2^31 messages. 0 disables it.
    hal::Nanoseconds resync_after = hal::kNanosecondsPerSecond;
};

enum class Verdict : std::uint8_t {
    kAccepted,    // new: act on it
    kDuplicate,   // same sequence number as the last accepted one
    kOutOfOrder,  // older than the last accepted one (serial-number arithmetic)
    kForeign,     // well-formed, but another protocol version, team file or sender
    kMalformed,   // anything else decode() rejects
};

struct LinkCounters {
    std::uint32_t datagrams = 0;  // every datagram offered, whatever its fate
    std::uint32_t accepted = 0;
    std::uint32_t duplicates = 0;
    std::uint32_t out_of_order = 0;
    std::uint32_t foreign = 0;  // = foreign_version + foreign_team + foreign_sender
    std::uint32_t foreign_version = 0;
    std::uint32_t foreign_team = 0;
    std::uint32_t foreign_sender = 0;
    std::uint32_t malformed = 0;  // decode rejections other than version and team hash
    // Sequence numbers skipped between two accepted messages of a type. One that
    // arrives later anyway is dropped as out of order and stays counted here.
    std::uint32_t lost = 0;
    std::uint32_t resyncs = 0;  // baselines taken after resync_after of silence
    // drain() calls that read hal::kMaxDatagramsPerTick datagrams and stopped there.
    std::uint32_t drains_at_bound = 0;
    // Decode rejections by reason, indexed by DecodeStatus (kOk stays 0).
    std::array<std::uint32_t, static_cast<std::size_t>(DecodeStatus::kCount)> rejected{};

    std::uint32_t rejectedFor(DecodeStatus s) const noexcept {
        return rejected[static_cast<std::size_t>(s)];
    }
};

// Latency statistics of accepted messages. With d = receive_time -
// sender_timestamp (each on its own clock), d = clock offset + latency. The
// offset estimate is the minimum of d over the last offset_window of receive
// time, i.e. offset + the smallest latency seen lately; latency_excess = d -
// estimate is the latency above that minimum (queuing, jitter, bursts). The
// absolute one-way latency is not observable without synchronised clocks.
struct LatencyStats {
    std::uint32_t samples = 0;
    hal::Nanoseconds offset_estimate = 0;  // current; meaningless while samples == 0
    hal::Nanoseconds min_excess = 0;
    hal::Nanoseconds max_excess = 0;
    double mean_excess = 0.0;  // ns
};

inline constexpr hal::Nanoseconds kNeverAccepted = std::numeric_limits<hal::Nanoseconds>::max();

// The minimum of timestamped values over a sliding window, in kBuckets
// buckets of window / kBuckets each: fixed memory, O(kBuckets) per sample. It
// covers the current bucket and the kBuckets - 1 before it, so a sample leaves
// the minimum between (kBuckets - 1) / kBuckets and 1 window after it arrived.
class WindowedMinimum {
  public:
    static constexpr int kBuckets = 8;

    explicit WindowedMinimum(hal::Nanoseconds window) noexcept;
    // Adds `value` observed at `now` (non-decreasing) and returns the minimum.
    hal::Nanoseconds add(hal::Nanoseconds now, hal::Nanoseconds value) noexcept;
    void reset() noexcept { started_ = false; }

  private:
    hal::Nanoseconds width_;
    hal::Nanoseconds origin_ = 0;
    std::int64_t current_ = 0;  // index of the current bucket since origin_
    bool started_ = false;
    std::array<hal::Nanoseconds, kBuckets> min_{};
    std::array<bool, kBuckets> used_{};
};

class LinkReceiver {
  public:
    explicit LinkReceiver(const ReceiverConfig& config) noexcept;
    // An unconfigured receiver (peer 0, hash 0), so fixed arrays of them can be
    // built and configured at boot.
    LinkReceiver() noexcept : LinkReceiver(ReceiverConfig{}) {}

    struct Reception {
        Verdict verdict;
        DecodeResult decoded;  // the message when verdict == kAccepted
    };
    // Decodes one datagram (checked against our team hash) and judges it.
    Reception receive(std::span<const std::uint8_t> datagram, hal::Nanoseconds now) noexcept;
    // Judges an already decoded datagram; receive() is decode() + judge().
    Verdict judge(const DecodeResult& decoded, hal::Nanoseconds now) noexcept;
    // DatagramLink::receive() reported a datagram too big for the buffer.
    void countOversize() noexcept;
    // drain() stopped at hal::kMaxDatagramsPerTick.
    void countDrainAtBound() noexcept { ++counters_.drains_at_bound; }

    // Receiver-clock time since the last accepted message (of any type, or of
    // `type`); kNeverAccepted before the first one.
    hal::Nanoseconds age(hal::Nanoseconds now) const noexcept;
    hal::Nanoseconds age(MessageType type, hal::Nanoseconds now) const noexcept;
    // True when age exceeds `timeout` (or nothing was ever accepted).
    bool stale(hal::Nanoseconds now, hal::Nanoseconds timeout) const noexcept {
        return age(now) > timeout;
    }
    bool stale(MessageType type, hal::Nanoseconds now, hal::Nanoseconds timeout) const noexcept {
        return age(type, now) > timeout;
    }

    const LinkCounters& counters() const noexcept { return counters_; }
    LatencyStats latency() const noexcept;
    // Restarts min/mean/max (e.g. per telemetry period); keeps the offset estimate.
    void resetLatencyStats() noexcept;
    // Forgets every stream's sequence baseline (e.g. when the peer was declared lost).
    void resetSequences() noexcept;

  private:
    struct Stream {
        bool heard = false;     // something of this type was ever accepted (for age)
        bool baseline = false;  // last_sequence is a baseline for ordering
        std::uint32_t last_sequence = 0;
        hal::Nanoseconds last_accepted = 0;
    };
    void sampleLatency(hal::Nanoseconds now, hal::Nanoseconds sender_timestamp) noexcept;

    ReceiverConfig config_;
    LinkCounters counters_{};
    std::array<Stream, kMessageTypeSlots> streams_{};
    hal::Nanoseconds last_accepted_ = 0;
    bool any_accepted_ = false;
    WindowedMinimum offset_;
    hal::Nanoseconds offset_estimate_ = 0;
    std::uint32_t samples_ = 0;
    hal::Nanoseconds min_excess_ = 0;
    hal::Nanoseconds max_excess_ = 0;
    double sum_excess_ = 0.0;
};

// Reads the datagrams waiting on `link` through `receiver` (judged at `now`),
// at most hal::kMaxDatagramsPerTick of them, and calls
// `on_accepted(const DecodeResult&)` for each one it accepts; the rest wait
// in the socket for the next tick (PROTOCOL.md, "Receive loops"). Returns
// true when it stopped at the bound (counted in drains_at_bound): a UDP
// socket cannot tell how many are waiting, so more may be, or none. The loop
// every role runs each tick; `buffer` is the caller's fixed buffer.
template <class OnAccepted>
bool drain(hal::DatagramLink& link, LinkReceiver& receiver, std::span<std::uint8_t> buffer,
           hal::Nanoseconds now, OnAccepted&& on_accepted) noexcept {
    for (int k = 0; k < hal::kMaxDatagramsPerTick; ++k) {
        const int n = link.receive(buffer);
        if (n == 0) return false;
        if (n == hal::kDroppedOversize) receiver.countOversize();
        if (n < 0) continue;  // a stranger's datagram: the link counts those
        const LinkReceiver::Reception r = receiver.receive(
            std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)), now);
        if (r.verdict == Verdict::kAccepted) on_accepted(r.decoded);
    }
    receiver.countDrainAtBound();
    return true;
}

}  // namespace rigidlift::firmware::link
