// UdpLink's read-ahead, counted in system calls (issue 15: "a receive loop
// takes at most a bounded number of datagrams per tick", and under a flood
// it must not pay a system call per datagram): the interposers of
// receive_call_counter.cpp count every receive call this process makes, over
// real sockets on loopback.
#include <string>
#include <vector>

#include "hal/datagram_link.hpp"
#include "hal/linux/udp_link.hpp"
#include "syscalls/receive_call_counter.hpp"

#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::hal::linux_board;
using rigidlift::test::receiveCalls;
using rigidlift::test::resetReceiveCalls;

namespace {

constexpr int kBatch = UdpLink::kReadAhead;

int batchesFor(int datagrams) {
    return (datagrams + kBatch - 1) / kBatch;
}

UdpLinkPair loopbackPair() {
    std::string error;
    UdpLinkPair p = openUdpLinkPair("127.0.0.1", error);
    CHECK_TEXT(p.a && p.b, error.c_str());
    return p;
}

void sendSmall(UdpLink& from, int count) {
    for (int k = 0; k < count; ++k) {
        const std::uint8_t d[8] = {static_cast<std::uint8_t>(k)};
        CHECK(from.send(d));  // loopback: queued at the receiver before sendto returns
    }
}

}  // namespace

TEST_GROUP(UdpReadBatching){void setup() override{resetReceiveCalls();
}
}
;

TEST(UdpReadBatching, ABurstIsReadWithOneRecvmmsgPerReadAheadAndNoPerDatagramCall) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    UdpLinkPair p = loopbackPair();
    // 3 full batches and a partial one: a tick's flood at the receive bound.
    constexpr int kCount = 3 * kBatch + 5;
    sendSmall(*p.a, kCount);
    std::vector<std::uint8_t> buffer(UdpLink::kSlotBytes);
    resetReceiveCalls();
    for (int k = 0; k < kCount; ++k) {
        CHECK_EQUAL(8, p.b->receive(buffer));
        CHECK_EQUAL(k, buffer[0]);  // in order
    }
    CHECK_EQUAL(batchesFor(kCount), receiveCalls().recvmmsg);
    CHECK_EQUAL(0, receiveCalls().recvmsg);
    CHECK_EQUAL(0, receiveCalls().recvfrom);
    // The queue empty: one more call finds nothing, for one system call.
    CHECK_EQUAL(0, p.b->receive(buffer));
    CHECK_EQUAL(batchesFor(kCount) + 1, receiveCalls().recvmmsg);
}

TEST(UdpReadBatching, AStrangersFloodCostsNoMoreSystemCallsThanThePeersDatagrams) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    // The attacker on the Wi-Fi: each forged datagram still counts one read
    // towards the caller's bound (kDroppedForeign), and shares its system
    // call with kReadAhead - 1 others.
    UdpLinkPair p = loopbackPair();
    std::string error;
    auto stranger =
        UdpLink::open("127.0.0.1:0", "127.0.0.1:" + std::to_string(p.b->localPort()), error);
    CHECK_TEXT(stranger.has_value(), error.c_str());
    constexpr int kCount = 4 * kBatch;
    sendSmall(*stranger, kCount);
    std::vector<std::uint8_t> buffer(UdpLink::kSlotBytes);
    resetReceiveCalls();
    for (int k = 0; k < kCount; ++k)
        CHECK_EQUAL(rigidlift::hal::kDroppedForeign, p.b->receive(buffer));
    CHECK_EQUAL(static_cast<std::uint64_t>(kCount), p.b->counters().foreign);
    CHECK_EQUAL(batchesFor(kCount), receiveCalls().recvmmsg);
    CHECK_EQUAL(0, receiveCalls().recvmsg);
}

TEST(UdpReadBatching, ABufferLongerThanASlotIsReadOneRecvmsgADatagram) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    // udp_link.hpp: a caller's buffer longer than kSlotBytes is served by a
    // plain recvmsg per datagram (a slot could cut such a datagram short).
    UdpLinkPair p = loopbackPair();
    constexpr int kCount = 5;
    sendSmall(*p.a, kCount);
    std::vector<std::uint8_t> buffer(UdpLink::kSlotBytes + 1);
    resetReceiveCalls();
    for (int k = 0; k < kCount; ++k) CHECK_EQUAL(8, p.b->receive(buffer));
    CHECK_EQUAL(kCount, receiveCalls().recvmsg);
    CHECK_EQUAL(0, receiveCalls().recvmmsg);
}

TEST(UdpReadBatching, TheCounterSeesARealCallSoTheTestsAboveCanFail) {
    // Without this, a counter that never counted would pass the zero checks.
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    UdpLinkPair p = loopbackPair();
    std::vector<std::uint8_t> buffer(UdpLink::kSlotBytes);
    resetReceiveCalls();
    CHECK_EQUAL(0, p.b->receive(buffer));  // nothing queued: one recvmmsg, EAGAIN
    CHECK_EQUAL(1, receiveCalls().recvmmsg);
}
