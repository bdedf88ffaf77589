// The newest value one thread (the 1 kHz thread) publishes for another (the
// console) to read whole, whenever it likes: a triple buffer. The writer never
// waits and never fails; the reader gets the latest complete value, never a
// half-written one, and takes no lock either.
//
// Three slots: the writer fills its own, then swaps it with the shared one
// (marking it fresh); the reader, when the shared one is fresh, swaps it with
// its own. Each slot is touched by one side at a time, so the copies
// themselves need no atomics.
#pragma once

#include <array>
#include <atomic>
#include <type_traits>

namespace rigidlift::base {

template <class T>
class LatestValue {
    static_assert(std::is_copy_assignable_v<T> && std::is_trivially_destructible_v<T>,
                  "published values are plain values");
    static_assert(std::atomic<unsigned>::is_always_lock_free);

  public:
    explicit LatestValue(const T& initial = T{}) noexcept : slots_{initial, initial, initial} {}

    // Writer.
    void publish(const T& value) noexcept {
        slots_[write_] = value;
        const unsigned previous = shared_.exchange(write_ | kFresh, std::memory_order_acq_rel);
        write_ = previous & kIndex;
    }

    // Reader: the newest published value (the initial one before any).
    const T& latest() noexcept {
        if (shared_.load(std::memory_order_relaxed) & kFresh) {
            const unsigned previous = shared_.exchange(read_, std::memory_order_acq_rel);
            read_ = previous & kIndex;
        }
        return slots_[read_];
    }

  private:
    static constexpr unsigned kIndex = 3;
    static constexpr unsigned kFresh = 4;
    std::array<T, 3> slots_;
    unsigned write_ = 0;               // writer's slot
    std::atomic<unsigned> shared_{1};  // the slot in between, and whether it is fresh
    unsigned read_ = 2;                // reader's slot
};

}  // namespace rigidlift::base
