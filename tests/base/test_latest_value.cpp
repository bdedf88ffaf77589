// The triple buffer the 1 kHz thread publishes its status through: the reader
// gets the newest whole value, never a torn one, and never goes back in time.
#include <array>
#include <atomic>
#include <cstdint>
#include <thread>

#include "base/latest_value.hpp"

#include <CppUTest/TestHarness.h>

using rigidlift::base::LatestValue;

namespace {
struct Snapshot {
    std::array<std::uint64_t, 32> v{};  // every element equal in a whole value
};
}  // namespace

TEST_GROUP(LatestValue){};

TEST(LatestValue, TheReaderGetsTheNewestPublishedValue) {
    LatestValue<int> v(7);
    LONGS_EQUAL(7, v.latest());
    v.publish(1);
    v.publish(2);
    LONGS_EQUAL(2, v.latest());  // 1 was overwritten before anyone read it
    LONGS_EQUAL(2, v.latest());  // nothing newer: the same value again
    v.publish(3);
    LONGS_EQUAL(3, v.latest());
}

TEST(LatestValue, AReaderOnAnotherThreadNeverSeesATornOrOlderValue) {
    static LatestValue<Snapshot> v;
    constexpr std::uint64_t kValues = 200'000;
    std::atomic<bool> done{false};
    std::thread writer([&] {
        Snapshot s;
        for (std::uint64_t k = 1; k <= kValues; ++k) {
            s.v.fill(k);
            v.publish(s);
        }
        done.store(true);
    });
    std::uint64_t torn = 0, backwards = 0, last = 0;
    for (;;) {
        const bool finished = done.load();
        const Snapshot& s = v.latest();
        for (std::uint64_t x : s.v) torn += x != s.v[0] ? 1 : 0;
        backwards += s.v[0] < last ? 1 : 0;
        last = s.v[0];
        if (finished) {
            if (v.latest().v[0] == kValues) break;
        }
    }
    writer.join();
    LONGS_EQUAL(0, torn);
    LONGS_EQUAL(0, backwards);
    CHECK(v.latest().v[0] == kValues);
}
