// One vehicle's devices in SIL as the board has them: the real BMI160 driver
// over the register-level model (hal/host/bmi160_model) and the real
// DroneCAN ESC driver over a simulated CAN bus with four ESC models
// (hal/host/sim_can_bus, esc_model), so every SIL flight runs the drivers
// (ArduPilot SITL's lesson: simulate the bus, not the measurement). The
// models read the world through ImuTruthSource and drive it through
// RotorSink: the lockstep World directly, or the live SIL's world link.
//
// Per tick, in this order: the firmware's tick (the drivers' read and write),
// then afterTick(): the drivers' start-up step when due (service(), a
// microsecond against an in-process model, so SIL runs it on the tick's
// thread; the board runs it on its device thread), then the CAN bus
// delivers the tick's frames to the ESCs, which drive their rotors and
// answer (read by the driver next tick).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>

#include "base/spsc_ring.hpp"
#include "drivers/bmi160.hpp"
#include "drivers/dronecan_escs.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/device_tasks.hpp"
#include "hal/host/bmi160_model.hpp"
#include "hal/host/candump_log.hpp"
#include "hal/host/device_truth.hpp"
#include "hal/host/esc_model.hpp"
#include "hal/host/sim_can_bus.hpp"
#include "hal/host/world.hpp"
#include "hal/host/world_client.hpp"

namespace rigidlift::firmware::sil {

struct BusDeviceSetup {
    drivers::Bmi160Config imu;
    hal::host::Bmi160ModelParams imu_model;
    drivers::DroneCanEscConfig escs;
    std::array<hal::host::EscModelConfig, hal::kRotorsPerVehicle> esc_models{};
};

// The board's [imu] and [esc] for the drivers; the models are the board's
// chips with the world's [sim] sensor errors, IMU noise seeded seed + 100 +
// vehicle (as every SIL mode flies a seed), ESC k at node id 10 + k.
BusDeviceSetup busDeviceSetup(const BoardConfig& board, const hal::host::SimParams& sim,
                              std::uint64_t seed, int vehicle);

class VehicleBusDevices final : public DeviceTasks {
  public:
    VehicleBusDevices(const hal::host::ImuTruthSource& truth, hal::host::RotorSink& rotors,
                      const hal::Clock& clock, const BusDeviceSetup& setup);
    VehicleBusDevices(const VehicleBusDevices&) = delete;
    VehicleBusDevices& operator=(const VehicleBusDevices&) = delete;

    hal::Imu& imu() noexcept { return imu_driver_; }
    hal::Motors& motors() noexcept { return esc_driver_; }

    // DeviceTasks. service() is a no-op here (afterTick runs the start-up).
    hal::Nanoseconds service(hal::Nanoseconds now) noexcept override;
    void afterTick(hal::Nanoseconds now) noexcept override;
    // The ESCs' side alone: the bus delivers and the ESC models run. They are
    // their own chips, so they keep running (and time out) after the
    // firmware's process has exited.
    void stepBus() noexcept { bus_.step(); }

    // The scenario's imu_fault: the chip stops answering on the bus.
    void setImuFailed(bool failed) noexcept;
    // The scenario's imu_stuck: the chip answers, its data frozen at the
    // last frame (Bmi160Model::setStuck).
    // Only a change of the scenario's flag touches the model, so a fault a
    // test injected in the model itself stays.
    void setImuStuck(bool stuck) noexcept;
    // The scenario's esc_silent: rotor `rotor`'s ESC sends nothing and stops
    // its rotor (EscModelFault::kSilent) while `silent`; back to healthy after.
    // Only a change of the scenario's flag touches the model, as above.
    void setEscSilent(int rotor, bool silent) noexcept;
    // Writes every frame on the bus to `out` in candump -l format as
    // `interface`, stamped with the bus clock plus `epoch` (the caller owns
    // the file; flushLog() before closing it).
    void logBusTo(std::FILE* out, const char* interface, hal::Nanoseconds epoch);
    bool flushLog() noexcept;
    // Flushes the log and detaches it: call before closing its file.
    bool stopLog() noexcept;

    drivers::Bmi160& imuDriver() noexcept { return imu_driver_; }
    drivers::DroneCanEscs& escDriver() noexcept { return esc_driver_; }
    hal::host::Bmi160Model& imuModel() noexcept { return imu_model_; }
    hal::host::SimCanBus& canBus() noexcept { return bus_; }
    hal::host::EscModel& escModel(int rotor) noexcept { return *esc_models_[rotor]; }

  private:
    hal::host::Bmi160Model imu_model_;
    drivers::Bmi160 imu_driver_;
    hal::host::SimCanBus bus_;
    std::array<std::unique_ptr<hal::host::EscModel>, hal::kRotorsPerVehicle> esc_models_;
    drivers::DroneCanEscs esc_driver_;
    std::unique_ptr<hal::host::CandumpLog> candump_;
    bool scenario_imu_stuck_ = false;
    std::array<bool, hal::kRotorsPerVehicle> scenario_esc_silent_{};
};

// The bus's frames handed from the tick's thread to a writer thread: the
// live SIL's fw process must not write a file on its 1 kHz thread. The tick's
// side only pushes into a fixed ring (a full ring drops and counts); the
// writer drains it into a candump log.
class BusLogRing final : public hal::host::CanFrameObserver {
  public:
    // About 2 frames a tick (RawCommand, Status, the 10 Hz and 1 Hz ones): 4096
    // is 2 s of slack for a writer woken every 50 ms.
    static constexpr std::size_t kCapacity = 4096;
    void onBusFrame(hal::Nanoseconds now, const hal::CanFrame& frame, bool) noexcept override {
        if (!ring_.push(Entry{now, frame})) dropped_.fetch_add(1, std::memory_order_relaxed);
    }
    // The writer thread: every waiting frame into `log`; how many.
    std::size_t drainTo(hal::host::CandumpLog& log) noexcept;
    std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

  private:
    struct Entry {
        hal::Nanoseconds time = 0;
        hal::CanFrame frame;
    };
    base::SpscRing<Entry, kCapacity> ring_;
    std::atomic<std::uint64_t> dropped_{0};
};

// A `rigidlift-fw --hal host` process's devices: its vehicle's bus devices
// over the world link (hal/host/world_client). After each tick: the newest
// world frame (its truth for the BMI160 model; its imu_fault; the sensor's
// errors, taken from the first frame), the bus devices' after-tick work,
// then the rotors to the world in one frame. All on the tick's thread.
class LiveBusDevices final : public DeviceTasks {
  public:
    LiveBusDevices(hal::host::WorldClient& world, const hal::Clock& clock,
                   const BusDeviceSetup& setup);
    hal::Imu& imu() noexcept { return devices_.imu(); }
    hal::Motors& motors() noexcept { return devices_.motors(); }
    hal::Nanoseconds service(hal::Nanoseconds now) noexcept override {
        return devices_.service(now);
    }
    void afterTick(hal::Nanoseconds now) noexcept override;
    VehicleBusDevices& devices() noexcept { return devices_; }
    // Every frame of the bus into `ring` (set before the runtime starts).
    void logBusTo(BusLogRing& ring) noexcept { devices_.canBus().setObserver(&ring); }

  private:
    hal::host::WorldClient& world_;
    VehicleBusDevices devices_;
    bool errors_known_ = false;
};

}  // namespace rigidlift::firmware::sil
