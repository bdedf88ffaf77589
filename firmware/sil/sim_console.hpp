// The leader's console in the lockstep simulator: a scenario's [[console]]
// lines are typed at their times into the same commands a person reaches
// over rigidlift-fw --console (firmware/tuning/console_commands), acting on
// the simulated leader synchronously. A change is proposed between two
// ticks, so it is in force from the next one: position-loop gains from its
// next 100 Hz step, attitude gains from that very tick. Each answer goes to
// console.log, each change (with the tick it took effect) to params.csv.
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

#include "firmware/leader.hpp"
#include "firmware/scenario/scenario.hpp"
#include "firmware/tuning/change_log.hpp"
#include "firmware/tuning/console_commands.hpp"

namespace rigidlift::firmware::sil {

class SimConsole : private tuning::ConsoleTarget {
  public:
    SimConsole(const BoardConfig& board, const std::vector<scenario::ConsoleLine>& lines,
               LeaderCore& leader);
    ~SimConsole();
    SimConsole(const SimConsole&) = delete;
    SimConsole& operator=(const SimConsole&) = delete;

    // console.log and params.csv in `dir`; false and `error` if one cannot be opened.
    bool logTo(const std::string& dir, std::string& error);
    // Before the leader's tick at simulated time t: the lines due.
    void feed(double t) noexcept;
    // After it: a revision that came into force is logged with its tick.
    void afterTick();
    const tuning::ConsoleCounters& counters() const noexcept { return commands_.counters(); }
    // Every answer so far, for tests: "t > line" then the answer.
    const std::string& transcript() const noexcept { return transcript_; }

  private:
    bool armed() const override;
    bool apply(const LeaderTunables& tunables, std::string& why) override;
    std::string status() const override;
    bool save(const BoardConfig& config, std::string& message) override;
    bool setLogging(bool on, std::string& message) override;
    bool command(GroundCommandKind kind, std::string& message) override;

    const std::vector<scenario::ConsoleLine>& lines_;
    LeaderCore& leader_;
    tuning::ParamStore store_;
    tuning::ConsoleCommands commands_;
    std::size_t next_ = 0;
    std::uint32_t logged_revision_;
    std::string transcript_;
    std::FILE* console_log_ = nullptr;
    tuning::ParamChangeLog changes_;
};

}  // namespace rigidlift::firmware::sil
