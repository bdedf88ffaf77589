#include "firmware/modes.hpp"

namespace rigidlift::firmware {

std::uint8_t preArmFailures(const ModeConditions& c) noexcept {
    std::uint8_t bits = inFlightFailures(c);
    if (!c.estimator_converged) bits |= kFailEstimator;
    if (!c.followers_configured) bits |= kFailParams;
    return bits;
}

std::uint8_t inFlightFailures(const ModeConditions& c) noexcept {
    std::uint8_t bits = 0;
    if (!c.imu_healthy) bits |= kFailImu;
    if (!c.mocap_fresh) bits |= kFailMocap;
    if (!c.followers_ok) bits |= kFailFollowers;
    if (!c.escs_ok) bits |= kFailEsc;
    return bits;
}

Mode nextMode(Mode current, const ModeConditions& c, GroundCommandKind command) noexcept {
    if (command == GroundCommandKind::kKill) return Mode::kDisarmed;
    switch (current) {
        case Mode::kDisarmed:
            return command == GroundCommandKind::kArm && preArmFailures(c) == 0 ? Mode::kArmed
                                                                                : Mode::kDisarmed;
        case Mode::kArmed:
            // Still on the ground: losing a pre-arm condition simply disarms.
            if (command == GroundCommandKind::kDisarm || preArmFailures(c) != 0)
                return Mode::kDisarmed;
            return command == GroundCommandKind::kTakeoff ? Mode::kFlying : Mode::kArmed;
        case Mode::kFlying:
            if (inFlightFailures(c) != 0) return Mode::kFailsafe;
            // Disarm in the air is refused: only kill stops the motors while flying.
            return command == GroundCommandKind::kLand ? Mode::kLanding : Mode::kFlying;
        case Mode::kLanding:
            if (c.landed) return Mode::kDisarmed;
            if (inFlightFailures(c) != 0) return Mode::kFailsafe;
            return Mode::kLanding;
        case Mode::kFailsafe:
            // Latched until on the ground: a fault that clears mid-descent does not resume the
            // mission.
            return c.landed ? Mode::kDisarmed : Mode::kFailsafe;
    }
    return Mode::kDisarmed;
}

const char* modeName(Mode mode) noexcept {
    switch (mode) {
        case Mode::kDisarmed:
            return "disarmed";
        case Mode::kArmed:
            return "armed";
        case Mode::kFlying:
            return "flying";
        case Mode::kLanding:
            return "landing";
        case Mode::kFailsafe:
            return "failsafe";
    }
    return "unknown";
}

}  // namespace rigidlift::firmware
