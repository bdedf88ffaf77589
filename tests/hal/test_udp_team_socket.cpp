// The leader's one socket for all its follower links (hal/linux
// UdpTeamSocket) over real loopback sockets: each follower's datagrams reach
// its own view, strangers' are dropped and counted, one poll reads a bounded
// batch and a flooding peer cannot take the others' places in it, the views'
// sends go out in one system call at flush, refusals are counted per link,
// and the kernel's drops are reported once.
#include <chrono>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "hal/linux/udp_link.hpp"
#include "hal/linux/udp_team_socket.hpp"

#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::hal;
using namespace rigidlift::hal::linux_board;

namespace {

std::string loopback(int port) {
    return "127.0.0.1:" + std::to_string(port);
}

// A leader's team socket and `n` followers, each a UdpLink aimed at it, as
// on the rig (firmware/config/network_config.hpp). Extra peers (`extra`,
// addresses nobody binds) may follow the followers in the table.
struct Team {
    std::unique_ptr<UdpTeamSocket> socket;
    std::vector<std::optional<UdpLink>> followers;
};

Team openTeam(int n, const std::vector<std::string>& extra = {}) {
    std::string error;
    for (int attempt = 0; attempt < 8; ++attempt) {
        Team t;
        std::vector<std::string> peers;
        {
            std::vector<std::optional<UdpLink>> probes;
            for (int k = 0; k < n; ++k) {
                probes.push_back(UdpLink::open(loopback(0), loopback(9), error));
                if (!probes.back()) return {};
                peers.push_back(loopback(probes.back()->localPort()));
            }
        }
        std::vector<std::string> table = peers;
        table.insert(table.begin() + n, extra.begin(), extra.end());
        t.socket = UdpTeamSocket::open(loopback(0), table, error);
        if (!t.socket) return {};
        const std::string leader = loopback(t.socket->localPort());
        bool ok = true;
        for (int k = 0; k < n && ok; ++k) {
            t.followers.push_back(UdpLink::open(peers[k], leader, error));
            ok = t.followers.back().has_value();
        }
        if (ok) return t;  // else another process took a port meanwhile: again
    }
    return {};
}

std::vector<std::uint8_t> payload(int from, int number, std::size_t size = 16) {
    std::vector<std::uint8_t> d(size, static_cast<std::uint8_t>(number));
    d[0] = static_cast<std::uint8_t>(from);
    return d;
}

// Loopback has queued what was sent once the sender's call returned, in
// practice; a short wait makes that certain before a poll that must see it.
void settle() {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

// Everything the view holds now: each datagram as read.
std::vector<std::vector<std::uint8_t>> drainView(DatagramLink& view) {
    std::vector<std::vector<std::uint8_t>> out;
    std::uint8_t buffer[UdpTeamSocket::kSlotBytes];
    for (int n = view.receive(buffer); n != 0; n = view.receive(buffer)) {
        if (n > 0) out.emplace_back(buffer, buffer + n);
    }
    return out;
}

// A follower's reads until nothing came for a while.
std::vector<std::vector<std::uint8_t>> drainLink(UdpLink& link) {
    std::vector<std::vector<std::uint8_t>> out;
    std::uint8_t buffer[UdpTeamSocket::kSlotBytes];
    settle();
    for (int n = link.receive(buffer); n != 0; n = link.receive(buffer)) {
        if (n > 0) out.emplace_back(buffer, buffer + n);
    }
    return out;
}

}  // namespace

TEST_GROUP(UdpTeamSocket){};

TEST(UdpTeamSocket, EachFollowersDatagramsReachItsOwnViewInOrder) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (the team socket sets it)")) return;
    Team t = openTeam(3);
    CHECK(t.socket != nullptr);
    LONGS_EQUAL(3, t.socket->peerCount());
    std::uint8_t buffer[64];
    for (int k = 0; k < 3; ++k) CHECK_EQUAL(0, t.socket->link(k).receive(buffer));
    // Interleaved on the wire: 0, 1, 2, 0, 1, 2 (follower k's n-th carries k, n).
    for (int n = 0; n < 2; ++n) {
        for (int k = 0; k < 3; ++k) CHECK(t.followers[k]->send(payload(k, n)));
    }
    settle();
    CHECK_FALSE(t.socket->poll());  // 6 read, below the bound of 8 per peer
    for (int k = 0; k < 3; ++k) {
        const auto got = drainView(t.socket->link(k));
        LONGS_EQUAL(2, static_cast<long>(got.size()));
        for (int n = 0; n < 2; ++n) CHECK(got[n] == payload(k, n));
        CHECK_EQUAL(2u, t.socket->peerCounters(k).received);
    }
    CHECK_EQUAL(6u, t.socket->counters().datagrams);
    CHECK_EQUAL(0u, t.socket->counters().foreign);
    // Nothing more: a poll of an empty socket reads nothing and does not block.
    CHECK_FALSE(t.socket->poll());
    for (int k = 0; k < 3; ++k) CHECK_EQUAL(0, t.socket->link(k).receive(buffer));
}

TEST(UdpTeamSocket, DatagramsFromAStrangerAreDroppedAndCounted) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (the team socket sets it)")) return;
    Team t = openTeam(2);
    CHECK(t.socket != nullptr);
    std::string error;
    auto stranger = UdpLink::open(loopback(0), loopback(t.socket->localPort()), error);
    CHECK(stranger.has_value());
    for (int n = 0; n < 3; ++n) CHECK(stranger->send(payload(9, n)));
    CHECK(t.followers[1]->send(payload(1, 0)));
    settle();
    t.socket->poll();
    CHECK_EQUAL(3u, t.socket->counters().foreign);
    CHECK_EQUAL(4u, t.socket->counters().datagrams);
    CHECK(drainView(t.socket->link(0)).empty());
    const auto got = drainView(t.socket->link(1));
    LONGS_EQUAL(1, static_cast<long>(got.size()));
    CHECK(got[0] == payload(1, 0));
}

TEST(UdpTeamSocket, AFloodingPeerGetsItsBoundAndTheOthersAreStillDelivered) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (the team socket sets it)")) return;
    Team t = openTeam(2);
    CHECK(t.socket != nullptr);
    // Follower 0 floods: more than its queue holds (kMaxDatagramsPerTick) in
    // each round, so more than a whole poll's batch in all; follower 1 sends
    // one datagram behind each round. Small datagrams, few enough that the
    // socket's receive buffer holds them all (no kernel drops, checked).
    const int rounds = 2, flood = kMaxDatagramsPerTick + 12;
    for (int r = 0; r < rounds; ++r) {
        for (int n = 0; n < flood; ++n)
            CHECK(t.followers[0]->send(payload(0, (r * flood + n) & 0xFF, 8)));
        CHECK(t.followers[1]->send(payload(1, r, 8)));
    }
    settle();
    // Each poll (one tick) reads at most kMaxDatagramsPerTick per peer in all
    // (2 x kMaxDatagramsPerTick), and each view holds at most kMaxDatagramsPerTick.
    const int total = rounds * (flood + 1);
    const int batch = 2 * kMaxDatagramsPerTick;
    std::vector<std::vector<std::uint8_t>> got[2];
    int polls = 0;
    std::uint64_t read_before = 0;
    while (polls < 20) {
        const bool at_bound = t.socket->poll();
        ++polls;
        const std::uint64_t read = t.socket->counters().datagrams - read_before;
        read_before = t.socket->counters().datagrams;
        CHECK(read <= static_cast<std::uint64_t>(batch));
        CHECK_EQUAL(read == static_cast<std::uint64_t>(batch), at_bound);
        for (int k = 0; k < 2; ++k) {
            auto v = drainView(t.socket->link(k));
            CHECK(v.size() <= static_cast<std::size_t>(kMaxDatagramsPerTick));
            got[k].insert(got[k].end(), v.begin(), v.end());
        }
        if (read == 0) break;
    }
    CHECK_EQUAL(0u, t.socket->counters().kernel_drops);
    // Every datagram was read within ceil(total / batch) polls (and one that read nothing).
    LONGS_EQUAL((total + batch - 1) / batch + 1, polls);
    CHECK_EQUAL(static_cast<std::uint64_t>(total), t.socket->counters().datagrams);
    // The other follower lost nothing to the flood, and kept its order.
    LONGS_EQUAL(rounds, static_cast<long>(got[1].size()));
    for (int r = 0; r < rounds; ++r) CHECK(got[1][r] == payload(1, r, 8));
    CHECK_EQUAL(0u, t.socket->peerCounters(1).queue_full);
    // The flooder's surplus was dropped and counted, never waited for.
    const std::uint64_t flooded = rounds * flood;
    CHECK(got[0].size() < flooded);
    CHECK_EQUAL(flooded, got[0].size() + t.socket->peerCounters(0).queue_full);
    CHECK_EQUAL(static_cast<std::uint64_t>(polls - 2), t.socket->counters().polls_at_bound);
    CHECK_EQUAL(0u, t.socket->peerCounters(0).unread);
}

TEST(UdpTeamSocket, WhatAReaderLeftIsDroppedAtTheNextPoll) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (the team socket sets it)")) return;
    Team t = openTeam(1);
    CHECK(t.socket != nullptr);
    for (int n = 0; n < 3; ++n) CHECK(t.followers[0]->send(payload(0, n)));
    settle();
    t.socket->poll();
    std::uint8_t buffer[64];
    CHECK_EQUAL(16, t.socket->link(0).receive(buffer));  // one of three read
    CHECK(t.followers[0]->send(payload(0, 7)));
    settle();
    t.socket->poll();
    CHECK_EQUAL(2u, t.socket->peerCounters(0).unread);
    const auto got = drainView(t.socket->link(0));
    LONGS_EQUAL(1, static_cast<long>(got.size()));
    CHECK(got[0] == payload(0, 7));
}

TEST(UdpTeamSocket, SendsAreQueuedAndGoOutInOneCallAtFlush) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (the team socket sets it)")) return;
    Team t = openTeam(3);
    CHECK(t.socket != nullptr);
    for (int k = 0; k < 3; ++k) {
        CHECK(t.socket->link(k).send(payload(k, 0, 40)));
        CHECK(t.socket->link(k).send(payload(k, 1, 60)));
    }
    // Queued, not sent: nothing has reached any follower yet.
    for (int k = 0; k < 3; ++k) CHECK(drainLink(*t.followers[k]).empty());
    t.socket->flush();
    CHECK_EQUAL(1u, t.socket->counters().send_calls);
    for (int k = 0; k < 3; ++k) {
        const auto got = drainLink(*t.followers[k]);
        LONGS_EQUAL(2, static_cast<long>(got.size()));
        CHECK(got[0] == payload(k, 0, 40));
        CHECK(got[1] == payload(k, 1, 60));
        CHECK_EQUAL(2u, t.socket->peerCounters(k).sent);
        CHECK_EQUAL(0u, t.socket->link(k).deferredSendFailures());
        CHECK_EQUAL(0u, t.followers[k]->counters().foreign);  // from the leader's address
    }
    // A flush with nothing queued makes no call.
    t.socket->flush();
    CHECK_EQUAL(1u, t.socket->counters().send_calls);
}

TEST(UdpTeamSocket, SendFailuresAreCountedOnTheirOwnLink) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (the team socket sets it)")) return;
    // Peer 2 (after the two followers) is port 0, which UDP refuses to send
    // to (EINVAL, udp(7)): its datagram fails at flush, the others' go.
    Team t = openTeam(2, {"127.0.0.1:0"});
    CHECK(t.socket != nullptr);
    LONGS_EQUAL(3, t.socket->peerCount());
    // Table order: follower 0, follower 1, the refused peer. Queue the refused
    // one between the followers' in the batch: its failure must not take
    // follower 1's datagram with it.
    CHECK(t.socket->link(0).send(payload(0, 0)));
    CHECK(t.socket->link(2).send(payload(2, 0)));
    CHECK(t.socket->link(1).send(payload(1, 0)));
    t.socket->flush();
    CHECK_EQUAL(1u, t.socket->link(2).deferredSendFailures());
    CHECK_EQUAL(0u, t.socket->peerCounters(2).sent);
    for (int k = 0; k < 2; ++k) {
        const auto got = drainLink(*t.followers[k]);
        LONGS_EQUAL(1, static_cast<long>(got.size()));
        CHECK(got[0] == payload(k, 0));
        CHECK_EQUAL(0u, t.socket->link(k).deferredSendFailures());
    }
    // send() itself refuses (false, the caller counts it) when the link's
    // slots are full or the datagram is longer than a slot; nothing deferred.
    for (int n = 0; n < UdpTeamSocket::kSendDepth; ++n)
        CHECK(t.socket->link(0).send(payload(0, n)));
    CHECK_FALSE(t.socket->link(0).send(payload(0, 99)));
    const std::vector<std::uint8_t> long_one(UdpTeamSocket::kSlotBytes + 1, 3);
    CHECK_FALSE(t.socket->link(1).send(long_one));
    CHECK_EQUAL(1u, t.socket->peerCounters(0).send_refused);
    CHECK_EQUAL(1u, t.socket->peerCounters(1).send_refused);
    t.socket->flush();
    LONGS_EQUAL(UdpTeamSocket::kSendDepth, static_cast<long>(drainLink(*t.followers[0]).size()));
    CHECK_EQUAL(0u, t.socket->link(0).deferredSendFailures());
}

TEST(UdpTeamSocket, OversizeDatagramsAreDroppedAndCounted) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (the team socket sets it)")) return;
    Team t = openTeam(1);
    CHECK(t.socket != nullptr);
    CHECK(t.followers[0]->send(std::vector<std::uint8_t>(UdpTeamSocket::kSlotBytes + 88, 1)));
    CHECK(t.followers[0]->send(payload(0, 1, 100)));
    settle();
    t.socket->poll();
    std::uint8_t small[64];
    CHECK_EQUAL(kDroppedOversize, t.socket->link(0).receive(small));  // longer than a slot
    CHECK_EQUAL(kDroppedOversize, t.socket->link(0).receive(small));  // longer than the buffer
    CHECK_EQUAL(0, t.socket->link(0).receive(small));
    CHECK_EQUAL(2u, t.socket->peerCounters(0).oversize);
    CHECK_EQUAL(0u, t.socket->peerCounters(0).received);
}

TEST(UdpTeamSocket, KernelDropsAreCountedOnceForTheSocket) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (the team socket sets it)")) return;
    // Nothing polled while far more is sent than the receive buffer holds
    // (about 200 KiB, each queued datagram its payload plus about 1 KiB):
    // the kernel drops the rest, and SO_RXQ_OVFL reports how many with the
    // datagrams read after the drops.
    Team t = openTeam(2);
    CHECK(t.socket != nullptr);
    const std::vector<std::uint8_t> datagram(256, 7);
    for (int k = 0; k < 4000; ++k) t.followers[0]->send(datagram);
    const auto readAll = [&] {
        settle();
        std::uint64_t n = 0;
        for (int polls = 0; polls < 10000; ++polls) {
            const std::uint64_t before = t.socket->counters().datagrams;
            t.socket->poll();
            n += drainView(t.socket->link(0)).size();
            if (t.socket->counters().datagrams == before) break;
        }
        return n;
    };
    std::uint64_t delivered = readAll();
    CHECK(delivered > 0);
    // The drops ride on the next datagram read: one more, into the now empty buffer.
    CHECK(t.followers[0]->send(datagram));
    delivered += readAll();
    const std::uint64_t sent = t.followers[0]->counters().sent;
    const std::uint64_t drops = t.socket->counters().kernel_drops;
    CHECK(drops > 0);
    // Loopback loses nothing else: every datagram sent was delivered, or
    // dropped for a full queue, or dropped by the kernel.
    CHECK_EQUAL(sent, delivered + t.socket->peerCounters(0).queue_full + drops);
    // The socket's drops are nobody's in particular: view 0 reports them, so
    // that the leader's sum over its links counts each once.
    CHECK_EQUAL(drops, t.socket->link(0).kernelDrops());
    CHECK_EQUAL(0u, t.socket->link(1).kernelDrops());
}

TEST(UdpTeamSocket, BadTablesAreRejectedWithAReason) {
    std::string error;
    CHECK(UdpTeamSocket::open("127.0.0.1:0", {}, error) == nullptr);
    CHECK(error.find("0 peers") != std::string::npos);
    const std::vector<std::string> nine(9, "127.0.0.1:5000");
    CHECK(UdpTeamSocket::open("127.0.0.1:0", nine, error) == nullptr);
    CHECK(error.find("9 peers") != std::string::npos);
    CHECK(UdpTeamSocket::open("127.0.0.1:0", {"127.0.0.1:5000", "127.0.0.1:5000"}, error) ==
          nullptr);
    CHECK(error.find("listed twice") != std::string::npos);
    CHECK(UdpTeamSocket::open("127.0.0.1:0", {"[::1]:5000"}, error) == nullptr);
    CHECK(error.find("different families") != std::string::npos);
    CHECK(UdpTeamSocket::open("127.0.0.1", {"127.0.0.1:5000"}, error) == nullptr);
    CHECK(error.find("HOST:PORT") != std::string::npos);
    CHECK(UdpTeamSocket::open("127.0.0.1:0", {"leader.local:5000"}, error) == nullptr);
    CHECK(error.find("not an IPv4 or IPv6") != std::string::npos);
}
