#include "firmware/flight_supervisor.hpp"

#include <algorithm>
#include <cmath>

#include "base/time.hpp"

namespace rigidlift::firmware {
namespace {

int priority(GroundCommandKind k) noexcept {
    switch (k) {
        case GroundCommandKind::kKill:
            return 5;
        case GroundCommandKind::kLand:
            return 4;
        case GroundCommandKind::kDisarm:
            return 3;
        case GroundCommandKind::kTakeoff:
            return 2;
        case GroundCommandKind::kArm:
            return 1;
        case GroundCommandKind::kNone:
            return 0;
    }
    return 0;
}

constexpr double kLandedHeight = 0.05;                   // m above the ground height
constexpr double kLandedSpeed = 0.1;                     // m/s
constexpr hal::Nanoseconds kLandedHold = 1'000'000'000;  // 1 s
constexpr double kOpenLoopAcceleration = 0.5;            // m/s^2 down
constexpr double kOpenLoopMargin = 3.0;                  // s past the time to fall
// How far below the ground height the descent reference goes on at land_speed
// (PX4's land mode descends until it detects the ground, for the same reason).
// A reference that stopped at the ground stepped its velocity from -land_speed
// to 0 there: eq. 13's K_d (q2 - v_d) then pushed up by K_d land_speed
// (23.3 x 0.3 = 7 N on the pair, a quarter of its weight) just as the team
// touched down, and the tuned pair hopped about 10 cm. Going on through the
// ground, the touch-down only lowers f_d (the position error and the ESO's
// contact push both grow down). 0.5 m is more than the 1.2 s landed detection
// needs at 0.3 m/s (0.36 m), and bounds the push: K_p 0.5 m = 17.5 N < m g.
constexpr double kGroundPress = 0.5;  // m

}  // namespace

void FlightSupervisor::request(GroundCommandKind command) noexcept {
    if (priority(command) >= priority(pending_)) pending_ = command;
}

control::ReferenceSample FlightSupervisor::descentReference(hal::Nanoseconds now,
                                                            double yaw) const noexcept {
    control::ReferenceSample ref;
    const double elapsed = base::toSeconds(now - descent_started_);
    const double speed = params_.land_speed;
    const double z = descent_start_.z() - speed * elapsed;
    const double floor = ground_height_ - kGroundPress;
    ref.position = control::Vec3(descent_start_.x(), descent_start_.y(), std::max(z, floor));
    if (z > floor) ref.velocity.z() = -speed;
    ref.yaw = yaw;
    return ref;
}

double FlightSupervisor::openLoopDescentAcceleration(hal::Nanoseconds now) const noexcept {
    const double elapsed = base::toSeconds(now - descent_started_);
    return elapsed < params_.land_speed / kOpenLoopAcceleration ? kOpenLoopAcceleration : 0.0;
}

void FlightSupervisor::step(const SupervisorInput& in) noexcept {
    climb_rate_.step(in.position_time, in.position.z(), in.health.mocap_fresh);
    bool low = false;
    if (mode_ == Mode::kLanding || mode_ == Mode::kFailsafe) {
        const double height = in.position.z() - ground_height_;
        const double elapsed = base::toSeconds(in.now - descent_started_);
        const double fall = descent_start_.z() - ground_height_;
        const bool reference_down = elapsed >= fall / params_.land_speed;
        if (!in.health.mocap_fresh) {
            // A stretch without frames that began in the air, while the
            // reference still descended, has flown blind; one that began with
            // the reference on the ground (a glitch at the end of a landing)
            // has not, and the loop's state is fresh when the frames return.
            if (!blind_) blind_in_air_ = !reference_down;
            blind_ = true;
            // The reference is on the ground: so may the team be (the open
            // loop descends no faster than land_speed after its ramp).
            if (blind_in_air_ && reference_down) open_loop_latched_ = true;
        } else {
            // The returning fix of a blind stretch: on the ground, open loop
            // to the end; in the air the loop is closed again from here.
            if (blind_ && blind_in_air_ && height < kLandedHeight) open_loop_latched_ = true;
            blind_ = false;
            blind_in_air_ = false;
        }
        if (in.health.mocap_fresh && !open_loop_latched_) {
            low = reference_down && height < kLandedHeight && climb_rate_.slowerThan(kLandedSpeed);
        } else {
            low = elapsed > fall / params_.land_speed + kOpenLoopMargin;
        }
    }
    if (low && low_since_ < 0) low_since_ = in.now;
    if (!low) low_since_ = -1;
    landed_ = low_since_ >= 0 && in.now - low_since_ >= kLandedHold;

    ModeConditions c = in.health;
    c.landed = landed_;
    const GroundCommandKind command = pending_;
    pending_ = GroundCommandKind::kNone;
    failures_ =
        mode_ == Mode::kDisarmed || mode_ == Mode::kArmed ? preArmFailures(c) : inFlightFailures(c);
    const Mode next = nextMode(mode_, c, command);
    if (command == GroundCommandKind::kKill) kill_latched_ = true;
    took_off_ = false;
    if (next != mode_) enter(next, in);
}

void FlightSupervisor::enter(Mode next, const SupervisorInput& in) noexcept {
    const Mode previous = mode_;
    mode_ = next;
    switch (next) {
        case Mode::kArmed:
            ground_height_ = in.position.z();
            kill_latched_ = false;
            break;
        case Mode::kFlying:
            took_off_ = true;
            break;
        case Mode::kLanding:
        case Mode::kFailsafe:
            if (previous != Mode::kLanding && previous != Mode::kFailsafe) {
                descent_start_ = in.position;
                descent_started_ = in.now;
                blind_ = blind_in_air_ = false;
                open_loop_latched_ = false;
            }
            low_since_ = -1;
            break;
        case Mode::kDisarmed:
            blind_ = blind_in_air_ = false;
            open_loop_latched_ = false;
            break;
    }
}

}  // namespace rigidlift::firmware
