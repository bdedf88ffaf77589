// Receive bookkeeping: accept/drop decisions and their counters, sequence
// arithmetic across the 2^32 wrap, staleness by the receiver's clock with an
// offset and drifting sender clock, and latency statistics under a known
// latency pattern.
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <thread>
#include <vector>

#include "firmware/crc32c.hpp"
#include "firmware/link_protocol.hpp"
#include "firmware/link_receiver.hpp"
#include "hal/linux/udp_link.hpp"

#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware::link;
using rigidlift::hal::Nanoseconds;

namespace {

constexpr std::uint64_t kHash = 0xA5A5A5A55A5A5A5Aull;
constexpr std::uint16_t kLeader = 1;
constexpr Nanoseconds kMs = 1'000'000;
constexpr Nanoseconds kSec = hal::kNanosecondsPerSecond;

using Bytes = std::vector<std::uint8_t>;

Bytes command(std::uint32_t sequence, Nanoseconds sender_time = 0, std::uint16_t sender = kLeader,
              std::uint64_t hash = kHash) {
    FollowerCommand m;
    m.target_id = 2;
    m.u = {10.0, 0.0, 0.0, 0.0};
    Bytes out(kMaxDatagramSize);
    out.resize(encode(m, SendHeader{sender, sequence, hash, sender_time}, out));
    return out;
}

Bytes health(std::uint32_t sequence) {
    Bytes out(kMaxDatagramSize);
    out.resize(encode(FollowerHealth{}, SendHeader{kLeader, sequence, kHash, 0}, out));
    return out;
}

void reseal(Bytes& b) {
    const std::uint32_t crc =
        firmware::crc32c(std::span<const std::uint8_t>(b).first(b.size() - 4));
    for (int k = 0; k < 4; ++k) b[b.size() - 4 + k] = static_cast<std::uint8_t>(crc >> (8 * k));
}

ReceiverConfig config() {
    ReceiverConfig c;
    c.peer_id = kLeader;
    c.team_hash = kHash;
    return c;
}

Verdict feed(LinkReceiver& r, const Bytes& b, Nanoseconds now) {
    return r.receive(b, now).verdict;
}

}  // namespace

TEST_GROUP(LinkReceiver){};

TEST(LinkReceiver, InOrderStreamIsAcceptedAndDelivered) {
    LinkReceiver r(config());
    for (std::uint32_t s = 10; s < 20; ++s) {
        const LinkReceiver::Reception rx = r.receive(command(s), s * kMs);
        CHECK(rx.verdict == Verdict::kAccepted);
        CHECK(rx.decoded.get<FollowerCommand>() != nullptr);
    }
    CHECK_EQUAL(10u, r.counters().datagrams);
    CHECK_EQUAL(10u, r.counters().accepted);
    CHECK_EQUAL(0u, r.counters().lost);
}

TEST(LinkReceiver, DuplicatesAndOlderMessagesAreDroppedAndCounted) {
    LinkReceiver r(config());
    CHECK(feed(r, command(5), 0) == Verdict::kAccepted);
    CHECK(feed(r, command(5), 1) == Verdict::kDuplicate);
    CHECK(feed(r, command(6), 2) == Verdict::kAccepted);
    CHECK(feed(r, command(4), 3) == Verdict::kOutOfOrder);
    CHECK(feed(r, command(5), 4) == Verdict::kOutOfOrder);
    CHECK(feed(r, command(6), 5) == Verdict::kDuplicate);
    const LinkCounters& c = r.counters();
    CHECK_EQUAL(2u, c.accepted);
    CHECK_EQUAL(2u, c.duplicates);
    CHECK_EQUAL(2u, c.out_of_order);
    CHECK_EQUAL(6u, c.datagrams);
    // A dropped message does not refresh the link: age counts from seq 6 at t = 2.
    CHECK_EQUAL(98, r.age(100));
}

TEST(LinkReceiver, GapsCountAsLostAndALateArrivalStaysLost) {
    LinkReceiver r(config());
    feed(r, command(1), 0);
    feed(r, command(2), 1);
    CHECK(feed(r, command(5), 2) == Verdict::kAccepted);  // 3 and 4 missing
    CHECK_EQUAL(2u, r.counters().lost);
    CHECK(feed(r, command(3), 3) == Verdict::kOutOfOrder);  // reordered: too late to use
    CHECK_EQUAL(2u, r.counters().lost);
    CHECK_EQUAL(1u, r.counters().out_of_order);
    feed(r, command(105), 4);
    CHECK_EQUAL(101u, r.counters().lost);
}

TEST(LinkReceiver, SequenceArithmeticAcrossTheWrap) {
    LinkReceiver r(config());
    CHECK(feed(r, command(0xFFFFFFFEu), 0) == Verdict::kAccepted);
    CHECK(feed(r, command(0xFFFFFFFFu), 1) == Verdict::kAccepted);
    CHECK(feed(r, command(0), 2) == Verdict::kAccepted);
    CHECK(feed(r, command(1), 3) == Verdict::kAccepted);
    CHECK(feed(r, command(0xFFFFFFFFu), 4) == Verdict::kOutOfOrder);  // before 0 in serial order
    CHECK(feed(r, command(1), 5) == Verdict::kDuplicate);
    CHECK_EQUAL(0u, r.counters().lost);
    // A gap across the wrap: 0xFFFFFFF0 .. 0x0000000F skips 30 numbers.
    LinkReceiver g(config());
    feed(g, command(0xFFFFFFF0u), 0);
    CHECK(feed(g, command(0x0000000Fu), 1) == Verdict::kAccepted);
    CHECK_EQUAL(30u, g.counters().lost);
    // 2^31 - 1 ahead is newer; exactly 2^31 is ambiguous (RFC 1982) and dropped.
    LinkReceiver h(config());
    feed(h, command(0), 0);
    CHECK(feed(h, command(0x80000000u), 1) == Verdict::kOutOfOrder);
    CHECK(feed(h, command(0x7FFFFFFFu), 2) == Verdict::kAccepted);
}

TEST(LinkReceiver, EachMessageTypeHasItsOwnSequence) {
    LinkReceiver r(config());
    CHECK(feed(r, command(100), 0) == Verdict::kAccepted);
    CHECK(feed(r, health(3), 1) == Verdict::kAccepted);  // not "older than 100"
    CHECK(feed(r, health(4), 2) == Verdict::kAccepted);
    CHECK(feed(r, command(101), 3) == Verdict::kAccepted);
    CHECK_EQUAL(0u, r.counters().lost);
    CHECK_EQUAL(7, r.age(MessageType::kFollowerCommand, 10));
    CHECK_EQUAL(8, r.age(MessageType::kFollowerHealth, 10));
    CHECK_EQUAL(kNeverAccepted, r.age(MessageType::kTelemetry, 10));
}

TEST(LinkReceiver, ForeignMessagesAreCountedByCause) {
    LinkReceiver r(config());
    CHECK(feed(r, command(1, 0, kLeader, kHash ^ 0x10), 0) == Verdict::kForeign);
    CHECK(feed(r, command(2, 0, 7), 1) == Verdict::kForeign);  // another sender
    Bytes other_version = command(3);
    other_version[4] = kProtocolVersion + 1;
    CHECK(feed(r, other_version, 2) == Verdict::kForeign);
    const LinkCounters& c = r.counters();
    CHECK_EQUAL(3u, c.foreign);
    CHECK_EQUAL(1u, c.foreign_team);
    CHECK_EQUAL(1u, c.foreign_sender);
    CHECK_EQUAL(1u, c.foreign_version);
    CHECK_EQUAL(1u, c.rejectedFor(DecodeStatus::kForeignTeamHash));
    CHECK_EQUAL(1u, c.rejectedFor(DecodeStatus::kUnsupportedVersion));
    CHECK_EQUAL(0u, c.accepted);
    CHECK_EQUAL(kNeverAccepted, r.age(10));  // nothing foreign refreshes the link
    // judge() on a result decoded without the hash check still rejects the hash.
    CHECK(r.judge(decode(command(4, 0, kLeader, 0)), 3) == Verdict::kForeign);
    CHECK_EQUAL(2u, c.foreign_team);
    // A foreign message with a high sequence number did not poison the stream.
    CHECK(feed(r, command(1), 4) == Verdict::kAccepted);
}

TEST(LinkReceiver, EveryMalformedReasonIsCounted) {
    LinkReceiver r(config());
    const Bytes good = command(1);
    Bytes flipped = good;
    flipped[40] ^= 0x01;
    Bytes magic = good;
    magic[0] = 0;
    Bytes auth = good;
    auth[6] = kFlagAuthTagFollows;
    reseal(auth);
    Bytes type = good;
    type[5] = 9;
    reseal(type);
    Bytes length = good;
    length[10] = 21;
    reseal(length);
    Bytes nan = good;
    nan[kHeaderSize + 4 + 2] = 0xC0;  // f: 0x7FC00000 = quiet NaN
    nan[kHeaderSize + 4 + 3] = 0x7F;
    reseal(nan);
    Bytes mode = good;
    mode[kHeaderSize + 2] = 9;
    reseal(mode);
    const std::array<std::pair<Bytes, DecodeStatus>, 8> cases = {{
        {Bytes(good.begin(), good.begin() + 20), DecodeStatus::kTooShort},
        {Bytes(kMaxDatagramSize + 1, 0), DecodeStatus::kTooLong},
        {magic, DecodeStatus::kBadMagic},
        {flipped, DecodeStatus::kBadCrc},
        {auth, DecodeStatus::kUnsupportedFlags},
        {type, DecodeStatus::kUnknownType},
        {length, DecodeStatus::kLengthMismatch},
        {nan, DecodeStatus::kNonFiniteField},
    }};
    std::uint32_t expected_malformed = 0;
    for (const auto& [bytes, status] : cases) {
        CHECK(feed(r, bytes, 0) == Verdict::kMalformed);
        ++expected_malformed;
        CHECK_EQUAL_TEXT(1u, r.counters().rejectedFor(status), toString(status));
    }
    CHECK(feed(r, mode, 0) == Verdict::kMalformed);
    CHECK_EQUAL(1u, r.counters().rejectedFor(DecodeStatus::kFieldOutOfRange));
    r.countOversize();
    CHECK_EQUAL(2u, r.counters().rejectedFor(DecodeStatus::kTooLong));
    CHECK_EQUAL(expected_malformed + 2, r.counters().malformed);
    CHECK_EQUAL(expected_malformed + 2, r.counters().datagrams);
    CHECK_EQUAL(0u, r.counters().accepted);
    CHECK_EQUAL(0u, r.counters().rejectedFor(DecodeStatus::kOk));
    CHECK(feed(r, good, 1) == Verdict::kAccepted);
}

TEST(LinkReceiver, StalenessIsJudgedByTheReceiversClock) {
    // The sender's clock reads 3.7 s ahead and runs 80 ppm fast; its timestamps
    // must not matter to age(). The receiver's clock starts at 100 s.
    LinkReceiver r(config());
    const Nanoseconds t0 = 100 * kSec;
    const auto sender_clock = [](Nanoseconds receiver_time) {
        return 3'700 * kMs + receiver_time + receiver_time * 80 / 1'000'000;
    };
    CHECK(r.stale(t0, 20 * kMs));  // never heard: stale
    Nanoseconds last = 0;
    for (std::uint32_t k = 0; k < 1000; ++k) {
        const Nanoseconds sent = t0 + k * kMs;
        last = sent + 2 * kMs;  // 2 ms in flight
        CHECK(feed(r, command(k, sender_clock(sent)), last) == Verdict::kAccepted);
        CHECK_EQUAL(0, r.age(last));
    }
    const Nanoseconds timeout = 20 * kMs;
    CHECK_EQUAL(timeout, r.age(last + timeout));
    CHECK_FALSE(r.stale(last + timeout, timeout));
    CHECK(r.stale(last + timeout + 1, timeout));
    CHECK(r.stale(MessageType::kFollowerCommand, last + timeout + 1, timeout));
    // A message whose sender timestamp claims it is brand new (sender clock
    // stepped an hour ahead) but with a duplicate sequence does not refresh it...
    feed(r, command(999, sender_clock(last) + 3600 * kSec), last + 5 * kMs);
    CHECK_EQUAL(timeout, r.age(last + timeout));
    // ...and a fresh one with a timestamp from an hour ago does: receipt is what counts.
    feed(r, command(1000, sender_clock(last) - 3600 * kSec), last + 30 * kMs);
    CHECK_EQUAL(0, r.age(last + 30 * kMs));
}

TEST(LinkReceiver, ARebootedSenderIsResynchronisedAfterSilence) {
    ReceiverConfig c = config();
    c.resync_after = 500 * kMs;
    LinkReceiver r(c);
    feed(r, command(50'000), 0);
    CHECK(feed(r, command(0), 499 * kMs) == Verdict::kOutOfOrder);  // not silent long enough
    CHECK(feed(r, command(0), 501 * kMs) == Verdict::kAccepted);    // > 500 ms since seq 50000
    CHECK_EQUAL(1u, r.counters().resyncs);
    CHECK(feed(r, command(1), 502 * kMs) == Verdict::kAccepted);
    CHECK(feed(r, command(0), 503 * kMs) == Verdict::kOutOfOrder);
    CHECK_EQUAL(0u, r.counters().lost);
    // With resync disabled the old baseline holds however long the silence.
    c.resync_after = 0;
    LinkReceiver strict(c);
    feed(strict, command(50'000), 0);
    CHECK(feed(strict, command(0), 3600 * kSec) == Verdict::kOutOfOrder);
    strict.resetSequences();  // the application declared the peer lost
    CHECK(feed(strict, command(0), 3601 * kSec) == Verdict::kAccepted);
    CHECK_EQUAL(0, strict.age(3601 * kSec));
}

TEST(LinkReceiver, WindowedMinimumForgetsOldSamples) {
    WindowedMinimum w(800);  // buckets of 100 ns
    CHECK_EQUAL(50, w.add(0, 50));
    CHECK_EQUAL(50, w.add(10, 70));
    CHECK_EQUAL(50, w.add(799, 90));  // bucket 7: bucket 0 still inside
    CHECK_EQUAL(70, w.add(800, 70));  // bucket 8 replaces bucket 0, which held 50 and 70
    CHECK_EQUAL(70, w.add(850, 75));
    CHECK_EQUAL(75, w.add(10'000, 75));  // a long gap clears everything
}

namespace {

// Feeds 1 kHz messages for `seconds` with a sender clock at +3.7 s running
// `drift` fast (fraction), whose latency repeats `pattern`; returns the
// receiver. The ideal excess of each message is its latency minus the
// pattern's minimum.
LinkReceiver runLatencyPattern(double drift, const std::vector<Nanoseconds>& pattern, int seconds,
                               Nanoseconds window) {
    ReceiverConfig c = config();
    c.offset_window = window;
    LinkReceiver r(c);
    const Nanoseconds t0 = 50 * kSec;  // receiver time of the first send
    for (std::uint32_t k = 0; k < static_cast<std::uint32_t>(1000 * seconds); ++k) {
        const Nanoseconds true_send = t0 + k * kMs;
        const auto sender_time =
            static_cast<Nanoseconds>(3.7e9 + static_cast<double>(true_send) * (1.0 + drift));
        const Nanoseconds latency = pattern[k % pattern.size()];
        CHECK(feed(r, command(k, sender_time), true_send + latency) == Verdict::kAccepted);
    }
    return r;
}

}  // namespace

TEST(LinkReceiver, LatencyStatisticsUnderAKnownPattern) {
    // 2 ms base latency, with jitter and a 6 ms spike every 10th message.
    const std::vector<Nanoseconds> pattern = {2 * kMs,   2'500'000, 3 * kMs, 2 * kMs,   2'200'000,
                                              2'800'000, 2 * kMs,   8 * kMs, 2'100'000, 2'400'000};
    double mean = 0;
    for (const Nanoseconds l : pattern) mean += static_cast<double>(l - 2 * kMs);
    mean /= static_cast<double>(pattern.size());
    const Nanoseconds window = 2 * kSec;
    for (const double drift : {0.0, 80e-6, -80e-6}) {
        const LinkReceiver r = runLatencyPattern(drift, pattern, 10, window);
        const LatencyStats s = r.latency();
        CHECK_EQUAL(10'000u, s.samples);
        // The windowed minimum lags a drifting offset by at most |drift| * window
        // (the age of the oldest sample it may still hold); +2 ns for the
        // rounding of the sender's timestamps to whole nanoseconds.
        const double tolerance = std::fabs(drift) * static_cast<double>(window) + 2.0;
        DOUBLES_EQUAL(0.0, static_cast<double>(s.min_excess), tolerance);
        DOUBLES_EQUAL(6e6, static_cast<double>(s.max_excess), tolerance);
        DOUBLES_EQUAL(mean, s.mean_excess, tolerance);
        CHECK(s.min_excess >= 0);
        // The offset estimate is (receiver - sender clock) + minimum latency at
        // the last sample: receive time t + 2 ms against sender time 3.7 s + t (1 + drift).
        const double t_last = 50e9 + 9'999e6;
        const double expected_offset = -3.7e9 - drift * t_last + 2e6;
        DOUBLES_EQUAL(expected_offset, static_cast<double>(s.offset_estimate), tolerance);
    }
}

TEST(LinkReceiver, WithoutTheOffsetWindowDriftWouldCorruptTheExcess) {
    // The same pattern with a 10x longer window and 10x the drift: the error
    // bound |drift| * window grows to 8 ms, and the measured excess shows it,
    // so the window really is what keeps the statistics honest.
    const std::vector<Nanoseconds> pattern = {2 * kMs};
    const LinkReceiver r = runLatencyPattern(-800e-6, pattern, 10, 20 * kSec);
    CHECK(r.latency().max_excess > 4 * kMs);
    const LinkReceiver short_window = runLatencyPattern(-800e-6, pattern, 10, 2 * kSec / 10);
    CHECK(short_window.latency().max_excess <= static_cast<Nanoseconds>(800e-6 * 2e8) + 2);
}

TEST(LinkReceiver, ResetLatencyStatsKeepsTheOffset) {
    LinkReceiver r = runLatencyPattern(0.0, {2 * kMs, 3 * kMs}, 1, 2 * kSec);
    const Nanoseconds offset = r.latency().offset_estimate;
    r.resetLatencyStats();
    CHECK_EQUAL(0u, r.latency().samples);
    CHECK_EQUAL(offset, r.latency().offset_estimate);
    feed(r, command(5000, 0), 100 * kSec);
    CHECK_EQUAL(1u, r.latency().samples);
}

TEST_GROUP(LinkDrain){};

namespace {

// Sends FollowerHealth sequences [first, first + count) from kLeader.
void flood(hal::DatagramLink& link, std::uint32_t first, int count) {
    for (int k = 0; k < count; ++k) CHECK(link.send(health(first + static_cast<std::uint32_t>(k))));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // loopback has delivered
}

}  // namespace

TEST(LinkDrain, AFloodOnARealSocketIsReadAtMostTheBoundPerTickTheRestNextTick) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    std::string error;
    hal::linux_board::UdpLinkPair p = hal::linux_board::openUdpLinkPair("127.0.0.1", error);
    CHECK(p.a && p.b);
    const int bound = hal::kMaxDatagramsPerTick;
    flood(*p.a, 0, 2 * bound + 3);
    LinkReceiver rx(config());
    std::array<std::uint8_t, kMaxDatagramSize> buffer{};
    std::vector<std::uint32_t> seen;
    const auto tick = [&](Nanoseconds now) {
        return drain(*p.b, rx, buffer, now,
                     [&](const DecodeResult& d) { seen.push_back(d.header.sequence); });
    };
    CHECK(tick(1 * kMs));  // stopped at the bound: the rest wait in the socket
    CHECK_EQUAL(static_cast<std::size_t>(bound), seen.size());
    CHECK(tick(2 * kMs));
    CHECK_EQUAL(static_cast<std::size_t>(2 * bound), seen.size());
    CHECK_FALSE(tick(3 * kMs));  // the last 3, then the socket is empty
    CHECK_EQUAL(static_cast<std::size_t>(2 * bound + 3), seen.size());
    CHECK_FALSE(tick(4 * kMs));
    CHECK_EQUAL(static_cast<std::size_t>(2 * bound + 3), seen.size());
    // Nothing lost or reordered by waiting: every one read, in order.
    for (std::size_t k = 0; k < seen.size(); ++k) CHECK_EQUAL(k, seen[k]);
    CHECK_EQUAL(0u, rx.counters().lost);
    CHECK_EQUAL(2u, rx.counters().drains_at_bound);
    // Exactly the bound's worth waiting also counts: a socket cannot tell
    // that nothing more is behind them.
    flood(*p.a, 100, bound);
    CHECK(tick(5 * kMs));
    CHECK_EQUAL(3u, rx.counters().drains_at_bound);
    CHECK_FALSE(tick(6 * kMs));
}

TEST(LinkDrain, DroppedDatagramsCountTowardsTheBound) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    // Oversize datagrams and a stranger's are read too: they use up the
    // tick's reads like any other, so no sender can make one tick unbounded.
    std::string error;
    hal::linux_board::UdpLinkPair p = hal::linux_board::openUdpLinkPair("127.0.0.1", error);
    CHECK(p.a && p.b);
    auto stranger = hal::linux_board::UdpLink::open(
        "127.0.0.1:0", "127.0.0.1:" + std::to_string(p.b->localPort()), error);
    CHECK(stranger.has_value());
    const int bound = hal::kMaxDatagramsPerTick;
    const std::vector<std::uint8_t> big(kMaxDatagramSize + 1, 0);
    for (int k = 0; k < bound; ++k) CHECK(stranger->send(health(static_cast<std::uint32_t>(k))));
    for (int k = 0; k < bound; ++k) CHECK(p.a->send(big));
    flood(*p.a, 0, 1);
    LinkReceiver rx(config());
    std::array<std::uint8_t, kMaxDatagramSize> buffer{};
    int accepted = 0;
    const auto tick = [&](Nanoseconds now) {
        return drain(*p.b, rx, buffer, now, [&](const DecodeResult&) { ++accepted; });
    };
    CHECK(tick(1 * kMs));  // the stranger's 8
    CHECK_EQUAL(static_cast<std::uint64_t>(bound), p.b->counters().foreign);
    CHECK_EQUAL(0u, rx.counters().datagrams);  // the link's to count, not the protocol's
    CHECK(tick(2 * kMs));                      // the 8 oversize
    CHECK_EQUAL(static_cast<std::uint32_t>(bound),
                rx.counters().rejectedFor(DecodeStatus::kTooLong));
    CHECK_FALSE(tick(3 * kMs));
    CHECK_EQUAL(1, accepted);
}
