// The vertical speed of C from motion capture alone, for landed detection:
// the height's change over the last 0.2 s of consecutive fresh frames.
//
// Why not the position loop's ESO (eq. 9)? Its q2 is a model-based estimate:
// on the ground the ground's reaction is a force in no model, so the ESO
// books it as a disturbance only at its own bandwidth. With Table 2's
// w0 = 1.5 1/s its vertical velocity was still -0.20 m/s one second after
// touch-down, with the team at rest, and a failsafe landing never disarmed
// (issue 15, imu-stuck-follower seed 7021). A difference of measured heights
// has no model to be wrong about the ground.
//
// Noise: the cameras' 0.5 mm (1 sigma, hal/host/world.hpp) gives
// sqrt(2) 0.5 mm / 0.2 s = 3.5 mm/s, 1/28 of the 0.1 m/s landed threshold.
// Lag: 0.1 s on average, against landed detection's 1 s hold.
#pragma once

#include <array>

#include "hal/clock.hpp"

namespace rigidlift::firmware {

class ClimbRate {
  public:
    static constexpr int kSlots = 20;  // 0.2 s of 100 Hz slots

    // One 100 Hz slot: the latest height of C and whether it is a fresh fix.
    // A stale slot empties the window: the rate spans fresh frames only.
    void step(hal::Nanoseconds now, double height, bool fresh) noexcept {
        if (!fresh) {
            count_ = 0;
            return;
        }
        next_ = (next_ + 1) % kWindow;
        heights_[next_] = height;
        times_[next_] = now;
        if (count_ < kWindow) ++count_;
    }

    // A full window of fresh slots is behind the rate.
    bool valid() const noexcept { return count_ == kWindow; }
    // m/s, up positive; 0 while not valid.
    double rate() const noexcept {
        if (!valid()) return 0.0;
        const int oldest = (next_ + 1) % kWindow;
        const hal::Nanoseconds span = times_[next_] - times_[oldest];
        if (span <= 0) return 0.0;
        return (heights_[next_] - heights_[oldest]) / (static_cast<double>(span) * 1e-9);
    }

  private:
    static constexpr int kWindow = kSlots + 1;  // kSlots intervals
    std::array<double, kWindow> heights_{};
    std::array<hal::Nanoseconds, kWindow> times_{};
    int next_ = 0;
    int count_ = 0;
};

}  // namespace rigidlift::firmware
