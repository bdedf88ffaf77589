// A vehicle's own clock in software-in-the-loop: the lockstep clock plus a
// fixed offset, because boards' clocks are not synchronised and the firmware
// must never assume they are.
#pragma once

#include "hal/clock.hpp"

namespace rigidlift::hal::host {

class OffsetClock final : public Clock {
  public:
    OffsetClock(const Clock& base, Nanoseconds offset) : base_(base), offset_(offset) {}
    Nanoseconds now() const noexcept override { return base_.now() + offset_; }

  private:
    const Clock& base_;
    Nanoseconds offset_;
};

}  // namespace rigidlift::hal::host
