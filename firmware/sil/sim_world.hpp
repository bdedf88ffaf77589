// The simulated world of one flight, built the same way for a board, a
// scenario and a seed wherever it runs: the lockstep simulator, the live
// SIL's world server and the timing benchmarks' UDP team. Same inputs, same
// true team, same noise.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "firmware/config/board_config.hpp"
#include "firmware/ground/ground_station.hpp"
#include "firmware/sil/bus_devices.hpp"
#include "firmware/sil/scenario.hpp"
#include "hal/host/device_truth.hpp"
#include "hal/host/offset_clock.hpp"
#include "hal/host/sim_devices.hpp"
#include "hal/host/world.hpp"

namespace rigidlift::firmware::sil {

// The world's rotor layout for the board's [airframe] (the one the mixer
// assumes), in each vehicle's own body frame.
hal::host::RotorGeometry rotorGeometry(const RotorLayout& rotors);

// The true team (masses, CoM and mountings off the board's nominal values for
// `seed`) at the scenario's start, with the board's rotor layout.
std::unique_ptr<hal::host::World> makeWorld(const BoardConfig& board, const Scenario& scenario,
                                            std::uint64_t seed);

// Motion capture of `world`: the markers define the nominal CoM (the world
// integrates about the true one), the scenario's mocap_dropout events scheduled.
std::unique_ptr<hal::host::SimMocap> makeMocap(const hal::host::World& world,
                                               const hal::Clock& clock, const BoardConfig& board,
                                               const Scenario& scenario, std::uint64_t seed);

// Each board's clock starts somewhere else (seconds since its own boot):
// vehicle i at (i + 1) kVehicleClockOffset, the ground station at
// kGroundClockOffset, so nothing can rely on synchronised clocks.
inline constexpr hal::Nanoseconds kVehicleClockOffset = 3'700'000'000;
inline constexpr hal::Nanoseconds kGroundClockOffset = -1'300'000'000;

// The vehicles' devices on one world, in file order: each vehicle's real
// drivers over its bus models (firmware/sil/bus_devices.hpp).
struct SimTeamDevices {
    // Per vehicle, then the ground station's.
    std::vector<std::unique_ptr<hal::host::OffsetClock>> clocks;
    std::vector<std::unique_ptr<hal::host::WorldVehicle>> world_ends;
    std::vector<std::unique_ptr<VehicleBusDevices>> devices;
};

// Vehicle i's clock starts at (i + 1) kVehicleClockOffset; its IMU noise is
// seeded seed + 100 + i wherever a seed is flown (busDeviceSetup), so the
// lockstep run, the live SIL and the UDP team see the same sensor.
SimTeamDevices makeTeamDevices(hal::host::World& world, const hal::Clock& clock,
                               const BoardConfig& board, const hal::host::SimParams& params,
                               std::uint64_t seed);

// The scenario's faults with a duration (link losses, IMU and ESC faults, a
// weak rotor) that are on at scenario time t: each while t is in
// [t_event, t_event + duration).
struct ActiveFaults {
    using PerRotor = std::array<std::array<bool, hal::kRotorsPerVehicle>, control::kMaxVehicles>;
    using RotorScale =
        std::array<std::array<double, hal::kRotorsPerVehicle>, control::kMaxVehicles>;
    bool ground_link_down = false;
    std::array<bool, control::kMaxVehicles> follower_link_down{};  // by team index
    std::array<bool, control::kMaxVehicles> imu_failed{};          // by team index
    std::array<bool, control::kMaxVehicles> imu_stuck{};           // by team index
    PerRotor esc_silent{};                                         // by team index, rotor
    // The thrust fraction each rotor delivers: 1 unless a rotor_thrust event
    // is on (overlapping ones multiply).
    RotorScale rotor_scale = allOnes();

  private:
    static RotorScale allOnes() noexcept {
        RotorScale r{};
        for (auto& v : r) v.fill(1.0);
        return r;
    }
};
ActiveFaults activeFaults(const Scenario& scenario, const BoardConfig& board, double t) noexcept;

// The world's side of the active faults: every rotor's thrust scale.
void applyRotorFaults(hal::host::World& world, const ActiveFaults& faults) noexcept;

// The scenario's disturbances acting at scenario time t.
void applyDisturbances(hal::host::World& world, const Scenario& scenario, double t) noexcept;

// Motion capture as a simulated ground station sees it: the cameras' frames
// re-stamped on the ground station's clock (`offset` from the world's).
class SimMocapSource final : public MocapSource {
  public:
    SimMocapSource(hal::host::SimMocap& mocap, hal::Nanoseconds offset)
        : mocap_(mocap), offset_(offset) {}
    bool poll(MocapFix& fix) noexcept override;

  private:
    hal::host::SimMocap& mocap_;
    hal::Nanoseconds offset_;
};

}  // namespace rigidlift::firmware::sil
