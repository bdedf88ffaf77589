// The tick-boundary double buffer: a reader that swaps at its boundaries never
// sees half of a parameter set, and a value is in force from the boundary
// after it was proposed, never before.
#include <array>
#include <atomic>
#include <cstdint>
#include <thread>

#include "base/double_buffer.hpp"

#include <CppUTest/TestHarness.h>

using rigidlift::base::DoubleBuffer;

namespace {
struct Set {
    std::array<std::uint64_t, 16> v{};  // every element equal in a whole set
};
Set uniform(std::uint64_t k) {
    Set s;
    s.v.fill(k);
    return s;
}
}  // namespace

TEST_GROUP(DoubleBuffer){};

TEST(DoubleBuffer, InForceFromTheNextBoundaryAndRefusedWhilePending) {
    DoubleBuffer<int> b(1);
    LONGS_EQUAL(1, b.current());
    CHECK(b.propose(2));
    LONGS_EQUAL(1, b.current());  // not before the boundary
    CHECK_FALSE(b.propose(3));    // the slot being filled would be overwritten
    CHECK(b.swapAtBoundary());
    LONGS_EQUAL(2, b.current());
    CHECK_FALSE(b.swapAtBoundary());  // nothing new
    LONGS_EQUAL(2, b.current());
    CHECK(b.propose(3));
    CHECK(b.swapAtBoundary());
    LONGS_EQUAL(3, b.current());
}

TEST(DoubleBuffer, AReaderOnAnotherThreadNeverSeesATornSet) {
    static DoubleBuffer<Set> b(uniform(0));
    constexpr std::uint64_t kSets = 20'000;
    std::atomic<bool> done{false};
    std::thread writer([&] {
        for (std::uint64_t k = 1; k <= kSets;) {
            if (b.propose(uniform(k))) ++k;
        }
        done.store(true);
    });
    std::uint64_t torn = 0, backwards = 0, last = 0, swaps = 0;
    for (;;) {
        const bool finished = done.load();
        if (b.swapAtBoundary()) ++swaps;
        const Set& s = b.current();
        // A "tick" reads the whole set.
        for (std::uint64_t x : s.v) torn += x != s.v[0] ? 1 : 0;
        backwards += s.v[0] < last ? 1 : 0;
        last = s.v[0];
        if (finished && !b.pending()) break;
    }
    writer.join();
    LONGS_EQUAL(0, torn);
    LONGS_EQUAL(0, backwards);
    CHECK(last == kSets);  // the last proposal always lands
    CHECK(swaps == kSets);
}

TEST(DoubleBuffer, ASetTheReaderRefusesIsDroppedAndCounted) {
    DoubleBuffer<int> b(1);
    CHECK(b.propose(2));
    CHECK_FALSE(b.swapAtBoundaryIf([](int v) { return v != 2; }));
    LONGS_EQUAL(1, b.current());  // the old set stays in force
    CHECK_FALSE(b.pending());     // the writer may propose again
    LONGS_EQUAL(1, b.rejected());
    CHECK(b.propose(3));
    CHECK(b.swapAtBoundaryIf([](int v) { return v != 2; }));
    LONGS_EQUAL(3, b.current());
    LONGS_EQUAL(1, b.rejected());
}

TEST(DoubleBuffer, AWithdrawnValueIsNeverTakenAndAClaimedOneCannotBeWithdrawn) {
    DoubleBuffer<int> b(1);
    CHECK_FALSE(b.withdraw());  // nothing pending
    CHECK(b.propose(2));
    CHECK(b.withdraw());
    CHECK_FALSE(b.pending());
    CHECK_FALSE(b.swapAtBoundary());  // gone before the boundary
    LONGS_EQUAL(1, b.current());
    LONGS_EQUAL(0, b.rejected());
    CHECK(b.propose(3));  // the writer may propose again at once
    CHECK(b.swapAtBoundary());
    CHECK_FALSE(b.withdraw());  // taken: too late
    LONGS_EQUAL(3, b.current());
}

TEST(DoubleBuffer, WithdrawRacingTheReaderDecidesExactlyOnce) {
    // Each round the writer proposes k and withdraws it while the reader
    // swaps: either the withdraw succeeded and k never became current, or it
    // failed and k became current. Never both, never neither.
    static DoubleBuffer<Set> b(uniform(0));
    constexpr std::uint64_t kRounds = 20'000;
    std::atomic<bool> done{false};
    std::atomic<std::uint64_t> withdrawn_value{0};
    std::uint64_t taken = 0, withdrawn = 0, wrong = 0, not_current = 0;
    std::thread reader([&] {
        while (!done.load()) {
            b.swapAtBoundary();
            const Set& s = b.current();
            for (std::uint64_t x : s.v) wrong += x != s.v[0] ? 1 : 0;
            if (s.v[0] != 0 && s.v[0] == withdrawn_value.load()) ++wrong;
        }
    });
    for (std::uint64_t k = 1; k <= kRounds; ++k) {
        while (!b.propose(uniform(k))) {
        }
        if (b.withdraw()) {
            withdrawn_value.store(k);
            ++withdrawn;
        } else {
            while (b.pending()) {
            }
            ++taken;
            if (b.current().v[0] != k) ++not_current;  // claimed, so it was taken
        }
    }
    done.store(true);
    reader.join();
    LONGS_EQUAL(0, wrong);
    LONGS_EQUAL(0, not_current);
    CHECK(taken + withdrawn == kRounds);
}
