// summary.json of a simulated flight, and writing a file so that a crash
// never leaves half of it: temporary file, fsync, rename.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "firmware/config/board_config.hpp"
#include "firmware/sil/lockstep_sim.hpp"
#include "firmware/sil/scenario.hpp"

namespace rigidlift::firmware::sil {

nlohmann::json summaryJson(const SimSummary& s, const Scenario& scenario, const BoardConfig& board,
                           std::uint64_t seed);

bool writeFileAtomically(const std::string& path, const std::string& content);

}  // namespace rigidlift::firmware::sil
