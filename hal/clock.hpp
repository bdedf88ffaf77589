// Monotonic time as the firmware sees it. On the board it is CLOCK_MONOTONIC;
// in software-in-the-loop it is the simulator's clock, advanced in lockstep
// (PX4's lockstep scheduler idea), so a simulated flight never reads wall time.
#pragma once

#include "base/time.hpp"

namespace rigidlift::hal {

// The units and conversions are base's (base/time.hpp), named here too
// because every device interface speaks them.
using base::kNanosecondsPerSecond;
using base::Nanoseconds;
using base::toNanoseconds;
using base::toSeconds;

class Clock {
  public:
    virtual ~Clock() = default;
    // Monotonic, never decreasing; the epoch is arbitrary (boot or simulation start).
    virtual Nanoseconds now() const noexcept = 0;
};

}  // namespace rigidlift::hal
