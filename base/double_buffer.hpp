// A value that one thread (the console, later) replaces while another (the
// 1 kHz thread) reads it, swapped only at a point the reader chooses: the
// reader never sees half a parameter set, takes no lock and never waits.
//
// Two slots. The writer fills the slot the reader is not using and marks it
// pending; the reader, at its tick boundary, makes a pending slot current.
// While a value is pending the writer is refused (it tries again later), so
// the slot being filled is never the one being read.
#pragma once

#include <array>
#include <atomic>
#include <type_traits>

namespace rigidlift::base {

template <class T>
class DoubleBuffer {
    static_assert(std::is_copy_assignable_v<T> && std::is_trivially_destructible_v<T>,
                  "parameter sets are plain values");
    static_assert(std::atomic<int>::is_always_lock_free && std::atomic<bool>::is_always_lock_free);

  public:
    explicit DoubleBuffer(const T& initial) noexcept : slots_{initial, initial} {}

    // Writer: false (and nothing changed) while the previous value is pending.
    bool propose(const T& value) noexcept {
        if (pending_.load(std::memory_order_acquire)) return false;
        // Not pending: the reader does not move `current_` until we set it.
        const int spare = 1 - current_.load(std::memory_order_relaxed);
        slots_[spare] = value;
        pending_.store(true, std::memory_order_release);
        return true;
    }

    // Reader, at its tick boundary: true when a new value became current.
    bool swapAtBoundary() noexcept {
        if (!pending_.load(std::memory_order_acquire)) return false;
        current_.store(1 - current_.load(std::memory_order_relaxed), std::memory_order_relaxed);
        pending_.store(false, std::memory_order_release);
        return true;
    }

    // Reader, at its tick boundary: a pending value becomes current only if
    // accept(value) says so; otherwise it is dropped (the writer sees
    // rejected() grow and may propose again).
    template <class Accept>
    bool swapAtBoundaryIf(Accept accept) noexcept {
        if (!pending_.load(std::memory_order_acquire)) return false;
        const int spare = 1 - current_.load(std::memory_order_relaxed);
        const bool take = accept(static_cast<const T&>(slots_[spare]));
        if (take) {
            current_.store(spare, std::memory_order_relaxed);
        } else {
            rejected_.fetch_add(1, std::memory_order_relaxed);
        }
        pending_.store(false, std::memory_order_release);
        return take;
    }
    // Writer: proposals the reader dropped so far (after pending() went false).
    unsigned rejected() const noexcept { return rejected_.load(std::memory_order_acquire); }

    // Reader: the value in force since the last boundary.
    const T& current() const noexcept { return slots_[current_.load(std::memory_order_relaxed)]; }
    bool pending() const noexcept { return pending_.load(std::memory_order_acquire); }

  private:
    std::array<T, 2> slots_;
    std::atomic<int> current_{0};
    std::atomic<bool> pending_{false};
    std::atomic<unsigned> rejected_{0};
};

}  // namespace rigidlift::base
