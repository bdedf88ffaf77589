// UDP links over real sockets on loopback (IPv4 and IPv6): what the board's
// leader and followers use, and the live SIL on one machine.
#include <cstring>
#include <string>
#include <vector>

#include "hal/linux/udp_link.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::hal::linux_board;

namespace {

// Two links bound to free ports and aimed at each other.
struct Pair {
    std::optional<UdpLink> a, b;
};

Pair pair(const std::string& host, bool bracket) {
    std::string error;
    auto addr = [&](int port) {
        return (bracket ? "[" + host + "]" : host) + ":" + std::to_string(port);
    };
    // Bind a first with port 0 to learn a free port, then b, then re-aim a at b.
    std::optional<UdpLink> probe_a = UdpLink::open(addr(0), addr(9), error);
    if (!probe_a) return {};
    const int port_a = probe_a->localPort();
    std::optional<UdpLink> b = UdpLink::open(addr(0), addr(port_a), error);
    const int port_b = b->localPort();
    probe_a.reset();
    Pair p;
    std::optional<UdpLink> a = UdpLink::open(addr(port_a), addr(port_b), error);
    if (a) p.a.emplace(std::move(*a));
    p.b.emplace(std::move(*b));
    return p;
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
    CHECK_EQUAL(0, n);
    CHECK_EQUAL(1u, p.b->counters().foreign);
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
