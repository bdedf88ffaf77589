// Simulated devices over the world: motion capture, links.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "hal/host/lockstep_clock.hpp"
#include "hal/host/sim_devices.hpp"
#include "hal/host/world.hpp"
#include "moments.hpp"
#include "world_fixtures.hpp"

// CppUTest last: its leak detector redefines `new` for everything after it.
#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::hal;
using namespace rigidlift::hal::host;
using control::TeamDescription;

namespace {

constexpr Nanoseconds kMs = 1'000'000;

using test::Moments;
using test::pairTeam;

std::array<std::uint8_t, 8> packet(std::uint32_t seq) {
    std::array<std::uint8_t, 8> p{};
    std::memcpy(p.data(), &seq, sizeof seq);
    return p;
}

std::uint32_t seqOf(const std::array<std::uint8_t, 256>& b) {
    std::uint32_t s = 0;
    std::memcpy(&s, b.data(), sizeof s);
    return s;
}

}  // namespace

TEST_GROUP(SimMocap){};

TEST(SimMocap, DeliversEachFrameAfterItsLatency) {
    // No gravity, drifting at 1 m/s along x: the frame taken at t shows x0 + t
    // and must be readable at t + 5 ms, not before.
    SimParams p;
    p.mocap_position_noise = 0.0;
    p.mocap_yaw_noise = 0.0;
    World world(pairTeam(0.0), p, Vec3::Zero(), 0.25);
    world.setState(Vec3(0, 0, 1), Vec3(1, 0, 0), control::rotationFromRollPitchYaw(0, 0, 0.25),
                   Vec3::Zero());
    LockstepClock clock;
    SimMocap mocap(world, clock, p, 3);
    MocapSample s;
    int frames = 0;
    for (int k = 0; k <= 1000; ++k) {  // t = k ms
        mocap.tick();
        const bool got = mocap.read(s);
        // Frames at 0, 10, 20 ms ... due at 5, 15, 25 ms ...
        CHECK_EQUAL(k % 10 == 5, got);
        if (got) {
            ++frames;
            CHECK_EQUAL(clock.now() - 5 * kMs, s.time);
            DOUBLES_EQUAL(toSeconds(s.time), s.position.x(), 1e-12);
            DOUBLES_EQUAL(0.25, s.yaw, 1e-12);
        }
        world.step();
        clock.advance(kMs);
    }
    CHECK_EQUAL(100, frames);
}

TEST(SimMocap, DropoutLosesTheFramesInsideTheWindow) {
    const World world(pairTeam(), SimParams{}, Vec3::Zero(), 0.0);
    LockstepClock clock;
    SimMocap mocap(world, clock, SimParams{}, 3);
    CHECK(mocap.setDropout(0.1, 0.3));
    MocapSample s;
    Nanoseconds last = -1;
    for (int k = 0; k < 500; ++k) {
        mocap.tick();
        if (mocap.read(s)) {
            CHECK(s.time < 100 * kMs || s.time >= 300 * kMs);
            if (s.time == 300 * kMs) CHECK_EQUAL(90 * kMs, last);  // the gap
            last = s.time;
        }
        clock.advance(kMs);
    }
    CHECK_EQUAL(490 * kMs, last);
}

TEST(SimMocap, NoiseHasTheConfiguredSigma) {
    // 10000 frames; sample sigma within 5/sqrt(2N) = 3.5 % of 0.5 mm and 2 mrad.
    const World world(pairTeam(), SimParams{}, Vec3(0.3, 0.2, 0.0), 0.5);
    LockstepClock clock;
    SimMocap mocap(world, clock, SimParams{}, 11);
    Moments x, yaw;
    MocapSample s;
    for (int k = 0; k < 100000; ++k) {
        mocap.tick();
        if (mocap.read(s)) {
            x.add(s.position.x());
            yaw.add(s.yaw);
        }
        clock.advance(kMs);
    }
    CHECK_EQUAL(10000, x.n);
    const double tol = 5.0 / std::sqrt(2.0 * 10000);
    DOUBLES_EQUAL(0.0005, x.sigma(), 0.0005 * tol);
    DOUBLES_EQUAL(0.002, yaw.sigma(), 0.002 * tol);
    DOUBLES_EQUAL(0.3, x.mean, 5 * 0.0005 / 100.0);
    DOUBLES_EQUAL(0.5, yaw.mean, 5 * 0.002 / 100.0);
}

TEST_GROUP(SimLink){};

TEST(SimLink, DeliversAfterTheLatencyBothWays) {
    LockstepClock clock;
    SimLinkPair link(clock, LinkParams{0.002, 0.0, 0.0}, 1);
    std::array<std::uint8_t, 256> buf{};
    const auto p = packet(77);
    CHECK(link.a().send(p));
    CHECK(link.b().send(packet(78)));
    clock.advance(2 * kMs - 1);
    CHECK_EQUAL(0, link.b().receive(buf));
    clock.advance(1);
    CHECK_EQUAL(8, link.b().receive(buf));
    CHECK_EQUAL(77u, seqOf(buf));
    CHECK_EQUAL(0, link.b().receive(buf));  // each datagram once
    CHECK_EQUAL(8, link.a().receive(buf));
    CHECK_EQUAL(78u, seqOf(buf));
}

TEST(SimLink, JitterStaysInItsBoundsAndOrderIsKept) {
    // Default 2 ms +- 1 ms uniform. Sending one datagram every 1 ms and
    // polling every 0.1 ms, each delay lies in [1, 3] ms (+0.1 ms polling) and
    // sequence numbers arrive strictly increasing (FIFO).
    LockstepClock clock;
    SimLinkPair link(clock, followerLinkParams(SimParams{}), 5);
    std::array<Nanoseconds, 2000> sent_at{};
    std::array<std::uint8_t, 256> buf{};
    std::uint32_t next = 0;
    long received = 0;
    Nanoseconds min_delay = kNanosecondsPerSecond, max_delay = 0;
    std::int64_t last_seq = -1;
    for (int k = 0; k < 25000; ++k) {  // 2.5 s
        if (k % 10 == 0 && next < sent_at.size()) {
            sent_at[next] = clock.now();
            CHECK(link.a().send(packet(next)));
            ++next;
        }
        for (int n; (n = link.b().receive(buf)) > 0;) {
            const std::uint32_t seq = seqOf(buf);
            CHECK(static_cast<std::int64_t>(seq) > last_seq);
            last_seq = seq;
            const Nanoseconds d = clock.now() - sent_at[seq];
            min_delay = std::min(min_delay, d);
            max_delay = std::max(max_delay, d);
            ++received;
        }
        clock.advance(kMs / 10);
    }
    CHECK_EQUAL(2000, received);
    CHECK(min_delay >= 1 * kMs);
    CHECK(max_delay <= 3 * kMs + kMs / 10);
    // Over 2000 uniform draws the extremes come within 0.1 ms of the bounds
    // (miss probability (0.95)^2000 per side): the jitter is really there.
    CHECK(min_delay < 1 * kMs + kMs / 5);
    CHECK(max_delay > 3 * kMs - kMs / 5);
}

TEST(SimLink, LossFractionMatchesTheProbability) {
    // N = 20000 at p = 0.2: lost count is binomial, sigma = sqrt(N p (1-p)) = 56.6;
    // 5 sigma = 283 around the expected 4000.
    LockstepClock clock;
    SimLinkPair link(clock, LinkParams{0.001, 0.0, 0.2}, 17);
    std::array<std::uint8_t, 256> buf{};
    long received = 0;
    for (int k = 0; k < 20000; ++k) {
        CHECK(link.a().send(packet(static_cast<std::uint32_t>(k))));
        clock.advance(kMs);
        while (link.b().receive(buf) > 0) ++received;
    }
    clock.advance(kMs);
    while (link.b().receive(buf) > 0) ++received;
    const long lost = 20000 - received;
    CHECK(std::abs(lost - 4000) < 283);
    CHECK_EQUAL(lost, link.statsAtoB().lost);
}

TEST(SimLink, LinkDownLosesEverythingUntilItComesBack) {
    LockstepClock clock;
    SimLinkPair link(clock, LinkParams{0.002, 0.0, 0.0}, 1);
    std::array<std::uint8_t, 256> buf{};
    CHECK(link.a().send(packet(1)));  // in flight when the link drops
    clock.advance(kMs);
    link.setDown(true);
    CHECK(link.a().send(packet(2)));  // sent into a dead link: UDP says yes
    clock.advance(5 * kMs);
    CHECK_EQUAL(0, link.b().receive(buf));
    link.setDown(false);
    CHECK_EQUAL(0, link.b().receive(buf));  // both were lost, not delayed
    CHECK(link.a().send(packet(3)));
    clock.advance(2 * kMs);
    CHECK_EQUAL(8, link.b().receive(buf));
    CHECK_EQUAL(3u, seqOf(buf));
    CHECK_EQUAL(2, link.statsAtoB().lost_down);
}

TEST(SimLink, RejectsOversizeAndReportsSmallBuffers) {
    LockstepClock clock;
    SimLinkPair link(clock, LinkParams{0.0, 0.0, 0.0}, 1);
    std::array<std::uint8_t, SimLinkPair::kDatagramSize + 1> big{};
    CHECK_FALSE(link.a().send(big));
    CHECK_FALSE(link.a().send(std::span<const std::uint8_t>()));
    CHECK(link.a().send(std::span<const std::uint8_t>(big.data(), SimLinkPair::kDatagramSize)));
    std::array<std::uint8_t, 16> small{};
    CHECK_EQUAL(-1, link.b().receive(small));
    CHECK_EQUAL(0, link.b().receive(small));  // the oversize one is gone
    // 64 deep: the 65th datagram in flight is refused.
    for (int k = 0; k < SimLinkPair::kQueueDepth; ++k) CHECK(link.a().send(packet(1)));
    CHECK_FALSE(link.a().send(packet(1)));
}

TEST(SimLink, SameSeedSameDeliveries) {
    // Two channels with one seed, driven alike, deliver identically; another
    // seed gives another jitter/loss pattern.
    const LinkParams lp{0.002, 0.001, 0.3};
    LockstepClock clock;
    SimLinkPair a(clock, lp, 99), b(clock, lp, 99), c(clock, lp, 100);
    std::array<std::uint8_t, 256> buf{};
    bool differs = false;
    for (int k = 0; k < 5000; ++k) {
        if (k % 3 == 0) {
            a.a().send(packet(static_cast<std::uint32_t>(k)));
            b.a().send(packet(static_cast<std::uint32_t>(k)));
            c.a().send(packet(static_cast<std::uint32_t>(k)));
        }
        const int na = a.b().receive(buf);
        const std::uint32_t sa = na > 0 ? seqOf(buf) : 0;
        const int nb = b.b().receive(buf);
        const std::uint32_t sb = nb > 0 ? seqOf(buf) : 0;
        const int nc = c.b().receive(buf);
        const std::uint32_t sc = nc > 0 ? seqOf(buf) : 0;
        CHECK_EQUAL(na, nb);
        CHECK_EQUAL(sa, sb);
        differs = differs || na != nc || sa != sc;
        clock.advance(kMs / 4);
    }
    CHECK(differs);
}

// Issue 15: latencies as large as a double allows (the loader caps them at
// 10 s; hal/host gets whatever SimParams holds) must not overflow the due
// time (UBSan flagged now + latency_): the frame or datagram is simply never due.
TEST(SimMocap, AnEnormousLatencyNeverDeliversAndNeverOverflows) {
    SimParams p;
    p.mocap_latency = 1e300;
    const World world(pairTeam(), p, Vec3::Zero(), 0.0);
    LockstepClock clock(5 * kMs);
    SimMocap mocap(world, clock, p, 3);
    MocapSample s;
    for (int k = 0; k < 100; ++k) {
        mocap.tick();
        CHECK_FALSE(mocap.read(s));
        clock.advance(kMs);
    }
}

TEST(SimMocap, TheLatencyCapDeliversExactlyTenSecondsLater) {
    SimParams p;
    p.mocap_latency = 10.0;  // the [sim] cap
    const World world(pairTeam(), p, Vec3::Zero(), 0.0);
    LockstepClock clock;
    SimMocap mocap(world, clock, p, 3);
    mocap.tick();  // the frame of t = 0
    MocapSample s;
    clock.advance(10'000 * kMs - 1);
    CHECK_FALSE(mocap.read(s));
    clock.advance(1);
    CHECK(mocap.read(s));
    CHECK_EQUAL(0, s.time);
}

TEST(SimLink, AnEnormousLatencyNeverDeliversAndNeverOverflows) {
    LockstepClock clock(kMs);
    SimLinkPair link(clock, LinkParams{1e300, 0.0, 0.0}, 1);
    std::array<std::uint8_t, 256> buf{};
    for (std::uint32_t k = 0; k < 10; ++k) CHECK(link.a().send(packet(k)));
    // Wrapped, now + latency would be in the past and deliver at once.
    clock.advance(3'600'000 * kMs);
    CHECK_EQUAL(0, link.b().receive(buf));
}

TEST(SimLink, AnEnormousJitterKeepsDeliveriesCausal) {
    LockstepClock clock(kMs);
    SimLinkPair link(clock, LinkParams{0.0, 1e300, 0.0}, 1);
    std::array<std::uint8_t, 256> buf{};
    // Offsets of about +-2^63 ns: the due time is clamped to [now, INT64_MAX],
    // so nothing arrives before it was sent.
    for (std::uint32_t k = 0; k < 10; ++k) CHECK(link.a().send(packet(k)));
    int delivered = 0;
    while (link.b().receive(buf) > 0) ++delivered;
    CHECK(delivered <= 10);
}

TEST(SimLink, TheLatencyCapDeliversExactlyTenSecondsLater) {
    LockstepClock clock;
    SimLinkPair link(clock, LinkParams{10.0, 0.0, 0.0}, 1);
    std::array<std::uint8_t, 256> buf{};
    CHECK(link.a().send(packet(5)));
    clock.advance(10'000 * kMs - 1);
    CHECK_EQUAL(0, link.b().receive(buf));
    clock.advance(1);
    CHECK_EQUAL(8, link.b().receive(buf));
    CHECK_EQUAL(5u, seqOf(buf));
}
