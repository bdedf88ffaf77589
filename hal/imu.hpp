// An inertial measurement unit as the firmware sees it: one sample per read,
// in the vehicle's own body frame (x forward, y left, z up along the thrust).
#pragma once

#include "control/math.hpp"
#include "hal/clock.hpp"

namespace rigidlift::hal {

struct ImuSample {
    Nanoseconds time = 0;                        // when it was sampled, on the firmware's clock
    control::Vec3 gyro = control::Vec3::Zero();  // angular rate, rad/s
    control::Vec3 accel =
        control::Vec3::Zero();  // specific force (acceleration minus gravity), m/s^2
};

class Imu {
  public:
    virtual ~Imu() = default;
    // Non-blocking: true and the newest sample when one arrived since the last
    // read, false otherwise (the caller counts missing samples for health).
    virtual bool read(ImuSample& sample) noexcept = 0;
};

}  // namespace rigidlift::hal
