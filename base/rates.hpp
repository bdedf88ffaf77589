// The firmware's two rate groups (Section 4 of the paper): the attitude loop
// and the allocation at 1 kHz on the IMU, the position loop at 100 Hz on
// motion capture. Every task table, simulator and runtime counts its ticks
// with these.
#pragma once

#include <cstdint>

#include "base/time.hpp"

namespace rigidlift::base {

inline constexpr double kFastRateHz = 1000.0;
inline constexpr double kSlowRateHz = 100.0;
inline constexpr Nanoseconds kTickPeriod = 1'000'000;  // one 1 kHz tick
inline constexpr int kTicksPerSlowTick = 10;
static_assert(kTickPeriod * kTicksPerSlowTick * 100 == kNanosecondsPerSecond);

// The 100 Hz group runs its tasks in fixed slots of the ten 1 kHz ticks.
inline constexpr bool inSlowSlot(std::uint64_t tick, int slot) noexcept {
    return tick % kTicksPerSlowTick == static_cast<std::uint64_t>(slot);
}

}  // namespace rigidlift::base
