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
// The descents start by accelerating down at this rate until land_speed,
// closed loop (the reference) and open loop alike. A reference whose velocity
// stepped from 0 to -land_speed took K_d land_speed off f_d at once: 23 N of
// the pair's 26 N at 1 m/s, and the tuned pair rolled to 0.7 rad and fell.
constexpr double kDescentAcceleration = 0.5;  // m/s^2 down
constexpr double kOpenLoopMargin = 3.0;       // s past the time to fall
// The descent reference never stops: it goes on down at land_speed, through
// the ground height, until landed (PX4's land mode descends until it detects
// the ground, for the same reason). A reference that stopped at the ground
// stepped its velocity from -land_speed to 0 there. Eq. 13's K_d (q2 - v_d)
// then pushed up by K_d land_speed (23.3 x 0.3 = 7 N on the pair, a quarter
// of its weight) just as the team touched down, and the tuned pair hopped
// about 10 cm. A floor further down only moves the step: at 1 m/s the team
// reached a 0.5 m floor as it touched down and rose 6 cm.
// So the reference is leashed to the team instead: never more than kLeash
// below the measured height, its velocity -land_speed once up to speed.
// Stopped by the ground, the position error settles at kLeash and the
// velocity error at land_speed, both pushing down: K_p kLeash + K_d land_speed
// = 10.5 + 7 N on the pair at 0.3 m/s, before eq. 13's integral and the ESO,
// which the ground's push winds down as well. In free descent the team lags
// the reference by far less (about 1 cm at 0.3 m/s), so the leash is slack.
// The held reference keeps its velocity on purpose: one brought to rest on
// the leash stepped its velocity to 0 while the ESO's velocity still lagged
// the stop, and the tuned pair rose 12 cm at 1 m/s. The leader's reference
// shaper (Table 2's board, w = 1 1/s) follows a held position moving at
// -land_speed on down to 3 land_speed / w past the leash (0.9 m at 0.3 m/s;
// 0.14 m 1.4 s after it engages, by the review's model of the shaper): a
// push of at most K_p (0.3 + 0.9) = 42 N down, which only presses a team
// that has touched down harder onto the ground (the landed detection
// disarms it 1.2 s after contact). The leash follows a team that rises,
// which meets at most that pull down plus the damping.
constexpr double kLeash = 0.3;  // m

// Distance and velocity of the descent `t` seconds in: up to speed at
// kDescentAcceleration, then at speed.
struct DescentProfile {
    double fallen = 0.0, velocity = 0.0, acceleration = 0.0;
};
DescentProfile descentProfile(double t, double speed) noexcept {
    const double a = kDescentAcceleration, ramp = speed / a;
    if (t < ramp) return {0.5 * a * t * t, -a * t, -a};
    return {speed * t - 0.5 * speed * ramp, -speed, 0.0};
}

// When the descent has fallen `fall` metres (the inverse of descentProfile).
double timeToFall(double fall, double speed) noexcept {
    const double a = kDescentAcceleration, ramp_fall = 0.5 * speed * speed / a;
    if (fall <= ramp_fall) return std::sqrt(2.0 * std::max(fall, 0.0) / a);
    return fall / speed + 0.5 * speed / a;
}

}  // namespace

void FlightSupervisor::request(GroundCommandKind command) noexcept {
    if (priority(command) >= priority(pending_)) pending_ = command;
}

control::ReferenceSample FlightSupervisor::descentReference(hal::Nanoseconds now, double yaw,
                                                            double measured_z) const noexcept {
    control::ReferenceSample ref;
    const double elapsed = base::toSeconds(now - descent_started_);
    const DescentProfile d = descentProfile(std::max(elapsed, 0.0), params_.land_speed);
    const double z = descent_start_.z() - d.fallen;
    ref.position = control::Vec3(descent_start_.x(), descent_start_.y(), z);
    ref.velocity.z() = d.velocity;
    ref.acceleration.z() = d.acceleration;
    // Held on the leash the velocity stays -land_speed (see kLeash).
    if (std::isfinite(measured_z)) ref.position.z() = std::max(z, measured_z - kLeash);
    ref.yaw = yaw;
    return ref;
}

double FlightSupervisor::openLoopDescentAcceleration(hal::Nanoseconds now) const noexcept {
    // The same ramp as the closed-loop reference's (descentProfile), as a
    // downward acceleration.
    const double elapsed = base::toSeconds(now - descent_started_);
    return -descentProfile(std::max(elapsed, 0.0), params_.land_speed).acceleration;
}

void FlightSupervisor::step(const SupervisorInput& in) noexcept {
    climb_rate_.step(in.position_time, in.position.z(), in.health.mocap_fresh);
    bool low = false;
    if (mode_ == Mode::kLanding || mode_ == Mode::kFailsafe) {
        const double height = in.position.z() - ground_height_;
        const double elapsed = base::toSeconds(in.now - descent_started_);
        const double fall = descent_start_.z() - ground_height_;
        const double to_ground = timeToFall(fall, params_.land_speed);
        const bool reference_down = elapsed >= to_ground;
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
            low = elapsed > to_ground + kOpenLoopMargin;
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
