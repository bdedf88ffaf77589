// The console's commands (issue 13), as one function of a line: every answer's
// first word is OK or ERR (with the reason), so a script can drive it as well
// as a person at picocom. The bytes-to-lines part is firmware/console; what
// the commands act on is a ConsoleTarget, which the board runtime (threads)
// and the lockstep simulator (synchronous) each provide.
//
//   help                      the commands
//   list [PREFIX]             name, value, unit, range, when it takes effect, meaning
//   get NAME
//   set NAME VALUE... [NAME VALUE...]   one atomic change (ParamStore)
//   save                      the current set to the overlay (crash-safe)
//   revert                    the values at boot
//   defaults                  the team file's values (no overlay)
//   status                    mode, state, failures, health, timing, links
//   log start|stop
//   arm | disarm | kill       only with [console] allow_flight_commands = true
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "firmware/modes.hpp"
#include "firmware/tuning/param_store.hpp"

namespace rigidlift::firmware::tuning {

class ConsoleTarget {
  public:
    virtual ~ConsoleTarget() = default;
    // The team is armed or airborne (as last published by the leader).
    virtual bool armed() const = 0;
    // Hand `tunables` to the leader. True once it is in force (from a tick
    // boundary); false with the reason (e.g. the team armed meanwhile).
    virtual bool apply(const LeaderTunables& tunables, std::string& why) = 0;
    // The `status` text: several lines, no OK.
    virtual std::string status() const = 0;
    // Write `config`'s tunables to the overlay. The message says where, or why not.
    virtual bool save(const BoardConfig& config, std::string& message) = 0;
    virtual bool setLogging(bool on, std::string& message) = 0;
    // arm, disarm or kill, as the ground station's command would.
    virtual bool command(GroundCommandKind kind, std::string& message) = 0;
};

struct ConsoleCounters {
    std::uint64_t lines = 0;
    std::uint64_t errors = 0;   // answered ERR
    std::uint64_t changes = 0;  // accepted parameter changes
};

class ConsoleCommands {
  public:
    ConsoleCommands(ParamStore& store, ConsoleTarget& target, bool allow_flight_commands);

    // One line, without its end; the answer, lines joined by "\n".
    std::string execute(std::string_view line);
    const ConsoleCounters& counters() const noexcept { return counters_; }

  private:
    std::string list(std::string_view prefix) const;
    std::string get(std::string_view name) const;
    std::string change(std::span<const Assignment> assignments, const char* what);
    std::string flightCommand(GroundCommandKind kind, std::string_view word);

    ParamStore& store_;
    ConsoleTarget& target_;
    bool allow_flight_commands_;
    ConsoleCounters counters_;
};

}  // namespace rigidlift::firmware::tuning
