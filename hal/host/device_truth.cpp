#include "hal/host/device_truth.hpp"

namespace rigidlift::hal::host {

void WorldVehicle::setRotor(int rotor, double command, bool running) noexcept {
    world_.setRotorCommand(vehicle_, rotor, command, running);
}

}  // namespace rigidlift::hal::host
