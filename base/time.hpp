// Time as the firmware counts it: signed 64-bit nanoseconds of a monotonic
// clock (CLOCK_MONOTONIC on the board, the simulator's clock in SIL), and the
// only conversions to and from seconds.
#pragma once

#include <cmath>
#include <cstdint>

namespace rigidlift::base {

using Nanoseconds = std::int64_t;

inline constexpr Nanoseconds kNanosecondsPerSecond = 1'000'000'000;
inline constexpr Nanoseconds kNanosecondsPerMillisecond = 1'000'000;

// A duration in seconds, for the equations (which are in SI units).
inline constexpr double toSeconds(Nanoseconds t) noexcept {
    return static_cast<double>(t) * 1e-9;
}

// For logs and reports in milliseconds and microseconds.
inline constexpr double toMilliseconds(Nanoseconds t) noexcept {
    return static_cast<double>(t) * 1e-6;
}
inline constexpr double toMicroseconds(Nanoseconds t) noexcept {
    return static_cast<double>(t) * 1e-3;
}

// Seconds since `since`, at `now`.
inline constexpr double secondsSince(Nanoseconds since, Nanoseconds now) noexcept {
    return toSeconds(now - since);
}

// Seconds (a configuration value) to clock nanoseconds, rounded to nearest.
inline Nanoseconds toNanoseconds(double seconds) noexcept {
    return static_cast<Nanoseconds>(std::llround(seconds * 1e9));
}

}  // namespace rigidlift::base
