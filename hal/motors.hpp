// The four ESCs of one quadrotor. Commands are normalised to [0, 1] (the
// mixer's c, PX4's convention); the backend maps them onto its protocol
// (DroneCAN RawCommand on the board, rotor models in the simulator).
#pragma once

#include <array>
#include <cstdint>

namespace rigidlift::hal {

inline constexpr int kRotorsPerVehicle = 4;

using RotorCommands = std::array<double, kRotorsPerVehicle>;

// Why the ESCs cannot be trusted: the driver's diagnosis from the ESCs' own
// reports. On the ground the core refuses to arm, in flight it fails safe.
enum class EscFault : std::uint8_t {
    kNone = 0,
    kMissing = 1,      // an ESC sent no status within its timeout
    kErrorCount = 2,   // an ESC's error count rose
    kRpmMismatch = 3,  // an ESC's speed disagrees with its command
    kBusOff = 4,       // the bus itself is down
};
inline constexpr EscFault kLastEscFault = EscFault::kBusOff;
const char* escFaultName(EscFault fault) noexcept;

// The fault says its rotor delivers nothing: the ESC is silent or does not
// follow its command (the leader allocates around such a rotor). A rising
// error count is an ESC still running; a bus off concerns no one rotor.
constexpr bool escFaultStopsRotor(EscFault fault) noexcept {
    return fault == EscFault::kMissing || fault == EscFault::kRpmMismatch;
}

struct EscHealth {
    EscFault fault = EscFault::kNone;
    int rotor = -1;  // the mixer's rotor (0..3) it concerns, -1 for the bus
};

class Motors {
  public:
    virtual ~Motors() = default;
    // armed = false stops every rotor whatever the commands say.
    virtual void write(const RotorCommands& commands, bool armed) noexcept = 0;
    virtual EscHealth health() const noexcept = 0;
};

}  // namespace rigidlift::hal
