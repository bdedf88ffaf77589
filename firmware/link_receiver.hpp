// Receive bookkeeping for one peer on one link (the leader keeps one per
// follower and one for the ground station; a follower one for its leader),
// and this end's half of the link's authentication: the MAC keys of both
// directions, this boot's session, and what to echo to the peer.
//
// Acceptance (PROTOCOL.md, "Authentication" and "Replay protection"): a
// datagram is acted on only when its MAC verifies under the peer's key, it
// is fresh (it echoes our session and a timestamp of ours at most
// max_echo_age old, by our own clock), its session is not one we retired, and
// its sequence number is newer than the last accepted one of its type.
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
    std::uint16_t own_id = 0;     // our own id (0 = ground station): names the MAC keys
    std::uint64_t team_hash = 0;  // teamFileHash() of our own team file
    Credentials credentials{};    // the team key and our session nonce
    // Window of the running minimum that estimates the clock offset. Longer
    // windows ride out longer latency bursts; shorter ones follow clock drift
    // more closely (the estimate lags drift by at most drift * window).
    hal::Nanoseconds offset_window = 2 * hal::kNanosecondsPerSecond;
    // Freshness: the echoed timestamp of ours may be at most this old. It
    // must exceed our own send period to this peer plus the round trip (the
    // leader's telemetry runs at 10 Hz at the slowest); it bounds how late a
    // held-back genuine datagram can still be delivered.
    hal::Nanoseconds max_echo_age = 500'000'000;
    // After this long without an accepted datagram, what we echo is learnt
    // from MAC-verified datagrams that are not fresh (the peer has not heard
    // us lately: a boot, an outage). While datagrams are accepted, only those
    // teach the echo, so replayed ones cannot spoil it.
    hal::Nanoseconds relearn_after = 200'000'000;
};

// Sessions of the peer we stopped accepting (it rebooted): their datagrams are
// dropped as replayed. Four reboots within max_echo_age would be needed for a
// forgotten session to be fresh again.
inline constexpr int kRetiredSessions = 4;

enum class Verdict : std::uint8_t {
    kAccepted,         // new: act on it
    kDuplicate,        // same sequence number as the last accepted one
    kOutOfOrder,       // older than the last accepted one (serial-number arithmetic)
    kStale,            // authentic, but does not echo our session and a recent time of ours
    kReplayed,         // authentic, from a session of the peer we retired
    kUnauthenticated,  // no auth fields and MAC, or a MAC that does not verify
    kForeign,          // well-formed, but another protocol version, team file or sender
    kMalformed,        // anything else decode() rejects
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
    std::uint32_t stale = 0;            // authentic but not fresh (includes the boot handshake)
    std::uint32_t replayed = 0;         // from a retired session of the peer
    std::uint32_t unauthenticated = 0;  // no auth fields and MAC (e.g. an older protocol's layout)
    std::uint32_t bad_mac = 0;          // the MAC did not verify: forged or wrongly keyed
    std::uint32_t sessions = 0;         // sessions of the peer adopted (1 + its reboots)
    std::uint32_t strangers = 0;        // dropped by the link: from another address than the peer's
    // drain() calls that read hal::kMaxDatagramsPerTick datagrams and stopped there.
    std::uint32_t drains_at_bound = 0;
    // Decode rejections by reason, indexed by DecodeStatus (kOk stays 0).
    std::array<std::uint32_t, static_cast<std::size_t>(DecodeStatus::kCount)> rejected{};

    // Datagrams read and not accepted, whatever the reason.
    std::uint32_t dropped() const noexcept { return datagrams - accepted; }
    // Of those, the unauthenticated ones and those whose MAC did not verify.
    std::uint32_t unauthenticatedTotal() const noexcept { return unauthenticated + bad_mac; }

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
    // The header to send to the peer with: `h` (id, sequence, hash, time)
    // with the key of our direction and the auth fields (our session, the
    // echo of the peer's).
    SendHeader sign(SendHeader h) const noexcept;
    // DatagramLink::receive() reported a datagram too big for the buffer.
    void countOversize() noexcept;
    // DatagramLink::receive() dropped a datagram from another address.
    void countStranger() noexcept {
        ++counters_.datagrams;
        ++counters_.strangers;
    }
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
    // The peer's session we act on; 0 before its first accepted datagram.
    std::uint64_t peerSession() const noexcept { return accepted_session_; }

  private:
    struct Stream {
        bool heard = false;     // something of this type was ever accepted (for age)
        bool baseline = false;  // last_sequence is a baseline for ordering (this session)
        std::uint32_t last_sequence = 0;
        hal::Nanoseconds last_timestamp = 0;  // sender's clock
        hal::Nanoseconds last_accepted = 0;
    };
    Verdict judge(const DecodeResult& decoded, hal::Nanoseconds now) noexcept;
    Verdict judgeRejected(const DecodeResult& decoded) noexcept;
    bool fresh(const AuthFields& a, hal::Nanoseconds now) const noexcept;
    bool retired(std::uint64_t session) const noexcept;
    void adoptSession(std::uint64_t session) noexcept;
    void learnEcho(std::uint64_t session, hal::Nanoseconds timestamp) noexcept;
    void sampleLatency(hal::Nanoseconds now, hal::Nanoseconds sender_timestamp) noexcept;

    ReceiverConfig config_;
    MacKey rx_key_;  // peer -> us
    MacKey tx_key_;  // us -> peer
    std::uint64_t accepted_session_ = 0;
    std::array<std::uint64_t, kRetiredSessions> retired_{};
    std::size_t next_retired_ = 0;
    std::uint64_t echo_session_ = 0;
    hal::Nanoseconds echo_timestamp_ = 0;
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
        if (n == hal::kDroppedForeign) receiver.countStranger();
        if (n < 0) continue;
        const LinkReceiver::Reception r = receiver.receive(
            std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)), now);
        if (r.verdict == Verdict::kAccepted) on_accepted(r.decoded);
    }
    receiver.countDrainAtBound();
    return true;
}

}  // namespace rigidlift::firmware::link
