// The four ESCs of one quadrotor. Commands are normalised to [0, 1] (the
// mixer's c, PX4's convention); the backend maps them onto its protocol
// (DroneCAN RawCommand on the board, rotor models in the simulator).
#pragma once

#include <array>

namespace rigidlift::hal {

inline constexpr int kRotorsPerVehicle = 4;

using RotorCommands = std::array<double, kRotorsPerVehicle>;

class Motors {
  public:
    virtual ~Motors() = default;
    // armed = false stops every rotor whatever the commands say.
    virtual void write(const RotorCommands& commands, bool armed) noexcept = 0;
};

}  // namespace rigidlift::hal
