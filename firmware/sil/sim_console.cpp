#include "firmware/sil/sim_console.hpp"

#include <cerrno>
#include <cstring>

#include "firmware/tuning/status_report.hpp"

namespace rigidlift::firmware::sil {

SimConsole::SimConsole(const BoardConfig& board, const std::vector<scenario::ConsoleLine>& lines,
                       LeaderCore& leader)
    : lines_(lines),
      leader_(leader),
      store_(board, board),  // the simulator reads the team file alone: no overlay
      commands_(store_, *this, board.console.allow_flight_commands),
      logged_revision_(leader.tunables().revision) {}

SimConsole::~SimConsole() {
    if (console_log_ != nullptr) std::fclose(console_log_);
}

bool SimConsole::logTo(const std::string& dir, std::string& error) {
    const std::string path = dir + "/console.log";
    console_log_ = std::fopen(path.c_str(), "w");
    if (console_log_ == nullptr) {
        error = path + ": cannot open for writing: " + std::strerror(errno);
        return false;
    }
    return changes_.open(dir + "/params.csv", error);
}

void SimConsole::feed(double t) noexcept {
    // One change per tick boundary: a line after one that proposed waits for
    // the next tick, as a person's next line would.
    while (next_ < lines_.size() && lines_[next_].t <= t && !leader_.tunablesPending()) {
        const scenario::ConsoleLine& l = lines_[next_++];
        char stamp[48];
        std::snprintf(stamp, sizeof stamp, "t = %.3f s > ", t);
        std::string answer;
        try {
            answer = commands_.execute(l.line);
        } catch (const std::exception& e) {  // the simulator's step() must not throw
            answer = std::string("ERR ") + e.what();
        }
        const std::string entry = stamp + l.line + "\n" + answer + "\n";
        transcript_ += entry;
        if (console_log_ != nullptr) std::fputs(entry.c_str(), console_log_);
    }
}

void SimConsole::afterTick() {
    const LeaderTunables& t = leader_.tunables();
    if (t.revision == logged_revision_) return;
    logged_revision_ = t.revision;
    if (changes_.isOpen()) changes_.write(leader_.tunablesTick(), t.revision, t.changes);
}

bool SimConsole::armed() const {
    return leader_.status().mode != Mode::kDisarmed;
}

bool SimConsole::apply(const LeaderTunables& tunables, std::string& why) {
    // Between two ticks the previous proposal has always been taken, and the
    // mode cannot change before the next tick's swap: it will be in force.
    if (!leader_.proposeTunables(tunables)) {
        why = "the previous change is still pending";
        return false;
    }
    return true;
}

std::string SimConsole::status() const {
    return tuning::formatStatus(tuning::snapshotOf(leader_));
}

bool SimConsole::save(const BoardConfig&, std::string& message) {
    message = "save is rigidlift-fw's: the simulator reads the team file alone";
    return false;
}

bool SimConsole::setLogging(bool, std::string& message) {
    message = "the simulator always writes log.csv";
    return false;
}

bool SimConsole::command(GroundCommandKind kind, std::string& message) {
    leader_.requestCommand(kind);
    message = "requested";
    return true;
}

}  // namespace rigidlift::firmware::sil
