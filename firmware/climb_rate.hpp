// The vertical speed of C from motion capture alone, for landed detection:
// the height's change over the last 20 new frames (0.2 s at 100 Hz), and
// the height's range over them.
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
    static constexpr int kSlots = 20;  // 0.2 s of 100 Hz frames

    // One 100 Hz slot: the latest fix of C, its height and its time (the
    // frame's, not the slot's), and whether motion capture is fresh. A fix
    // already taken (no new frame since the last slot) adds nothing; a
    // stale slot empties the window: the rate spans consecutive fresh frames.
    void step(hal::Nanoseconds frame_time, double height, bool fresh) noexcept {
        if (!fresh) {
            count_ = 0;
            return;
        }
        if (count_ > 0 && frame_time == times_[next_]) return;
        next_ = (next_ + 1) % kWindow;
        heights_[next_] = height;
        times_[next_] = frame_time;
        if (count_ < kWindow) ++count_;
    }

    // A full window of fresh frames is behind the rate.
    bool valid() const noexcept { return count_ == kWindow; }
    // m/s, up positive, from the window's end points; 0 while not valid.
    double rate() const noexcept {
        if (!valid()) return 0.0;
        const int oldest = (next_ + 1) % kWindow;
        const hal::Nanoseconds span = times_[next_] - times_[oldest];
        if (span <= 0) return 0.0;
        return (heights_[next_] - heights_[oldest]) / (static_cast<double>(span) * 1e-9);
    }
    // Highest less lowest height in the window, m: the end points alone read
    // a bounce whose period divides the window as still.
    double range() const noexcept {
        if (count_ == 0) return 0.0;
        double lo = heights_[next_], hi = heights_[next_];
        for (int k = 0; k < count_; ++k) {
            const double h = heights_[(next_ + kWindow - k) % kWindow];
            lo = h < lo ? h : lo;
            hi = h > hi ? h : hi;
        }
        return hi - lo;
    }
    // Slow: valid, |rate| < speed, and no excursion beyond speed x the window
    // (a team at rest moves by the cameras' noise, well under that).
    bool slowerThan(double speed) const noexcept {
        const double window =
            static_cast<double>(times_[next_] - times_[(next_ + 1) % kWindow]) * 1e-9;
        return valid() && (rate() < speed && rate() > -speed) && range() <= speed * window;
    }

  private:
    static constexpr int kWindow = kSlots + 1;  // kSlots intervals
    std::array<double, kWindow> heights_{};
    std::array<hal::Nanoseconds, kWindow> times_{};
    int next_ = 0;
    int count_ = 0;
};

}  // namespace rigidlift::firmware
