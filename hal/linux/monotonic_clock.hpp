// The board's clock: CLOCK_MONOTONIC, never stepped by NTP.
#pragma once

#include <time.h>

#include "hal/clock.hpp"

namespace rigidlift::hal::linux_board {

class MonotonicClock final : public Clock {
  public:
    Nanoseconds now() const noexcept override {
        timespec ts{};
        ::clock_gettime(CLOCK_MONOTONIC, &ts);
        return static_cast<Nanoseconds>(ts.tv_sec) * kNanosecondsPerSecond + ts.tv_nsec;
    }
};

}  // namespace rigidlift::hal::linux_board
