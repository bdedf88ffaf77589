// Monotonic time as the firmware sees it. On the board it is CLOCK_MONOTONIC;
// in software-in-the-loop it is the simulator's clock, advanced in lockstep
// (PX4's lockstep scheduler idea), so a simulated flight never reads wall time.
#pragma once

#include <cmath>
#include <cstdint>

namespace rigidlift::hal {

using Nanoseconds = std::int64_t;

inline constexpr Nanoseconds kNanosecondsPerSecond = 1'000'000'000;

inline constexpr double toSeconds(Nanoseconds t) {
    return static_cast<double>(t) * 1e-9;
}

// Seconds (a configuration value) to clock nanoseconds, rounded.
inline Nanoseconds toNanoseconds(double seconds) noexcept {
    return static_cast<Nanoseconds>(std::llround(seconds * 1e9));
}

class Clock {
  public:
    virtual ~Clock() = default;
    // Monotonic, never decreasing; the epoch is arbitrary (boot or simulation start).
    virtual Nanoseconds now() const noexcept = 0;
};

}  // namespace rigidlift::hal
