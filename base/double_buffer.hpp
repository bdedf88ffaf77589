// A value that one thread (the console) replaces while another (the 1 kHz
// thread) reads it, swapped only at a point the reader chooses: the reader
// never sees half a parameter set, takes no lock and never waits.
//
// Two slots and a three-state flag. The writer fills the slot the reader is
// not using and marks it pending; the reader, at its tick boundary, claims a
// pending slot (pending -> taking), makes it current or drops it, and clears
// the flag. While a value is pending the writer is refused (it tries again
// later), so the slot being filled is never the one being read. The writer
// may withdraw a pending value the reader has not claimed (a compare and
// swap against the reader's claim): afterwards it knows for certain whether
// the value was taken, dropped or never seen.
#pragma once

#include <array>
#include <atomic>
#include <type_traits>

namespace rigidlift::base {

template <class T>
class DoubleBuffer {
    static_assert(std::is_copy_assignable_v<T> && std::is_trivially_destructible_v<T>,
                  "parameter sets are plain values");
    static_assert(std::atomic<int>::is_always_lock_free &&
                  std::atomic<unsigned>::is_always_lock_free);

  public:
    explicit DoubleBuffer(const T& initial) noexcept : slots_{initial, initial} {}

    // Writer: false (and nothing changed) while the previous value is pending.
    bool propose(const T& value) noexcept {
        if (state_.load(std::memory_order_acquire) != kIdle) return false;
        // Idle: the reader does not move `current_` until we mark it pending.
        const int spare = 1 - current_.load(std::memory_order_relaxed);
        slots_[spare] = value;
        state_.store(kPending, std::memory_order_release);
        return true;
    }

    // Writer: takes back a pending value the reader has not claimed. True: it
    // was never seen. False: nothing was pending, or the reader has claimed it
    // (wait for pending() to go false; rejected() then tells taken from dropped).
    bool withdraw() noexcept {
        int expected = kPending;
        return state_.compare_exchange_strong(expected, kIdle, std::memory_order_acq_rel);
    }

    // Reader, at its tick boundary: true when a new value became current.
    bool swapAtBoundary() noexcept {
        return swapAtBoundaryIf([](const T&) { return true; });
    }

    // Reader, at its tick boundary: a pending value becomes current only if
    // accept(value) says so; otherwise it is dropped (the writer sees
    // rejected() grow and may propose again).
    template <class Accept>
    bool swapAtBoundaryIf(Accept accept) noexcept {
        int expected = kPending;
        if (state_.load(std::memory_order_relaxed) != kPending ||
            !state_.compare_exchange_strong(expected, kTaking, std::memory_order_acq_rel))
            return false;
        const int spare = 1 - current_.load(std::memory_order_relaxed);
        const bool take = accept(static_cast<const T&>(slots_[spare]));
        if (take) {
            current_.store(spare, std::memory_order_relaxed);
        } else {
            rejected_.fetch_add(1, std::memory_order_relaxed);
        }
        state_.store(kIdle, std::memory_order_release);
        return take;
    }
    // Writer: proposals the reader dropped so far (read once pending() is false).
    unsigned rejected() const noexcept { return rejected_.load(std::memory_order_acquire); }

    // Reader: the value in force since the last boundary.
    const T& current() const noexcept { return slots_[current_.load(std::memory_order_relaxed)]; }
    bool pending() const noexcept { return state_.load(std::memory_order_acquire) != kIdle; }

  private:
    static constexpr int kIdle = 0, kPending = 1, kTaking = 2;
    std::array<T, 2> slots_;
    std::atomic<int> current_{0};
    std::atomic<int> state_{kIdle};
    std::atomic<unsigned> rejected_{0};
};

}  // namespace rigidlift::base
