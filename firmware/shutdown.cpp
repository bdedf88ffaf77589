#include "firmware/shutdown.hpp"

namespace rigidlift::firmware {

const char* shutdownEventText(ShutdownEvent e) noexcept {
    switch (e) {
        case ShutdownEvent::kStopRequested:
            return "stop requested";
        case ShutdownEvent::kLanding:
            return "airborne: landing before exit";
        case ShutdownEvent::kDisarming:
            return "armed on the ground: disarming before exit";
        case ShutdownEvent::kKill:
            return "second stop request: motors stopped at once";
        case ShutdownEvent::kTimeout:
            return "shutdown_landing timeout: motors stopped";
        case ShutdownEvent::kStillFollowing:
            return "shutdown_landing passed but the leader still flies the team: following on "
                   "until it lands (a second signal stops the motors)";
        case ShutdownEvent::kSafe:
            return "motors off: exiting";
    }
    return "?";
}

bool ShutdownSequencer::step(Vehicle& v, int requests, hal::Nanoseconds now,
                             ShutdownEvents& events) noexcept {
    events.count = 0;
    if (requests > handled_) {
        if (handled_ == 0) {
            started_ = now;
            events.add(ShutdownEvent::kStopRequested);
            if (v.airborne()) {
                v.requestCommand(GroundCommandKind::kLand);
                events.add(ShutdownEvent::kLanding);
            } else if (v.armedOnGround()) {
                v.requestCommand(GroundCommandKind::kDisarm);
                events.add(ShutdownEvent::kDisarming);
            }
        }
        if (requests >= 2 && !killed_) {
            killed_ = true;
            v.stopMotorsNow();
            events.add(ShutdownEvent::kKill);
        }
        handled_ = requests;
    }
    if (handled_ == 0) return false;

    // Asked again every tick until it took: one request could meet a mode
    // update that had to refuse it.
    if (!killed_) {
        if (v.flying()) {
            v.requestCommand(GroundCommandKind::kLand);
        } else if (v.armedOnGround()) {
            v.requestCommand(GroundCommandKind::kDisarm);
        }
    }
    // The timeout cuts motors that still run; a vehicle already safe (a
    // follower whose leader has landed and disarmed the team) just exits.
    if (!killed_ && !v.safeToExit() && now - started_ > landing_timeout_) {
        if (v.followingLeader()) {
            // The leader still flies the team with this vehicle in it.
            if (!still_following_reported_) {
                still_following_reported_ = true;
                events.add(ShutdownEvent::kStillFollowing);
            }
        } else {
            killed_ = true;
            timed_out_ = true;
            v.stopMotorsNow();
            events.add(ShutdownEvent::kTimeout);
        }
    }
    if (!v.safeToExit()) {
        safe_since_ = -1;
        return false;
    }
    if (safe_since_ < 0) {
        safe_since_ = now;
        events.add(ShutdownEvent::kSafe);
    }
    // A follower has nobody to tell; the leader lets its followers hear it.
    return v.role() == Role::kFollower || now - safe_since_ >= kSafeGrace;
}

}  // namespace rigidlift::firmware
