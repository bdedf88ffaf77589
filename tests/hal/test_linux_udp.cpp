// UDP links over real sockets on loopback (IPv4 and IPv6): what the board's
// leader and followers use, and the live SIL on one machine.
#include <algorithm>
#include <chrono>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "hal/linux/udp_link.hpp"

#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::hal::linux_board;

namespace {

using Pair = UdpLinkPair;

Pair pair(const std::string& host, bool bracket) {
    std::string error;
    return openUdpLinkPair(bracket ? "[" + host + "]" : host, error);
}

void exchange(Pair& p) {
    const std::uint8_t hello[] = {1, 2, 3, 4, 5};
    std::uint8_t buffer[64];
    CHECK_EQUAL(0, p.b->receive(buffer));  // non-blocking: nothing waiting yet
    CHECK(p.a->send(hello));
    int n = 0;
    for (int k = 0; k < 1000 && n == 0; ++k)
        n = p.b->receive(buffer);  // loopback delivers within microseconds
    CHECK_EQUAL(5, n);
    CHECK_EQUAL(0, std::memcmp(hello, buffer, 5));
    // A datagram larger than the receiver's buffer is dropped and reported as -1.
    std::vector<std::uint8_t> big(200, 7);
    CHECK(p.b->send(big));
    int r = 0;
    for (int k = 0; k < 1000 && r == 0; ++k)
        r = p.a->receive(std::span<std::uint8_t>(buffer, sizeof buffer));
    CHECK_EQUAL(-1, r);
    CHECK_EQUAL(1u, p.a->counters().oversize);
}

}  // namespace

TEST_GROUP(UdpLink){};

TEST(UdpLink, Ipv4LoopbackExchangeAndOversize) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    Pair p = pair("127.0.0.1", false);
    CHECK(p.a && p.b);
    exchange(p);
}

TEST(UdpLink, Ipv6LoopbackExchange) {
    Pair p = pair("::1", true);
    if (!p.a || !p.b) {
        // This machine's kernel may have IPv6 disabled; the test cannot run then.
        UT_PRINT("IPv6 loopback unavailable here: skipped");
        return;
    }
    exchange(p);
}

TEST(UdpLink, DatagramsFromAStrangerAreDroppedAndCounted) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    Pair p = pair("127.0.0.1", false);
    std::string error;
    auto stranger =
        UdpLink::open("127.0.0.1:0", "127.0.0.1:" + std::to_string(p.b->localPort()), error);
    CHECK(stranger.has_value());
    const std::uint8_t junk[] = {9, 9, 9};
    CHECK(stranger->send(junk));
    std::uint8_t buffer[64];
    int n = 0;
    for (int k = 0; k < 1000 && p.b->counters().foreign == 0; ++k) n = p.b->receive(buffer);
    CHECK_EQUAL(rigidlift::hal::kDroppedForeign, n);  // one read, so a flood of them stays bounded
    CHECK_EQUAL(1u, p.b->counters().foreign);
    CHECK_EQUAL(0, p.b->receive(buffer));
}

TEST(UdpLink, KernelDropsOfAnOverrunReceiveBufferAreCounted) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    // Nothing read while far more is sent than the receive buffer holds (a
    // UdpLink asks for 512 KiB, which the kernel caps at net.core.rmem_max
    // and doubles: at most 1 MiB; each queued datagram costs its payload plus
    // about 1 KiB of bookkeeping, so 4000 need about 5 MiB): the kernel drops the rest, and
    // SO_RXQ_OVFL reports how many with the datagrams read after the drops.
    Pair p = pair("127.0.0.1", false);
    CHECK(p.a && p.b);
    const std::vector<std::uint8_t> datagram(256, 7);
    for (int k = 0; k < 4000; ++k) p.a->send(datagram);
    std::vector<std::uint8_t> buffer(512);
    const auto readAll = [&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));  // loopback has delivered
        std::uint64_t n = 0;
        while (p.b->receive(buffer) == 256) ++n;
        return n;
    };
    std::uint64_t read = readAll();
    CHECK(read > 0);
    CHECK(read < 4000);
    // The drops ride on the next datagram read: one more, into the now empty buffer.
    CHECK(p.a->send(datagram));
    CHECK_EQUAL(1u, readAll());
    ++read;
    // Loopback loses nothing else: every datagram sent was read or dropped by the kernel.
    CHECK_EQUAL(p.a->counters().sent, read + p.b->counters().kernel_drops);
    CHECK_EQUAL(read, p.b->counters().received);
    CHECK_EQUAL(p.b->counters().kernel_drops, p.b->kernelDrops());
    CHECK(p.b->kernelDrops() > 0);
    CHECK_EQUAL(0u, p.a->kernelDrops());
}

TEST(UdpLink, ReadAheadHandsOutEveryDatagramInOrderWithStrangersAndOversizeInPlace) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    // 3 x kReadAhead + 5 datagrams queued before the first read, so that
    // several recvmmsg batches and a partial one are handed out: the peer's
    // carry their index, every 7th comes from a stranger, one is 513 bytes
    // (one more than a slot: dropped as oversize, not cut short) and one is
    // exactly a slot (512: delivered whole). Loopback delivers each sendto
    // before it returns, so the socket's queue is in send order.
    Pair p = pair("127.0.0.1", false);
    CHECK(p.a && p.b);
    std::string error;
    auto stranger =
        UdpLink::open("127.0.0.1:0", "127.0.0.1:" + std::to_string(p.b->localPort()), error);
    CHECK(stranger.has_value());
    constexpr int kCount = 3 * UdpLink::kReadAhead + 5;
    constexpr int kOversizeAt = 20, kFullSlotAt = 33;
    enum class Expect { kPeer, kForeign, kOversize };
    std::vector<Expect> expected;
    for (int k = 0; k < kCount; ++k) {
        if (k % 7 == 3) {
            const std::uint8_t junk[] = {0xEE};
            CHECK(stranger->send(junk));
            expected.push_back(Expect::kForeign);
            continue;
        }
        const std::size_t size = k == kOversizeAt   ? UdpLink::kSlotBytes + 1
                                 : k == kFullSlotAt ? UdpLink::kSlotBytes
                                                    : 8;
        std::vector<std::uint8_t> d(size, static_cast<std::uint8_t>(k));
        CHECK(p.a->send(d));
        expected.push_back(k == kOversizeAt ? Expect::kOversize : Expect::kPeer);
    }
    std::vector<std::uint8_t> buffer(UdpLink::kSlotBytes);
    for (int k = 0; k < kCount; ++k) {
        const int n = p.b->receive(buffer);
        if (expected[k] == Expect::kForeign) {
            CHECK_EQUAL(rigidlift::hal::kDroppedForeign, n);
        } else if (expected[k] == Expect::kOversize) {
            CHECK_EQUAL(rigidlift::hal::kDroppedOversize, n);
        } else {
            CHECK_EQUAL(k == kFullSlotAt ? static_cast<int>(UdpLink::kSlotBytes) : 8, n);
            CHECK_EQUAL(k, buffer[0]);
            CHECK_EQUAL(k, buffer[n - 1]);
        }
    }
    CHECK_EQUAL(0, p.b->receive(buffer));  // all handed out, nothing left
    const int strangers = (kCount + 3) / 7;
    CHECK_EQUAL(static_cast<std::uint64_t>(strangers), p.b->counters().foreign);
    CHECK_EQUAL(1u, p.b->counters().oversize);
    CHECK_EQUAL(static_cast<std::uint64_t>(kCount - strangers - 1), p.b->counters().received);
}

TEST(UdpLink, ALongBufferAfterAShortOneStillGetsTheReadAheadDatagramsFirst) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    // Three datagrams waiting; a short buffer reads them ahead and takes the
    // first, then a reader with a long buffer must get the second and third
    // in order, and only then the fourth, sent after the read-ahead.
    Pair p = pair("127.0.0.1", false);
    CHECK(p.a && p.b);
    for (std::uint8_t k = 1; k <= 4; ++k) {
        const std::uint8_t d[] = {k, k};
        CHECK(p.a->send(d));
        if (k == 3) {
            std::uint8_t first[UdpLink::kSlotBytes];
            CHECK_EQUAL(2, p.b->receive(first));
            CHECK_EQUAL(1, first[0]);
        }
    }
    std::vector<std::uint8_t> big(2000);
    for (std::uint8_t k = 2; k <= 4; ++k) {
        CHECK_EQUAL(2, p.b->receive(big));
        CHECK_EQUAL(k, big[0]);
    }
    CHECK_EQUAL(0, p.b->receive(big));
}

TEST(UdpLink, ABufferLongerThanASlotIsServedWholeWithoutTheReadAhead) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    // A reader with room for 2000 bytes (longer than a slot) gets a 1500-byte
    // datagram whole: the read-ahead's 512-byte slots would have cut it.
    Pair p = pair("127.0.0.1", false);
    CHECK(p.a && p.b);
    std::vector<std::uint8_t> d(1500);
    for (std::size_t k = 0; k < d.size(); ++k) d[k] = static_cast<std::uint8_t>(k * 7);
    CHECK(p.a->send(d));
    std::vector<std::uint8_t> buffer(2000);
    CHECK_EQUAL(1500, p.b->receive(buffer));
    CHECK(std::equal(d.begin(), d.end(), buffer.begin()));
    CHECK_EQUAL(0, p.b->receive(buffer));
}

TEST(UdpLink, BadAddressesAreRejectedWithAReason) {
    std::string error;
    CHECK_FALSE(UdpLink::open("127.0.0.1", "127.0.0.1:5000", error).has_value());
    STRCMP_CONTAINS("expected HOST:PORT", error.c_str());
    CHECK_FALSE(UdpLink::open("127.0.0.1:70000", "127.0.0.1:5000", error).has_value());
    STRCMP_CONTAINS("port must be 0..65535", error.c_str());
    CHECK_FALSE(UdpLink::open("leader.local:5000", "127.0.0.1:5000", error).has_value());
    STRCMP_CONTAINS("is not an IPv4 or IPv6 address literal", error.c_str());
    CHECK_FALSE(UdpLink::open("127.0.0.1:0", "[::1]:5000", error).has_value());
    STRCMP_CONTAINS("different families", error.c_str());
    CHECK_FALSE(UdpLink::open("[::1:5000", "[::1]:5000", error).has_value());
    STRCMP_CONTAINS("expected [IPv6]:PORT", error.c_str());
}
