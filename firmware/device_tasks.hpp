// What a vehicle's device drivers need besides their 1 kHz read and write:
// the board runtime and the lockstep simulator both drive it, so a driver's
// start-up runs the same code on the board and in SIL.
//   service():   the drivers' initialisation and its retries (the BMI160's
//                start-up waits tens of milliseconds). The board runtime calls
//                it from a normal-priority thread, never the 1 kHz one; the
//                lockstep simulator between ticks, on its clock.
//   afterTick(): on the tick's thread after each tick, work that must follow
//                the firmware's writes in the same tick (the host bus models:
//                ESCs answering, the rotor frame to the world). Nothing on the board.
#pragma once

#include "hal/clock.hpp"

namespace rigidlift::firmware {

class DeviceTasks {
  public:
    virtual ~DeviceTasks() = default;
    // Advances every driver's background work by a bounded step; returns the
    // clock time it next needs calling (at the latest).
    virtual hal::Nanoseconds service(hal::Nanoseconds now) noexcept = 0;
    virtual void afterTick(hal::Nanoseconds now) noexcept = 0;
};

}  // namespace rigidlift::firmware
