// The live SIL's log.csv and summary.json (`rigidlift-sim --merge`), the same
// columns and figures as the lockstep run's, from two files written by two
// processes on one host:
//   world.csv  (rigidlift-sim --serve): clock_ns, t, the world's truth, crashed; 1 kHz
//   flight.csv (the leader's rigidlift-fw --log): log.csv's columns with the
//              leader's ESTIMATES in x..yaw and t since its boot, then clock_ns
//              and timing columns; 100 Hz
// Both stamp rows with the host's CLOCK_MONOTONIC (clock_ns), which joins
// them: each flight row gets t = the world's time at its clock_ns (linear
// between the two world rows around it) and x..yaw = the truth of the world
// row nearest in clock_ns; the extra columns are dropped. Flight rows outside
// the world's span or beyond the scenario's duration are skipped (the lockstep
// log covers (0, duration]). The summary is scored by the same FlightScore as
// the lockstep run; the run counts as crashed when world.csv's last row says
// so, and as completed when not crashed and its rows reach the scenario's end
// (and failed, not completed, when the scenario asked for a flight and the
// flight.csv's mode never reached flying or world.csv's z never left the ground).
#pragma once

#include <cstdint>
#include <string>

#include "firmware/config/board_config.hpp"
#include "firmware/sil/flight_score.hpp"
#include "firmware/sil/scenario.hpp"

namespace rigidlift::firmware::sil {

struct MergeResult {
    SimSummary summary;
    int flight_rows = 0;   // rows read from flight.csv
    int skipped_rows = 0;  // of which outside the world's span or the scenario
};

// Reads both files and writes `log_path`. Throws ConfigError naming file:line
// and the reason for a bad CSV (missing column, wrong row length, a number
// that does not parse) or an unwritable output. A torn last line (no newline,
// or another field count than the header's: a process killed mid-row) is
// dropped with a message on stderr.
MergeResult mergeLogs(const BoardConfig& board, const Scenario& scenario,
                      const std::string& world_csv, const std::string& flight_csv,
                      const std::string& log_path);
// The same from the two files' contents already in memory (the fuzz target,
// tests/fuzz); the names stand in for the files' in messages.
MergeResult mergeLogTexts(const BoardConfig& board, const Scenario& scenario,
                          const std::string& world_text, const std::string& world_name,
                          const std::string& flight_text, const std::string& flight_name,
                          const std::string& log_path);

}  // namespace rigidlift::firmware::sil
