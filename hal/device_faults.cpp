#include "hal/imu.hpp"
#include "hal/motors.hpp"

namespace rigidlift::hal {

const char* imuFaultName(ImuFault fault) noexcept {
    switch (fault) {
        case ImuFault::kNone:
            return "none";
        case ImuFault::kStarting:
            return "starting";
        case ImuFault::kNotFound:
            return "not found";
        case ImuFault::kBusError:
            return "bus error";
        case ImuFault::kErrorRegister:
            return "error register";
        case ImuFault::kStuck:
            return "stuck";
        case ImuFault::kSaturated:
            return "saturated";
    }
    return "unknown";
}

const char* escFaultName(EscFault fault) noexcept {
    switch (fault) {
        case EscFault::kNone:
            return "none";
        case EscFault::kMissing:
            return "missing";
        case EscFault::kErrorCount:
            return "error count rising";
        case EscFault::kRpmMismatch:
            return "rpm disagrees with command";
        case EscFault::kBusOff:
            return "bus off";
    }
    return "unknown";
}

}  // namespace rigidlift::hal
