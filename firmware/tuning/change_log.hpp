// params.csv: every accepted parameter change, one row per parameter, with
// the first leader tick it acted in (tickInForce: position-loop parameters
// from the next 100 Hz step), its time on the leader's clock
// (tick / 1 kHz), the revision, and the old and new values (vector elements
// separated by spaces). Written by the board runtime's console thread and by
// the lockstep simulator; each row is flushed and fsync'ed (changes are rare,
// and a crash must not lose the record of what the vehicle flew on).
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "firmware/flight_params.hpp"

namespace rigidlift::firmware::tuning {

class ParamChangeLog {
  public:
    ParamChangeLog() = default;
    ParamChangeLog(const ParamChangeLog&) = delete;
    ParamChangeLog& operator=(const ParamChangeLog&) = delete;
    ~ParamChangeLog() { close(); }

    // Creates (truncates) `path` and writes the header; false with `error`.
    bool open(const std::string& path, std::string& error);
    bool isOpen() const noexcept { return file_ != nullptr; }
    // One row per change of `revision`, whose set became current at `tick`;
    // false on a write error.
    bool write(std::uint64_t tick, std::uint32_t revision, const ParamChangeSet& changes);
    bool close();

  private:
    std::FILE* file_ = nullptr;
};

}  // namespace rigidlift::firmware::tuning
