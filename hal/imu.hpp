// An inertial measurement unit as the firmware sees it: one sample per read,
// in the vehicle's own body frame (x forward, y left, z up along the thrust).
#pragma once

#include <cstdint>

#include "control/math.hpp"
#include "hal/clock.hpp"

namespace rigidlift::hal {

struct ImuSample {
    Nanoseconds time = 0;                        // when it was sampled, on the firmware's clock
    control::Vec3 gyro = control::Vec3::Zero();  // angular rate, rad/s
    control::Vec3 accel =
        control::Vec3::Zero();  // specific force (acceleration minus gravity), m/s^2
};

// Why an IMU delivers nothing: its driver's own diagnosis. Any fault but
// kNone raises the core's IMU fault at once (it does not wait for
// timeouts.imu of silence); a faulted driver also returns no samples.
enum class ImuFault : std::uint8_t {
    kNone = 0,
    kStarting = 1,       // initialisation (or a retry of it) has not finished yet
    kNotFound = 2,       // no answer, or the wrong chip id
    kBusError = 3,       // a transfer failed
    kErrorRegister = 4,  // the chip reported an error
    kStuck = 5,          // identical data for too many fresh samples
    kSaturated = 6,      // a reading at the end of its range
};
const char* imuFaultName(ImuFault fault) noexcept;

class Imu {
  public:
    virtual ~Imu() = default;
    // Non-blocking: true and the newest sample when one arrived since the last
    // read, false otherwise (the caller counts missing samples for health).
    virtual bool read(ImuSample& sample) noexcept = 0;
    virtual ImuFault fault() const noexcept = 0;
};

}  // namespace rigidlift::hal
