// The real-time thread's hand-off to the log thread: order kept, nothing lost
// or duplicated while the consumer keeps up, a full ring refuses (and the
// producer counts) instead of blocking or overwriting.
#include <cstdint>
#include <thread>

#include "base/spsc_ring.hpp"

#include <CppUTest/TestHarness.h>

using rigidlift::base::SpscRing;

TEST_GROUP(SpscRing){};

TEST(SpscRing, FullRingRefusesAndKeepsTheOldest) {
    SpscRing<int, 4> ring;
    for (int k = 0; k < 4; ++k) CHECK(ring.push(k));
    CHECK_FALSE(ring.push(99));
    LONGS_EQUAL(4, ring.size());
    int v = -1;
    for (int k = 0; k < 4; ++k) {
        CHECK(ring.pop(v));
        LONGS_EQUAL(k, v);
    }
    CHECK_FALSE(ring.pop(v));
}

TEST(SpscRing, TwoThreadsPassItemsInOrderThroughManyWraps) {
    // Wrap-around many times over (2e5 / 64), with the producer refused
    // whenever the consumer lags: every value arrives once, in order.
    static SpscRing<std::uint64_t, 64> ring;
    constexpr std::uint64_t kItems = 200'000;
    std::uint64_t refused = 0;
    std::thread producer([&] {
        for (std::uint64_t k = 0; k < kItems;) {
            if (ring.push(k)) {
                ++k;
            } else {
                ++refused;
            }
        }
    });
    std::uint64_t expected = 0, bad = 0, v = 0;
    while (expected < kItems) {
        if (ring.pop(v)) {
            if (v != expected) ++bad;
            ++expected;
        }
    }
    producer.join();
    LONGS_EQUAL(0, bad);
    LONGS_EQUAL(0, ring.size());
}
