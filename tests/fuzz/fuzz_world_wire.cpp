// The live SIL's world wire (hal/host/world_wire): what a process on the
// loopback can send to the world, a vehicle or the ground station.
// Invariants: every decoder refuses a datagram of another type; a decoded
// frame has its fields in their documented ranges and re-encodes to exactly
// the datagram's bytes.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "fuzz_check.hpp"
#include "hal/host/world_wire.hpp"

namespace wire = rigidlift::hal::host::wire;

namespace {

template <class Frame>
void roundTrip(std::span<const std::uint8_t> d, const Frame& m) {
    std::array<std::uint8_t, wire::kMaxSize> again{};
    const std::size_t n = wire::encode(m, again);
    RIGIDLIFT_FUZZ_CHECK(n == d.size(), "a decoded frame does not re-encode to its size");
    RIGIDLIFT_FUZZ_CHECK(std::memcmp(again.data(), d.data(), n) == 0,
                         "a decoded frame re-encodes to other bytes");
}

bool finite(const std::array<double, 3>& v) {
    return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::span<const std::uint8_t> d(data, size);
    wire::Type type{};
    const wire::Status peeked = wire::peek(d, type);

    wire::ImuFrame imu;
    wire::MotorFrame motors;
    wire::MocapFrame mocap;
    wire::StartFrame start;
    const wire::Status s_imu = wire::decode(d, imu);
    const wire::Status s_motors = wire::decode(d, motors);
    const wire::Status s_mocap = wire::decode(d, mocap);
    const wire::Status s_start = wire::decode(d, start);
    const int accepted = (s_imu == wire::Status::kOk) + (s_motors == wire::Status::kOk) +
                         (s_mocap == wire::Status::kOk) + (s_start == wire::Status::kOk);
    RIGIDLIFT_FUZZ_CHECK(accepted <= 1, "one datagram decoded as two frame types");
    if (accepted == 1) {
        RIGIDLIFT_FUZZ_CHECK(peeked == wire::Status::kOk, "decoded what peek refuses");
        RIGIDLIFT_FUZZ_CHECK(size <= wire::kMaxSize, "decoded a datagram over kMaxSize");
    }
    if (s_imu == wire::Status::kOk) {
        RIGIDLIFT_FUZZ_CHECK(type == wire::Type::kImu, "an IMU frame of another type");
        RIGIDLIFT_FUZZ_CHECK(imu.slot != 0 && imu.world_time >= 0 && finite(imu.gyro) &&
                                 finite(imu.accel) && imu.gyro_bias >= 0.0 &&
                                 imu.gyro_noise_density >= 0.0 && imu.accel_noise_density >= 0.0,
                             "an IMU frame field out of range");
        roundTrip(d, imu);
    }
    if (s_motors == wire::Status::kOk) {
        RIGIDLIFT_FUZZ_CHECK(type == wire::Type::kMotors, "a motor frame of another type");
        for (double c : motors.commands)
            RIGIDLIFT_FUZZ_CHECK(c >= 0.0 && c <= 1.0, "a motor command outside [0, 1]");
        RIGIDLIFT_FUZZ_CHECK(motors.slot != 0, "a motor frame from slot 0");
        roundTrip(d, motors);
    }
    if (s_mocap == wire::Status::kOk) {
        RIGIDLIFT_FUZZ_CHECK(type == wire::Type::kMocap, "a mocap frame of another type");
        RIGIDLIFT_FUZZ_CHECK(mocap.world_time >= 0 && finite(mocap.position) &&
                                 std::isfinite(mocap.yaw) && finite(mocap.true_position) &&
                                 finite(mocap.true_velocity) && finite(mocap.true_attitude),
                             "a mocap frame field out of range");
        roundTrip(d, mocap);
    }
    if (s_start == wire::Status::kOk) {
        RIGIDLIFT_FUZZ_CHECK(type == wire::Type::kStart, "a start frame of another type");
        RIGIDLIFT_FUZZ_CHECK(start.slot == 0, "a start frame not from the ground slot");
        roundTrip(d, start);
    }
    (void)wire::toString(s_imu);
    return 0;
}
