// The live SIL's wire between the world (`rigidlift-sim --serve`) and the
// processes it serves: each `rigidlift-fw --hal host` gets its vehicle's IMU
// truth (and the sensor's errors the world drew for it) and sends back the
// thrust commands its ESC models drive the rotors with: the BMI160 and ESC
// bus models run inside that process, under the real drivers; the ground station
// (`rigidlift-gcs --mocap world`) gets the motion-capture frames (and, for
// the logs only, the world's truth). Loopback only, so the checks are for
// mistakes, not adversaries: magic, version, type, exact size, a sender slot
// in range, finite numbers. A datagram failing one is counted and dropped.
// Little-endian, field by field, as the team's link protocol.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hal/clock.hpp"

namespace rigidlift::hal::host::wire {

inline constexpr std::uint32_t kMagic = 0x44574C52u;  // "RLWD" on the wire
// 2: ImuFrame carries truth and the sensor's errors (was: a noisy sample).
inline constexpr std::uint8_t kVersion = 2;
inline constexpr std::size_t kMaxSize = 256;

enum class Type : std::uint8_t {
    kImu = 1,     // world -> vehicle, every world step (1 kHz)
    kMotors = 2,  // vehicle -> world, every Motors::write (1 kHz)
    kMocap = 3,   // world -> ground station, every motion-capture frame
    kStart = 4,   // ground station -> world: start the clock (repeated until a mocap frame comes)
};

struct ImuFrame {
    std::uint8_t slot = 0;          // the receiving process's slot (1 + team index)
    Nanoseconds world_time = 0;     // ns since the world started
    std::array<double, 3> gyro{};   // rad/s, the vehicle's body frame, TRUE
    std::array<double, 3> accel{};  // m/s^2, specific force, TRUE
    // The scenario's imu_fault: the chip stops answering on its bus.
    bool failed = false;
    // The errors of this vehicle's sensor as the world drew them ([sim]), for
    // the process's BMI160 model: the same in every frame.
    double gyro_bias = 0.0;            // rad/s on each axis, signs drawn from noise_seed
    double gyro_noise_density = 0.0;   // rad/s/sqrt(Hz)
    double accel_noise_density = 0.0;  // m/s^2/sqrt(Hz)
    std::uint64_t noise_seed = 0;      // the model's random source
};

struct MotorFrame {
    std::uint8_t slot = 0;  // the sender's slot (1 + team index)
    bool armed = false;
    std::array<double, 4> commands{};  // normalised [0, 1]
};

struct MocapFrame {
    Nanoseconds world_time = 0;        // when the cameras took it, ns since the world started
    std::array<double, 3> position{};  // the tracked C, world frame, with the cameras' noise
    double yaw = 0.0;
    // Truth, for the live SIL's log.csv only (never fed to the firmware).
    std::array<double, 3> true_position{};
    std::array<double, 3> true_velocity{};
    std::array<double, 3> true_attitude{};  // roll, pitch, yaw of the system's R (eq. 21)
    bool crashed = false;
};

struct StartFrame {
    std::uint8_t slot = 0;  // always kGroundSlot (0) today
};

enum class Status : std::uint8_t {
    kOk,
    kTooShort,
    kBadMagic,
    kBadVersion,
    kBadType,
    kBadSize,
    kBadField
};
const char* toString(Status s) noexcept;

std::size_t encode(const ImuFrame& m, std::span<std::uint8_t> out) noexcept;
std::size_t encode(const MotorFrame& m, std::span<std::uint8_t> out) noexcept;
std::size_t encode(const MocapFrame& m, std::span<std::uint8_t> out) noexcept;
std::size_t encode(const StartFrame& m, std::span<std::uint8_t> out) noexcept;

// The type of a datagram that passes the header checks (magic, version, a
// known type, that type's exact size), or the reason it does not.
Status peek(std::span<const std::uint8_t> datagram, Type& type) noexcept;
Status decode(std::span<const std::uint8_t> datagram, ImuFrame& m) noexcept;
Status decode(std::span<const std::uint8_t> datagram, MotorFrame& m) noexcept;
Status decode(std::span<const std::uint8_t> datagram, MocapFrame& m) noexcept;
Status decode(std::span<const std::uint8_t> datagram, StartFrame& m) noexcept;

}  // namespace rigidlift::hal::host::wire
