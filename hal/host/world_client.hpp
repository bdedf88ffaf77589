// A `rigidlift-fw --hal host` process's devices: the IMU and the ESCs of its
// vehicle in the world served by `rigidlift-sim --serve`, over one datagram
// link (UDP on loopback; hal/host/world_wire.hpp). Same interfaces as the
// board's drivers, so the firmware cannot tell them apart. No allocation.
#pragma once

#include <array>
#include <cstdint>

#include "hal/clock.hpp"
#include "hal/datagram_link.hpp"
#include "hal/host/world_wire.hpp"
#include "hal/imu.hpp"
#include "hal/motors.hpp"

namespace rigidlift::hal::host {

class WorldClient final : public Imu, public Motors {
  public:
    struct Counters {
        std::uint64_t imu_frames = 0;
        std::uint64_t rejected = 0;  // failed a world-wire check, or meant for another slot
        std::uint64_t send_failures = 0;
        // read() calls that stopped at hal::kMaxDatagramsPerTick datagrams.
        std::uint64_t reads_at_bound = 0;
    };

    // `slot` is this process's (1 + team index); `clock` stamps the samples
    // on receipt, as a driver stamps its data-ready interrupt.
    WorldClient(DatagramLink& link, int slot, const Clock& clock) noexcept
        : link_(link), slot_(static_cast<std::uint8_t>(slot)), clock_(clock) {}

    // Imu: the newest sample among the datagrams read, at most
    // kMaxDatagramsPerTick of them (the rest wait for the next read).
    bool read(ImuSample& sample) noexcept override;
    // Motors: one MotorFrame to the world.
    void write(const RotorCommands& commands, bool armed) noexcept override;
    ImuFault fault() const noexcept override { return ImuFault::kNone; }
    EscHealth health() const noexcept override { return {}; }

    const Counters& counters() const noexcept { return counters_; }

  private:
    DatagramLink& link_;
    std::uint8_t slot_;
    const Clock& clock_;
    std::array<std::uint8_t, wire::kMaxSize> buffer_{};
    Counters counters_{};
};

}  // namespace rigidlift::hal::host
