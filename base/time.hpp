// Time as the firmware counts it: signed 64-bit nanoseconds of a monotonic
// clock (CLOCK_MONOTONIC on the board, the simulator's clock in SIL), and the
// only conversions to and from seconds.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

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

inline constexpr Nanoseconds kMaxNanoseconds = std::numeric_limits<Nanoseconds>::max();
inline constexpr Nanoseconds kMinNanoseconds = std::numeric_limits<Nanoseconds>::min();

// A count of nanoseconds held in a double, rounded to nearest (halves away
// from zero, as llround) when it fits in Nanoseconds; false, `out` untouched,
// when it does not or is not finite. 2^63 is exact in a double and every
// double below it converts, so the test is exact: nothing wraps.
inline bool checkedRoundNanoseconds(double ns, Nanoseconds& out) noexcept {
    if (!(ns >= -9223372036854775808.0 && ns < 9223372036854775808.0)) return false;
    out = static_cast<Nanoseconds>(std::llround(ns));
    return true;
}

// Seconds (a configuration value) to clock nanoseconds, rounded to nearest;
// false when it does not fit (|seconds| from about 9.22e9 s, 292 years) or is
// not finite. The loaders cap every duration far below that (seconds to
// minutes, firmware/config/parameters.cpp), so a checked value always fits.
inline bool checkedNanoseconds(double seconds, Nanoseconds& out) noexcept {
    return checkedRoundNanoseconds(seconds * 1e9, out);
}

// As checkedNanoseconds, for values a loader has already range-checked: one
// that does not fit saturates at the Nanoseconds range (never wraps: 1e10 s
// is the largest time there is, not LLONG_MIN), NaN gives 0.
inline Nanoseconds toNanoseconds(double seconds) noexcept {
    Nanoseconds out = 0;
    if (checkedNanoseconds(seconds, out)) return out;
    return seconds > 0.0 ? kMaxNanoseconds : seconds < 0.0 ? kMinNanoseconds : 0;
}

// A nanosecond count held in a double (a jitter offset), rounded, saturating.
inline Nanoseconds roundNanosecondsSaturating(double ns) noexcept {
    Nanoseconds out = 0;
    if (checkedRoundNanoseconds(ns, out)) return out;
    return ns > 0.0 ? kMaxNanoseconds : ns < 0.0 ? kMinNanoseconds : 0;
}

// t + d clamped to the Nanoseconds range: a time plus a configured latency
// can never wrap into the past (or the far future) however large either is.
inline Nanoseconds addSaturating(Nanoseconds t, Nanoseconds d) noexcept {
    Nanoseconds sum = 0;
    if (!__builtin_add_overflow(t, d, &sum)) return sum;
    return d > 0 ? kMaxNanoseconds : kMinNanoseconds;
}

}  // namespace rigidlift::base
