// What `rigidlift-inspect` prints: the team model, the allocation and the
// take-off check of a board file, as one JSON object (SI units, matrices as rows).
#pragma once

#include <nlohmann/json.hpp>

#include "firmware/config/board_config.hpp"

namespace rigidlift::firmware {

nlohmann::json teamReport(const BoardConfig& config);

}  // namespace rigidlift::firmware
