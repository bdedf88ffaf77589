// The board's console target (tuning::ConsoleTarget) on the leader: its
// commands reach the real-time thread only through lock-free hand-offs (the
// tunables' DoubleBuffer, the runtime's status LatestValue and command
// mailbox), so a slow or hostile console never delays a tick. Runs on the
// console's own thread (firmware/console/console_server).
#pragma once

#include <string>

#include "firmware/console/console_server.hpp"
#include "firmware/runtime/flight_runtime.hpp"
#include "firmware/tuning/change_log.hpp"
#include "firmware/tuning/console_commands.hpp"

namespace rigidlift::firmware::runtime {

class RuntimeConsole : public tuning::ConsoleTarget {
  public:
    // `overlay_path`: where `save` writes (NAME.params.toml beside the team
    // file); `changes`: params.csv in the log directory, or null.
    RuntimeConsole(FlightRuntime& runtime, LeaderCore& leader, std::string overlay_path,
                   tuning::ParamChangeLog* changes);

    bool armed() const override;
    bool apply(const LeaderTunables& tunables, std::string& why) override;
    std::string status() const override;
    bool save(const BoardConfig& config, std::string& message) override;
    bool setLogging(bool on, std::string& message) override;
    bool command(GroundCommandKind kind, std::string& message) override;

  private:
    FlightRuntime& runtime_;
    LeaderCore& leader_;
    std::string overlay_path_;
    tuning::ParamChangeLog* changes_;
};

// The console server's handler: each line to the commands.
class ConsoleLines : public console::ConsoleHandler {
  public:
    explicit ConsoleLines(tuning::ConsoleCommands& commands) : commands_(commands) {}
    std::string handleLine(std::string_view line) override { return commands_.execute(line); }

  private:
    tuning::ConsoleCommands& commands_;
};

}  // namespace rigidlift::firmware::runtime
