// The simulated clock of software-in-the-loop: time moves only when the
// simulator advances it, so runs are deterministic and faster than real time.
#pragma once

#include "hal/clock.hpp"

namespace rigidlift::hal::host {

class LockstepClock final : public Clock {
  public:
    explicit LockstepClock(Nanoseconds start = 0) : now_(start) {}

    Nanoseconds now() const noexcept override { return now_; }

    // Moves time forward by `step` (>= 0); a negative step is refused (returns
    // false) because a monotonic clock cannot go back.
    bool advance(Nanoseconds step) noexcept {
        if (step < 0) return false;
        now_ += step;
        return true;
    }

  private:
    Nanoseconds now_;
};

}  // namespace rigidlift::hal::host
