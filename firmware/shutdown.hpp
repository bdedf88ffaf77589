// How a vehicle stops when its process is asked to (SIGINT, SIGTERM, or the
// simulator's stop request): one sequence for both roles, run at the top of
// the vehicle's 1 kHz tick by the board runtime and by the lockstep simulator
// alike, so it is tested in lockstep as well as live. Pure: the requests and
// the time come in, events go out.
//
//   first request   leader disarmed: stop at once. Armed on the ground:
//                   disarm, then stop. Airborne: land (the landing descent),
//                   stop once disarmed after touch-down, or after
//                   landing_timeout, then with the motors killed.
//                   Follower: stop once its motors are off (the leader lands
//                   the team); after the same timeout it stops its motors
//                   unless the leader still flies the team with it (then it
//                   follows on: stopping in the air would bring all down).
//   second request  motors stopped at once (leader: kill, which the followers
//                   get with their next command), then stop.
// The leader keeps ticking kSafeGrace after it is safe, so that its
// followers hear "disarmed, motors off" (or the kill) before it goes silent.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/vehicle.hpp"
#include "hal/clock.hpp"

namespace rigidlift::firmware {

enum class ShutdownEvent : std::uint8_t {
    kStopRequested,
    kLanding,
    kDisarming,
    kKill,
    kTimeout,
    kStillFollowing,
    kSafe
};

const char* shutdownEventText(ShutdownEvent e) noexcept;

struct ShutdownEvents {
    static constexpr int kMax = 4;  // at most: stop requested, landing, kill, safe
    std::array<ShutdownEvent, kMax> events{};
    int count = 0;
    void add(ShutdownEvent e) noexcept {
        if (count < kMax) events[count++] = e;
    }
};

class ShutdownSequencer {
  public:
    static constexpr hal::Nanoseconds kSafeGrace = 50'000'000;

    explicit ShutdownSequencer(hal::Nanoseconds landing_timeout) noexcept
        : landing_timeout_(landing_timeout) {}

    // `requests`: stop requests so far (never decreasing). Call before the
    // vehicle's tick; true when the vehicle may exit now.
    bool step(Vehicle& vehicle, int requests, hal::Nanoseconds now,
              ShutdownEvents& events) noexcept;

    bool stopping() const noexcept { return handled_ > 0; }
    bool timedOut() const noexcept { return timed_out_; }
    bool killed() const noexcept { return killed_; }

  private:
    hal::Nanoseconds landing_timeout_;
    int handled_ = 0;
    hal::Nanoseconds started_ = 0;
    hal::Nanoseconds safe_since_ = -1;
    bool killed_ = false;
    bool timed_out_ = false;
    bool still_following_reported_ = false;
};

// The per-tick body of every driver of a vehicle (the board runtime's
// real-time loop, the lockstep simulator): the shutdown sequence, then the
// task table. True when the vehicle may exit after this tick.
inline bool tickVehicle(Vehicle& vehicle, ShutdownSequencer& shutdown, int stop_requests,
                        hal::Nanoseconds now, ShutdownEvents& events) noexcept {
    const bool done = shutdown.step(vehicle, stop_requests, now, events);
    vehicle.tick();
    return done;
}

}  // namespace rigidlift::firmware
