#include "firmware/scenario/scenario_operator.hpp"

namespace rigidlift::firmware::scenario {

bool ScenarioOperator::commandOf(EventKind kind, link::Command& c) noexcept {
    switch (kind) {
        case EventKind::kArm:
            c = link::Command::kArm;
            return true;
        case EventKind::kTakeoff:
            c = link::Command::kTakeoff;
            return true;
        case EventKind::kLand:
            c = link::Command::kLand;
            return true;
        case EventKind::kDisarm:
            c = link::Command::kDisarm;
            return true;
        case EventKind::kKill:
            c = link::Command::kKill;
            return true;
        case EventKind::kMocapDropout:
        case EventKind::kFollowerLinkLoss:
        case EventKind::kGroundLinkLoss:
        case EventKind::kImuFault:
        case EventKind::kImuStuck:
        case EventKind::kEscSilent:
        case EventKind::kRotorThrust:
            return false;
    }
    return false;
}

}  // namespace rigidlift::firmware::scenario
