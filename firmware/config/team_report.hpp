// What `rigidlift-inspect` prints: the team model, the allocation and the
// take-off check of a board file, as one JSON object (SI units, matrices as rows).
#pragma once

#include <nlohmann/json.hpp>

#include "firmware/config/board_config.hpp"

namespace rigidlift::firmware {

nlohmann::json teamReport(const BoardConfig& config);

// "" when every number of `report` is finite; otherwise which one is not, as
// "allocation[0][3] is not finite (it comes from control.delta, ...)". The
// JSON writer prints NaN and inf as null, so a report with one is refused, not
// printed (rigidlift-inspect exits 2).
std::string nonFiniteReportValue(const nlohmann::json& report);

}  // namespace rigidlift::firmware
