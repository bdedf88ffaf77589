// A `rigidlift-fw --hal host` process's end of the world served by
// `rigidlift-sim --serve`, over one datagram link (UDP on loopback;
// hal/host/world_wire.hpp). It is what the process's bus models see of the
// world: the vehicle's IMU truth (ImuTruthSource, for the BMI160 model) and
// its rotors (RotorSink, driven by the ESC models). The drivers above the
// models cannot tell them from the board's chips. No allocation.
//
// Per tick (firmware/sil/bus_devices.hpp's after-tick, on the tick's thread):
// poll() takes the newest world frame, the bus models run, flush() sends the
// rotors' commands as one MotorFrame.
#pragma once

#include <array>
#include <cstdint>

#include "hal/clock.hpp"
#include "hal/datagram_link.hpp"
#include "hal/host/device_truth.hpp"
#include "hal/host/world_wire.hpp"

namespace rigidlift::hal::host {

class WorldClient final : public ImuTruthSource, public RotorSink {
  public:
    struct Counters {
        std::uint64_t imu_frames = 0;
        std::uint64_t rejected = 0;  // failed a world-wire check, or meant for another slot
        std::uint64_t send_failures = 0;
        // poll() calls that stopped at hal::kMaxDatagramsPerTick datagrams.
        std::uint64_t reads_at_bound = 0;
    };

    // `slot` is this process's (1 + team index).
    WorldClient(DatagramLink& link, int slot) noexcept
        : link_(link), slot_(static_cast<std::uint8_t>(slot)) {}

    // Reads at most kMaxDatagramsPerTick datagrams (the rest wait for the
    // next poll) and keeps the newest frame; true when one arrived.
    bool poll() noexcept;
    // The newest frame's truth (zero before the first).
    ImuTruth imuTruth() const noexcept override { return truth_; }
    void setRotor(int rotor, double command, bool running) noexcept override;
    // One MotorFrame with the four rotors as the ESC models last set them.
    void flush() noexcept;

    bool heard() const noexcept { return counters_.imu_frames > 0; }
    // The newest frame's other fields: the scenario's IMU fault and the
    // sensor's errors as the world drew them.
    const wire::ImuFrame& lastFrame() const noexcept { return frame_; }
    const Counters& counters() const noexcept { return counters_; }

  private:
    DatagramLink& link_;
    std::uint8_t slot_;
    std::array<std::uint8_t, wire::kMaxSize> buffer_{};
    wire::ImuFrame frame_{};
    ImuTruth truth_{};
    std::array<double, kRotorsPerVehicle> rotors_{};
    Counters counters_{};
};

}  // namespace rigidlift::hal::host
