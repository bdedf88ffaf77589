#include "firmware/runtime/runtime_console.hpp"

#include <chrono>
#include <thread>

#include "firmware/config/param_overlay.hpp"

namespace rigidlift::firmware::runtime {
namespace {

// A proposal waits at most this long for a tick boundary to claim it (one
// tick, normally) before it is withdrawn, and then this long for the status
// (10 Hz) that says from which tick it was in force.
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
    const auto now = [] { return std::chrono::steady_clock::now(); };
    // Every earlier proposal was resolved (taken, dropped or withdrawn) before
    // its answer: nothing of ours is pending, and the counter is our baseline.
    const unsigned rejected_before = leader_.tunablesRejected();
    if (!leader_.proposeTunables(tunables)) {
        why = "a change is still pending in the real-time thread";
        return false;
    }
    // Taken or dropped at the next tick boundary; withdrawn if none came.
    const auto claim_deadline = now() + kProposeWait;
    while (leader_.tunablesPending() && now() < claim_deadline) std::this_thread::sleep_for(kPoll);
    if (leader_.tunablesPending() && leader_.withdrawTunables()) {
        why =
            "the real-time thread reached no tick boundary within 200 ms (withdrawn, not applied)";
        return false;
    }
    while (leader_.tunablesPending()) std::this_thread::sleep_for(kPoll);  // claimed: a tick's work
    if (leader_.tunablesRejected() != rejected_before) {
        why = "the team armed before the next tick, and this change needs it disarmed";
        return false;
    }
    // In force. The tick it became current comes with the next status (10 Hz).
    const auto status_deadline = now() + kAppliedWait;
    for (;;) {
        const tuning::StatusSnapshot s = runtime_.latestStatus();
        if (s.valid && s.tunables_revision == tunables.revision) {
            if (changes_ != nullptr)
                changes_->write(s.tunables_tick, tunables.revision, tunables.changes);
            return true;
        }
        if (now() > status_deadline || runtime_.finished()) {
            // It is in force all the same; only the tick is unknown.
            if (changes_ != nullptr) changes_->write(0, tunables.revision, tunables.changes);
            return true;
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
