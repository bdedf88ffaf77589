// The one single-producer single-consumer ring of the project: the board
// runtime's real-time thread hands log rows to its log thread, the ground
// station's loop talks to its console thread, the world server hands rows to
// its writer. Wait-free on both sides (two atomic indices, no lock, no
// allocation after construction: the storage is a member array), so the
// producer never waits for the consumer. A push into a full ring fails and the
// producer counts it; nothing blocks.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace rigidlift::base {

template <class T, std::size_t Capacity>
class SpscRing {
    static_assert(std::is_copy_assignable_v<T> && std::is_trivially_destructible_v<T>,
                  "items are plain values, copied into the slots");
    static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0,
                  "capacity must be a power of two (the indices wrap by masking)");
    static_assert(std::atomic<std::size_t>::is_always_lock_free,
                  "the real-time thread may not take a lock");

  public:
    // Producer only.
    bool push(const T& item) noexcept {
        const std::size_t head = head_.load(std::memory_order_relaxed);
        const std::size_t tail = tail_.load(std::memory_order_acquire);
        if (head - tail == Capacity) return false;
        slots_[head & (Capacity - 1)] = item;
        // Release: the consumer that sees the new head also sees the item.
        head_.store(head + 1, std::memory_order_release);
        return true;
    }

    // Consumer only.
    bool pop(T& item) noexcept {
        const std::size_t tail = tail_.load(std::memory_order_relaxed);
        const std::size_t head = head_.load(std::memory_order_acquire);
        if (head == tail) return false;
        item = slots_[tail & (Capacity - 1)];
        tail_.store(tail + 1, std::memory_order_release);
        return true;
    }

    std::size_t size() const noexcept {
        return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
    }
    static constexpr std::size_t capacity() noexcept { return Capacity; }

  private:
    // Each index on its own cache line: the two threads do not share a line.
    alignas(64) std::atomic<std::size_t> head_{0};
    alignas(64) std::atomic<std::size_t> tail_{0};
    std::array<T, Capacity> slots_{};
};

}  // namespace rigidlift::base
