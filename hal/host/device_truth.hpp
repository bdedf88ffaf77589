// What the bus-level device models (hal/host/bmi160_model, esc_model) need
// from the world, and nothing more: the IMU truth at one vehicle, and a place
// for one vehicle's rotor commands. In lockstep both are the World itself
// (WorldVehicle below); in the live SIL they are the world link
// (WorldClient), so the models run inside each firmware process and the
// 1 kHz SPI and CAN traffic never crosses a process boundary.
#pragma once

#include "hal/host/world.hpp"
#include "hal/motors.hpp"

namespace rigidlift::hal::host {

class ImuTruthSource {
  public:
    virtual ~ImuTruthSource() = default;
    // The true gyro and specific force at the vehicle's IMU now, its body frame.
    virtual ImuTruth imuTruth() const noexcept = 0;
};

class RotorSink {
  public:
    virtual ~RotorSink() = default;
    // Rotor k's normalised command in [0, 1] as its ESC drives it (k is the
    // mixer's rotor, the world's rotor k); running = false spins it down.
    virtual void setRotor(int rotor, double command, bool running) noexcept = 0;
};

// One vehicle of a lockstep World as both.
class WorldVehicle final : public ImuTruthSource, public RotorSink {
  public:
    WorldVehicle(World& world, int vehicle) : world_(world), vehicle_(vehicle) {}
    ImuTruth imuTruth() const noexcept override { return world_.imuTruth(vehicle_); }
    void setRotor(int rotor, double command, bool running) noexcept override;

  private:
    World& world_;
    int vehicle_;
};

}  // namespace rigidlift::hal::host
