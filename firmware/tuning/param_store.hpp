// The run-time parameter set (issue 13): what the console's set, revert and
// defaults change, off the real-time thread. A change is a list of
// assignments applied as one: every value is checked against its table entry
// (firmware/config/parameters.cpp), the guard against the vehicle's state,
// the whole new set against checkParameterSet (the cross-parameter rules and
// Theorems 4 and 8), and then everything derived is rebuilt
// (makeLeaderTunables: the ESO's M, eq. 16's discretisation, ...) into one
// LeaderTunables the leader swaps in at a tick boundary. Nothing is committed
// until the caller says the leader took it.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "firmware/config/board_config.hpp"
#include "firmware/config/param_checks.hpp"
#include "firmware/flight_params.hpp"

namespace rigidlift::firmware::tuning {

struct Assignment {
    const ParamSpec* spec = nullptr;
    int width = 1;
    std::array<double, 4> value{};
};

// A change checked and built, not yet in force.
struct Proposal {
    BoardConfig config;       // the whole new set
    LeaderTunables tunables;  // its revision, derived values and change list
};

class ParamStore {
  public:
    // `boot`: what the vehicle booted on (the team file with its overlay);
    // `team_file`: the team file alone (`defaults`).
    ParamStore(const BoardConfig& boot, const BoardConfig& team_file);

    // "NAME VALUE... [NAME VALUE...]": each NAME a tunable parameter followed
    // by exactly its number of values. Names the first bad word and why.
    std::variant<std::vector<Assignment>, ParamProblem> parse(
        std::span<const std::string_view> words) const;

    // Checks `change` against the current set and builds it. `armed`: the
    // team is armed or airborne (ParamGuard::kDisarmed entries are refused).
    // A change that sets nothing new is a problem too ("no change").
    std::variant<Proposal, ParamProblem> prepare(std::span<const Assignment> change,
                                                 bool armed) const;
    // The assignments that take the current set to `target` (revert, defaults).
    std::vector<Assignment> differencesTo(const BoardConfig& target) const;
    // The proposal is in force (the leader took it at a tick boundary).
    void commit(const Proposal& proposal);

    const BoardConfig& current() const noexcept { return current_; }
    const BoardConfig& boot() const noexcept { return boot_; }
    const BoardConfig& teamFile() const noexcept { return team_file_; }
    std::uint32_t revision() const noexcept { return revision_; }
    // The values of `spec` in the current set.
    Assignment get(const ParamSpec& spec) const;

  private:
    BoardConfig boot_;
    BoardConfig team_file_;
    BoardConfig current_;
    std::uint32_t revision_ = 1;
    FollowerTunables followers_;  // what the followers run on (and its revision)
};

// "6.9 5.56 35": the values as the console and the logs print them (%.9g).
std::string formatValues(const double* values, int width);
std::string paramName(const ParamSpec& spec);

}  // namespace rigidlift::firmware::tuning
