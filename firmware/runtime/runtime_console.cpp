#include "firmware/runtime/runtime_console.hpp"

#include <chrono>
#include <thread>

#include "firmware/config/param_overlay.hpp"

namespace rigidlift::firmware::runtime {
namespace {

// A proposal waits at most this long for the previous one to be taken (one
// tick), and then for the status that shows it in force (10 Hz).
constexpr auto kProposeWait = std::chrono::milliseconds(200);
constexpr auto kAppliedWait = std::chrono::milliseconds(1000);
constexpr auto kPoll = std::chrono::milliseconds(2);

}  // namespace

RuntimeConsole::RuntimeConsole(FlightRuntime& runtime, LeaderCore& leader, std::string overlay_path,
                               tuning::ParamChangeLog* changes)
    : runtime_(runtime),
      leader_(leader),
      overlay_path_(std::move(overlay_path)),
      changes_(changes) {}

bool RuntimeConsole::armed() const {
    // Before the first status the real-time thread has not run: disarmed.
    return runtime_.latestStatus().mode != Mode::kDisarmed;
}

bool RuntimeConsole::apply(const LeaderTunables& tunables, std::string& why) {
    const auto start = std::chrono::steady_clock::now();
    const unsigned rejected_before = leader_.tunablesRejected();
    while (!leader_.proposeTunables(tunables)) {
        if (std::chrono::steady_clock::now() - start > kProposeWait) {
            why = "the real-time thread did not take the previous change";
            return false;
        }
        std::this_thread::sleep_for(kPoll);
    }
    for (;;) {
        const tuning::StatusSnapshot s = runtime_.latestStatus();
        if (s.valid && s.tunables_revision == tunables.revision) {
            if (changes_ != nullptr)
                changes_->write(s.tunables_tick, tunables.revision, tunables.changes);
            return true;
        }
        if (!leader_.tunablesPending() && leader_.tunablesRejected() != rejected_before) {
            why = "the team armed before the next tick, and this change needs it disarmed";
            return false;
        }
        if (runtime_.finished() ||
            std::chrono::steady_clock::now() - start > kAppliedWait + kProposeWait) {
            why = "no status from the real-time thread shows it in force";
            return false;
        }
        std::this_thread::sleep_for(kPoll);
    }
}

std::string RuntimeConsole::status() const {
    return tuning::formatStatus(runtime_.latestStatus()) +
           (runtime_.logging() ? "\nlog: writing" : "\nlog: stopped");
}

bool RuntimeConsole::save(const BoardConfig& config, std::string& message) {
    std::string error;
    if (!saveOverlay(config, overlay_path_, error)) {
        message = "save failed: " + error;
        return false;
    }
    message = "saved to " + overlay_path_ + " (rigidlift-fw applies it at the next boot)";
    return true;
}

bool RuntimeConsole::setLogging(bool on, std::string& message) {
    runtime_.setLogging(on);
    message = on ? "log started" : "log stopped";
    return true;
}

bool RuntimeConsole::command(GroundCommandKind kind, std::string& message) {
    runtime_.requestCommand(kind);
    message = std::string(kind == GroundCommandKind::kArm      ? "arm"
                          : kind == GroundCommandKind::kDisarm ? "disarm"
                                                               : "kill") +
              " requested (status shows the mode)";
    return true;
}

}  // namespace rigidlift::firmware::runtime
