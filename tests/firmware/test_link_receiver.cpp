// Receive bookkeeping and the receiving half of authentication: accept/drop
// decisions and their counters, sequence arithmetic across the 2^32 wrap,
// freshness by echo, sessions across a reboot, replays, staleness by the
// receiver's clock with an offset and drifting sender clock, and latency
// statistics under a known latency pattern (PROTOCOL.md, "Replay protection").
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <thread>
#include <vector>

#include "firmware/crc32c.hpp"
#include "firmware/link_protocol.hpp"
#include "firmware/link_receiver.hpp"
#include "hal/linux/udp_link.hpp"

#include "link_test_auth.hpp"
#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware::link;
using rigidlift::hal::Nanoseconds;
using rigidlift::test::testMacKey;

namespace {

constexpr std::uint64_t kHash = 0xA5A5A5A55A5A5A5Aull;
constexpr std::uint16_t kLeader = 1;    // the peer
constexpr std::uint16_t kFollower = 2;  // the receiver under test
constexpr std::uint64_t kOwnSession = 0x0000F0110BEE0002ull;
constexpr std::uint64_t kPeerSession = 0x00001EADE5000001ull;
constexpr Nanoseconds kMs = 1'000'000;
constexpr Nanoseconds kSec = hal::kNanosecondsPerSecond;
// Sender timestamps derived from the sequence number unless given: they
// increase with it, as a real sender's monotonic clock does.
constexpr Nanoseconds kFromSequence = -1;

using Bytes = std::vector<std::uint8_t>;

// What a datagram from the peer carries besides its message.
struct From {
    Nanoseconds sender_time = kFromSequence;
    Nanoseconds echo = 0;  // our clock; fresh while now - echo <= 500 ms
    std::uint64_t session = kPeerSession;
    std::uint64_t echo_session = kOwnSession;
    std::uint16_t sender = kLeader;
    std::uint64_t hash = kHash;
};

template <class M>
Bytes datagram(const M& m, std::uint32_t sequence, const From& f) {
    const Nanoseconds t =
        f.sender_time == kFromSequence ? 1'000 + static_cast<Nanoseconds>(sequence) : f.sender_time;
    SendHeader h{f.sender, sequence, f.hash, t};
    h.key = &testMacKey(f.sender, kFollower);
    h.auth = {f.session, f.echo_session, f.echo};
    Bytes out(kMaxDatagramSize);
    out.resize(encode(m, h, out));
    CHECK(!out.empty());
    return out;
}

Bytes command(std::uint32_t sequence, const From& f = {}) {
    FollowerCommand m;
    m.target_id = kFollower;
    m.u = {10.0, 0.0, 0.0, 0.0};
    return datagram(m, sequence, f);
}

Bytes health(std::uint32_t sequence, const From& f = {}) {
    return datagram(FollowerHealth{}, sequence, f);
}

// A valid MAC and CRC again after a deliberate edit (as a key holder would
// sign it), so the check under test is reached.
void reseal(Bytes& b) {
    const std::size_t mac_at = b.size() - 4 - kMacBytes;
    const MacTag tag =
        computeMac(testMacKey(kLeader, kFollower), std::span<const std::uint8_t>(b).first(mac_at));
    std::copy(tag.begin(), tag.end(), b.begin() + static_cast<std::ptrdiff_t>(mac_at));
    const std::uint32_t crc =
        firmware::crc32c(std::span<const std::uint8_t>(b).first(b.size() - 4));
    for (int k = 0; k < 4; ++k) b[b.size() - 4 + k] = static_cast<std::uint8_t>(crc >> (8 * k));
}

ReceiverConfig config() {
    ReceiverConfig c;
    c.peer_id = kLeader;
    c.own_id = kFollower;
    c.team_hash = kHash;
    c.credentials = rigidlift::test::testCredentials(kOwnSession);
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
        const LinkReceiver::Reception rx = r.receive(command(s, {.echo = s * kMs}), s * kMs);
        CHECK(rx.verdict == Verdict::kAccepted);
        CHECK(rx.decoded.get<FollowerCommand>() != nullptr);
    }
    CHECK_EQUAL(10u, r.counters().datagrams);
    CHECK_EQUAL(10u, r.counters().accepted);
    CHECK_EQUAL(0u, r.counters().lost);
    CHECK_EQUAL(1u, r.counters().sessions);
    CHECK_EQUAL(kPeerSession, r.peerSession());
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
    CHECK_EQUAL(4u, c.dropped());
    // A dropped message does not refresh the link: age counts from seq 6 at t = 2.
    CHECK_EQUAL(98, r.age(100));
}

TEST(LinkReceiver, ANewerSequenceWithAnOlderSenderTimeIsOutOfOrder) {
    // Within a session the sender's clock is monotonic: a datagram whose
    // timestamp went back is not from the sender's present.
    LinkReceiver r(config());
    CHECK(feed(r, command(5, {.sender_time = 900}), 0) == Verdict::kAccepted);
    CHECK(feed(r, command(6, {.sender_time = 899}), 1) == Verdict::kOutOfOrder);
    CHECK(feed(r, command(7, {.sender_time = 900}), 2) == Verdict::kAccepted);  // same tick: fine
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
    CHECK(feed(r, command(0xFFFFFFFEu, {.sender_time = 10}), 0) == Verdict::kAccepted);
    CHECK(feed(r, command(0xFFFFFFFFu, {.sender_time = 11}), 1) == Verdict::kAccepted);
    CHECK(feed(r, command(0, {.sender_time = 12}), 2) == Verdict::kAccepted);
    CHECK(feed(r, command(1, {.sender_time = 13}), 3) == Verdict::kAccepted);
    // before 0 in serial order
    CHECK(feed(r, command(0xFFFFFFFFu, {.sender_time = 14}), 4) == Verdict::kOutOfOrder);
    CHECK(feed(r, command(1, {.sender_time = 15}), 5) == Verdict::kDuplicate);
    CHECK_EQUAL(0u, r.counters().lost);
    // A gap across the wrap: 0xFFFFFFF0 .. 0x0000000F skips 30 numbers.
    LinkReceiver g(config());
    feed(g, command(0xFFFFFFF0u, {.sender_time = 10}), 0);
    CHECK(feed(g, command(0x0000000Fu, {.sender_time = 11}), 1) == Verdict::kAccepted);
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

TEST(LinkReceiver, TheImuStreamHasItsOwnWindowBesideTheHealthReports) {
    // A follower's 1 kHz FollowerInertial and its 100 Hz FollowerHealth: ten
    // inertial sequence numbers per health one, each judged in its own window.
    LinkReceiver r(config());
    CHECK(feed(r, health(7), 0) == Verdict::kAccepted);
    for (std::uint32_t k = 0; k < 10; ++k)
        CHECK(feed(r, datagram(FollowerInertial{}, 500 + k, {}), 1 + k) == Verdict::kAccepted);
    CHECK(feed(r, health(8), 11) == Verdict::kAccepted);  // not "older than 509"
    CHECK(feed(r, datagram(FollowerInertial{}, 509, {}), 12) == Verdict::kDuplicate);
    CHECK(feed(r, datagram(FollowerInertial{}, 508, {}), 13) == Verdict::kOutOfOrder);
    CHECK(feed(r, datagram(FollowerInertial{}, 512, {}), 14) == Verdict::kAccepted);
    CHECK_EQUAL(2u, r.counters().lost);  // 510 and 511
    CHECK_EQUAL(6, r.age(MessageType::kFollowerInertial, 20));
    CHECK_EQUAL(9, r.age(MessageType::kFollowerHealth, 20));
}

TEST(LinkReceiver, ForeignMessagesAreCountedByCause) {
    LinkReceiver r(config());
    CHECK(feed(r, command(1, {.hash = kHash ^ 0x10}), 0) == Verdict::kForeign);
    CHECK(feed(r, command(2, {.sender = 7}), 1) == Verdict::kForeign);  // another sender
    Bytes other_version = command(3);
    other_version[4] = kProtocolVersion + 1;
    CHECK(feed(r, other_version, 2) == Verdict::kForeign);
    Bytes version4 = command(3);
    version4[4] = 4;  // the unauthenticated version before
    CHECK(feed(r, version4, 2) == Verdict::kForeign);
    const LinkCounters& c = r.counters();
    CHECK_EQUAL(4u, c.foreign);
    CHECK_EQUAL(1u, c.foreign_team);
    CHECK_EQUAL(1u, c.foreign_sender);
    CHECK_EQUAL(2u, c.foreign_version);
    CHECK_EQUAL(1u, c.rejectedFor(DecodeStatus::kForeignTeamHash));
    CHECK_EQUAL(2u, c.rejectedFor(DecodeStatus::kUnsupportedVersion));
    CHECK_EQUAL(0u, c.accepted);
    CHECK_EQUAL(kNeverAccepted, r.age(10));  // nothing foreign refreshes the link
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
    Bytes flags = good;
    flags[6] = 0x81;  // a reserved flag bit
    reseal(flags);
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
        {flags, DecodeStatus::kUnsupportedFlags},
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

TEST(LinkReceiver, UnauthenticatedAndForgedDatagramsChangeNothing) {
    LinkReceiver r(config());
    CHECK(feed(r, command(10), 0) == Verdict::kAccepted);
    // Without the tag (flag clear), as an older firmware or a stranger sends.
    Bytes plain = command(1'000'000);
    plain[6] = 0;
    reseal(plain);
    CHECK(feed(r, plain, 1) == Verdict::kUnauthenticated);
    // A forged MAC (the CRC made valid, as anyone can), far ahead in sequence:
    // in version 4 one such datagram locked the genuine sender out for 1 s.
    Bytes forged = command(2'000'000'000u);
    forged[forged.size() - 5] ^= 0x5A;
    const std::uint32_t crc =
        firmware::crc32c(std::span<const std::uint8_t>(forged).first(forged.size() - 4));
    for (int k = 0; k < 4; ++k)
        forged[forged.size() - 4 + k] = static_cast<std::uint8_t>(crc >> (8 * k));
    CHECK(feed(r, forged, 2) == Verdict::kUnauthenticated);
    // Signed with another team's key.
    SendHeader other{kLeader, 11, kHash, 5'000};
    firmware::link::TeamKey wrong = rigidlift::test::testTeamKey();
    wrong[0] ^= 1;
    const MacKey wrong_key = deriveMacKey(wrong, kLeader, kFollower);
    other.key = &wrong_key;
    other.auth = {kPeerSession, kOwnSession, 0};
    Bytes wrongly_keyed(kMaxDatagramSize);
    wrongly_keyed.resize(encode(FollowerCommand{kFollower}, other, wrongly_keyed));
    CHECK(feed(r, wrongly_keyed, 3) == Verdict::kUnauthenticated);
    const LinkCounters& c = r.counters();
    CHECK_EQUAL(1u, c.unauthenticated);
    CHECK_EQUAL(2u, c.bad_mac);
    CHECK_EQUAL(3u, c.unauthenticatedTotal());
    // The genuine sender's very next datagram is accepted, its age counts from it.
    CHECK_EQUAL(4, r.age(4));
    CHECK(feed(r, command(11), 5) == Verdict::kAccepted);
    CHECK_EQUAL(0u, c.lost);
}

TEST(LinkReceiver, OnlyFreshDatagramsAreActedOn) {
    LinkReceiver r(config());
    const Nanoseconds t = 10 * kSec;
    CHECK(feed(r, command(1, {.echo = t - 500 * kMs}), t) == Verdict::kAccepted);  // the bound
    CHECK(feed(r, command(2, {.echo = t - 500 * kMs - 1}), t) == Verdict::kStale);
    CHECK(feed(r, command(3, {.echo = t + 1}), t) == Verdict::kStale);  // a time we never had
    CHECK(feed(r, command(4, {.echo = t, .echo_session = kOwnSession ^ 1}), t) ==
          Verdict::kStale);  // echoes a boot of ours before this one
    CHECK(feed(r, command(5, {.echo = t, .echo_session = 0}), t) == Verdict::kStale);
    CHECK(feed(r, command(6, {.echo = std::numeric_limits<Nanoseconds>::min()}), t) ==
          Verdict::kStale);  // no overflow on a wild echo
    CHECK_EQUAL(5u, r.counters().stale);
    CHECK_EQUAL(1u, r.counters().accepted);
    CHECK(feed(r, command(7, {.echo = t}), t) == Verdict::kAccepted);
    CHECK_EQUAL(5u, r.counters().lost);  // 2..6 were sent and never acted on
}

TEST(LinkReceiver, SignEchoesThePeersNewestAcceptedTimeAndSession) {
    LinkReceiver r(config());
    SendHeader h = r.sign(SendHeader{kFollower, 1, kHash, 77});
    CHECK(h.key != nullptr);
    CHECK_EQUAL(kOwnSession, h.auth.session);
    CHECK_EQUAL(0u, h.auth.echo_session);  // nothing heard yet
    CHECK_EQUAL(0, h.auth.echo_timestamp);
    feed(r, command(1, {.sender_time = 5'000}), 0);
    feed(r, command(2, {.sender_time = 6'000}), 1);
    feed(r, command(2, {.sender_time = 9'000}), 2);  // a duplicate teaches nothing
    h = r.sign(SendHeader{kFollower, 2, kHash, 78});
    CHECK_EQUAL(kPeerSession, h.auth.echo_session);
    CHECK_EQUAL(6'000, h.auth.echo_timestamp);
    // The key is ours towards the peer: the peer's decode verifies it.
    Bytes out(kMaxDatagramSize);
    out.resize(encode(FollowerHealth{}, h, out));
    CHECK(decode(out, kHash, testMacKey(kFollower, kLeader)).ok());
    CHECK(decode(out, kHash, testMacKey(kLeader, kFollower)).status == DecodeStatus::kBadMac);
}

TEST(LinkReceiver, ARebootedSenderIsHeardOneRoundTripAfterItsBoot) {
    LinkReceiver r(config());
    const Nanoseconds t = 100 * kSec;
    // The old boot: session A, up to sequence 50000.
    const From a{.sender_time = 70 * kSec, .echo = t};
    const Bytes last_of_a = command(50'000, a);
    CHECK(feed(r, last_of_a, t) == Verdict::kAccepted);
    // The new boot, session B, from sequence 0 with its clock near 0. It has
    // not heard us yet: stale, but once 200 ms have passed without anything
    // accepted, it teaches what we echo.
    const std::uint64_t b_session = kPeerSession + 1;
    CHECK(
        feed(r,
             command(0,
                     {.sender_time = 2 * kSec, .echo = 0, .session = b_session, .echo_session = 0}),
             t + 100 * kMs) == Verdict::kStale);
    CHECK_EQUAL(kPeerSession, r.sign({}).auth.echo_session);  // 100 ms: not yet relearnt
    CHECK(feed(r,
               command(1, {.sender_time = 2 * kSec + 300 * kMs,
                           .echo = 0,
                           .session = b_session,
                           .echo_session = 0}),
               t + 400 * kMs) == Verdict::kStale);
    const AuthFields echo = r.sign({}).auth;
    CHECK_EQUAL(b_session, echo.echo_session);
    CHECK_EQUAL(2 * kSec + 300 * kMs, echo.echo_timestamp);
    // B's next datagram echoes us: fresh, a session not retired: B is adopted
    // with sequence 2 as its baseline, nothing waits for 50000 to be passed.
    CHECK(feed(r,
               command(2, {.sender_time = 2 * kSec + 301 * kMs,
                           .echo = t + 400 * kMs,
                           .session = b_session}),
               t + 402 * kMs) == Verdict::kAccepted);
    CHECK_EQUAL(2u, r.counters().sessions);
    CHECK_EQUAL(b_session, r.peerSession());
    // Session A replayed, even its unseen datagrams and with a fresh echo
    // (recorded after the reboot began): retired.
    CHECK(feed(r, command(50'001, {.sender_time = 71 * kSec, .echo = t + 400 * kMs}),
               t + 403 * kMs) == Verdict::kReplayed);
    CHECK(feed(r, last_of_a, t + 404 * kMs) == Verdict::kReplayed);
    CHECK_EQUAL(2u, r.counters().replayed);
    CHECK(feed(r,
               command(3, {.sender_time = 2 * kSec + 302 * kMs,
                           .echo = t + 400 * kMs,
                           .session = b_session}),
               t + 405 * kMs) == Verdict::kAccepted);
}

TEST(LinkReceiver, AReplayCannotSpoilTheEchoWhileTheLinkIsUp) {
    LinkReceiver r(config());
    const Nanoseconds t = 10 * kSec;
    CHECK(feed(r, command(1, {.sender_time = 5 * kSec, .echo = t}), t) == Verdict::kAccepted);
    // An authentic datagram of an older boot of the peer (not retired: we
    // never accepted it in this boot of ours), replayed at 1 kHz.
    const Bytes old_boot =
        command(9, {.sender_time = 1, .echo = 0, .session = 0xB007, .echo_session = 0});
    for (int k = 1; k <= 50; ++k) CHECK(feed(r, old_boot, t + k * kMs / 10) == Verdict::kStale);
    CHECK_EQUAL(kPeerSession, r.sign({}).auth.echo_session);  // accepted 5 ms ago: locked
    // After 200 ms without an accepted datagram the echo is learnt again from
    // authentic ones; a replay may then set it, but the genuine sender's next
    // datagram sets it back (newest timestamp of the newest session heard).
    CHECK(feed(r, old_boot, t + 300 * kMs) == Verdict::kStale);
    CHECK_EQUAL(0xB007u, r.sign({}).auth.echo_session);
    CHECK(feed(r, command(2, {.sender_time = 5 * kSec + 301 * kMs, .echo = 0, .echo_session = 0}),
               t + 301 * kMs) == Verdict::kStale);
    CHECK_EQUAL(kPeerSession, r.sign({}).auth.echo_session);
    CHECK_EQUAL(5 * kSec + 301 * kMs, r.sign({}).auth.echo_timestamp);
    CHECK(feed(r, command(3, {.sender_time = 5 * kSec + 302 * kMs, .echo = t + 301 * kMs}),
               t + 302 * kMs) == Verdict::kAccepted);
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
        CHECK(feed(r, command(k, {.sender_time = sender_clock(sent), .echo = sent}), last) ==
              Verdict::kAccepted);
        CHECK_EQUAL(0, r.age(last));
    }
    const Nanoseconds timeout = 20 * kMs;
    CHECK_EQUAL(timeout, r.age(last + timeout));
    CHECK_FALSE(r.stale(last + timeout, timeout));
    CHECK(r.stale(last + timeout + 1, timeout));
    CHECK(r.stale(MessageType::kFollowerCommand, last + timeout + 1, timeout));
    // A message whose sender timestamp claims it is brand new (sender clock
    // stepped an hour ahead) but with a duplicate sequence does not refresh it...
    feed(r, command(999, {.sender_time = sender_clock(last) + 3600 * kSec, .echo = last}),
         last + 5 * kMs);
    CHECK_EQUAL(timeout, r.age(last + timeout));
    // ...and a new one an hour ahead does: receipt is what counts for age.
    feed(r, command(1000, {.sender_time = sender_clock(last) + 3600 * kSec, .echo = last}),
         last + 30 * kMs);
    CHECK_EQUAL(0, r.age(last + 30 * kMs));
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
        CHECK(feed(r, command(k, {.sender_time = sender_time, .echo = true_send}),
                   true_send + latency) == Verdict::kAccepted);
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
    feed(r, command(5000, {.sender_time = 90 * kSec, .echo = 100 * kSec}), 100 * kSec);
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
    // Dropped by the socket before any decoding, and counted per link.
    CHECK_EQUAL(static_cast<std::uint32_t>(bound), rx.counters().strangers);
    CHECK(tick(2 * kMs));  // the 8 oversize
    CHECK_EQUAL(static_cast<std::uint32_t>(bound),
                rx.counters().rejectedFor(DecodeStatus::kTooLong));
    CHECK_FALSE(tick(3 * kMs));
    CHECK_EQUAL(1, accepted);
}
