// The scenario's [sim] table: every world default of hal/host's SimParams,
// overridable by name, each with its unit and range (see the README).
#pragma once

#include <span>
#include <string>

#include "firmware/config/toml_fields.hpp"
#include "hal/host/world.hpp"

namespace rigidlift::firmware::sil {

struct SimParamSpec {
    const char* key;
    const char* unit;
    Range range;
    double hal::host::SimParams::*field;
    const char* description;
};

std::span<const SimParamSpec> simParameterTable() noexcept;

// Reads every key present in `sim` into `params` (range-checked); unknown keys
// are left for the caller's finish() to reject.
void applySimOverrides(TomlFields& sim, hal::host::SimParams& params);

// One command-line override `sim.KEY=VALUE` (rigidlift-sim --set): KEY one of
// the [sim] keys, VALUE a TOML number, checked exactly as in a scenario's
// [sim] table. Throws ConfigError naming the option and the reason.
void applySimSetting(const std::string& setting, hal::host::SimParams& params);

}  // namespace rigidlift::firmware::sil
