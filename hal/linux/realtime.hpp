// Real-time plumbing of the board runtime: memory locked and pre-faulted,
// SCHED_FIFO on a chosen CPU, and a periodic wake-up on absolute
// CLOCK_MONOTONIC deadlines whose lateness goes into a fixed histogram.
// Nothing here allocates after construction.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "hal/clock.hpp"

namespace rigidlift::hal::linux_board {

// Wake-up lateness in power-of-two buckets of microseconds: bucket 0 holds
// [0, 1) us, bucket k holds [2^(k-1), 2^k) us, the last one everything above.
class LatenessHistogram {
  public:
    static constexpr int kBuckets = 24;  // up to 2^22 us = 4.2 s

    void add(Nanoseconds lateness) noexcept;
    std::uint64_t count() const noexcept { return count_; }
    Nanoseconds min() const noexcept { return count_ ? min_ : 0; }
    Nanoseconds max() const noexcept { return max_; }
    // Upper edge of the bucket holding the p-quantile (p in [0, 1]), in ns:
    // an upper bound on it, exact to a factor of two.
    Nanoseconds quantileUpperBound(double p) const noexcept;
    const std::array<std::uint64_t, kBuckets>& buckets() const noexcept { return buckets_; }

  private:
    std::array<std::uint64_t, kBuckets> buckets_{};
    std::uint64_t count_ = 0;
    Nanoseconds min_ = 0;
    Nanoseconds max_ = 0;
};

struct RealtimeSettings {
    int priority = 80;  // SCHED_FIFO priority, 1..99
    int cpu = -1;       // CPU to pin the thread to, -1: any
    bool lock_memory =
        true;  // mlockall; off only in sanitizer builds, whose shadow memory is terabytes
};

// For the calling thread: mlockall, pre-fault `stack_bytes` of stack,
// SCHED_FIFO at `settings.priority`, pinned to `settings.cpu`. Returns the
// warnings (empty when everything took): a development machine without the
// privilege gets a clear warning, not a failure.
std::string prepareRealtimeThread(const RealtimeSettings& settings,
                                  std::size_t stack_bytes = 256 * 1024);

// Wakes every `period` on absolute CLOCK_MONOTONIC deadlines (no drift), and
// books each wake-up's lateness; a wake-up later than a whole period counts as
// a deadline miss (the next deadline then moves on without bursts of catch-up).
class PeriodicTimer {
  public:
    explicit PeriodicTimer(Nanoseconds period) noexcept;
    void start() noexcept;  // the first deadline is one period from now
    // Sleeps until the next deadline; returns this wake-up's lateness.
    Nanoseconds wait() noexcept;
    const LatenessHistogram& lateness() const noexcept { return lateness_; }
    std::uint64_t deadlineMisses() const noexcept { return misses_; }

  private:
    Nanoseconds period_;
    Nanoseconds next_ = 0;
    LatenessHistogram lateness_;
    std::uint64_t misses_ = 0;
};

}  // namespace rigidlift::hal::linux_board
