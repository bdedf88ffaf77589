// A single-producer single-consumer ring of trivially copyable values: the
// ground station's 1 kHz loop and its console thread talk through two of
// them, so the loop never takes a lock or waits for the terminal.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <type_traits>

namespace rigidlift::firmware {

template <class T, std::size_t N>
class SpscRing {
    static_assert(std::is_trivially_copyable_v<T>);
    static_assert(N >= 2 && (N & (N - 1)) == 0, "N must be a power of two");

  public:
    // Producer side; false (and the value dropped) when full.
    bool push(const T& value) noexcept {
        const std::size_t head = head_.load(std::memory_order_relaxed);
        if (head - tail_.load(std::memory_order_acquire) == N) return false;
        slots_[head & (N - 1)] = value;
        head_.store(head + 1, std::memory_order_release);
        return true;
    }
    // Consumer side; false when empty.
    bool pop(T& value) noexcept {
        const std::size_t tail = tail_.load(std::memory_order_relaxed);
        if (head_.load(std::memory_order_acquire) == tail) return false;
        value = slots_[tail & (N - 1)];
        tail_.store(tail + 1, std::memory_order_release);
        return true;
    }

  private:
    std::array<T, N> slots_{};
    alignas(64) std::atomic<std::size_t> head_{0};
    alignas(64) std::atomic<std::size_t> tail_{0};
};

}  // namespace rigidlift::firmware
