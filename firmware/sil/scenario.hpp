// The simulator's scenario: the file's as the operator reads it
// (firmware/scenario/scenario.hpp: start pose, setpoints, events,
// disturbances) and the world's parameters from its [sim] table. See the README.
#pragma once

#include <string>
#include <vector>

#include "firmware/scenario/scenario.hpp"
#include "hal/host/world.hpp"

namespace rigidlift::firmware::sil {

using scenario::Disturbance;
using scenario::EventKind;
using scenario::eventKindName;
using scenario::ScenarioEvent;

struct Scenario : scenario::Scenario {
    hal::host::SimParams sim;  // world defaults with the file's [sim] overrides applied
};

// Throws ConfigError naming file, key and reason, the [sim] table's keys and
// ranges (sim_overrides.hpp) included. `vehicle_ids` are the board's ids, so
// per-vehicle events can be checked against the team.
Scenario loadScenario(const std::string& path, const std::vector<int>& vehicle_ids);
Scenario parseScenario(const std::string& text, const std::string& source_name,
                       const std::vector<int>& vehicle_ids);

}  // namespace rigidlift::firmware::sil
