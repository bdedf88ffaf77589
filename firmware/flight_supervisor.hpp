// The leader's flight supervisor: the mode machine (modes.hpp) with what it
// needs around it, and nothing else. Pure: time comes in as an argument, no
// I/O, so it is tested exhaustively as modes is.
//
//   - commands: the ground station's and the runtime's, merged between the
//     100 Hz slots by priority (kill > land > disarm > takeoff > arm), so a
//     command is never lost to the slot;
//   - landed detection: the descent reference has passed the ground and the
//     measured height stayed within 5 cm of it, slowly (< 0.1 m/s, measured
//     by motion capture: climb_rate.hpp says why not the ESO), for 1 s.
//     Without motion capture: once the open-loop descent has had time to
//     reach the ground, plus 3 s;
//   - the descent reference of landing and failsafe: straight down from where
//     the descent began, accelerating at 0.5 m/s^2 to land_speed, through the
//     ground height measured at arming until landed, never more than 0.3 m
//     below the measured height (no velocity step at its start or at
//     touch-down, at any land_speed: see kLeash), yaw held;
//   - the open-loop descent without motion capture: accelerate down at
//     0.5 m/s^2 until land_speed is reached, then hover thrust. It stays open
//     loop until landed (the timer above) once the team may be on the ground
//     after descending blind: motion capture, lost while the descent
//     reference still descended, is still lost when it reaches the ground
//     (the descent's time to fall), or its returning fix is within 5 cm of the ground.
//     (Frames lost with the reference already on the ground, a glitch at the
//     end of a landing, leave the loop's state fresh: the loop closes again.) A
//     fix returning after such a touch-down must not fly the team again: the
//     position loop's state is from before the loss (it measured the hover
//     height), and closing the loop on the ground lifted it (issue 15,
//     mocap-loss-3s). Earlier, in the air, the descent resumes closed loop;
//   - the kill latch the followers are told about.
#pragma once

#include <cstdint>

#include "control/math.hpp"
#include "control/trajectory.hpp"
#include "firmware/climb_rate.hpp"
#include "firmware/modes.hpp"
#include "hal/clock.hpp"

namespace rigidlift::firmware {

struct SupervisorParams {
    double land_speed = 0.0;  // m/s, > 0 (timeouts.land_speed)
};

struct SupervisorInput {
    hal::Nanoseconds now = 0;
    // Health this slot; `landed` is ignored (the supervisor decides it).
    ModeConditions health{};
    control::Vec3 position = control::Vec3::Zero();  // latest motion capture of C, m
    hal::Nanoseconds position_time = 0;              // when that fix arrived (leader's clock)
};

class FlightSupervisor {
  public:
    explicit FlightSupervisor(const SupervisorParams& params) noexcept : params_(params) {}
    // From the next step() (a landing under way continues at the new speed).
    void setParams(const SupervisorParams& params) noexcept { params_ = params; }

    // Between slots: the most safety-relevant command since the last step wins.
    void request(GroundCommandKind command) noexcept;
    // One 100 Hz slot: landed detection, then the pending command and the mode machine.
    void step(const SupervisorInput& input) noexcept;

    Mode mode() const noexcept { return mode_; }
    std::uint8_t failures() const noexcept { return failures_; }
    bool landed() const noexcept { return landed_; }
    // The last step entered flying (the controllers reset for take-off).
    bool tookOff() const noexcept { return took_off_; }
    // The descent flies open loop though motion capture may be fresh (see the
    // header): the position controller must not close the loop.
    bool openLoopLatched() const noexcept { return open_loop_latched_; }
    // A kill was commanded and not yet cleared by arming again.
    bool killLatched() const noexcept { return kill_latched_; }
    double groundHeight() const noexcept { return ground_height_; }

    // Landing and failsafe: the reference at `now`, holding `yaw`.
    // `measured_z`: the team's height from motion capture (the leash; NaN: none).
    control::ReferenceSample descentReference(hal::Nanoseconds now, double yaw,
                                              double measured_z) const noexcept;
    // Failsafe without motion capture: the downward acceleration at `now`, m/s^2.
    double openLoopDescentAcceleration(hal::Nanoseconds now) const noexcept;

  private:
    void enter(Mode next, const SupervisorInput& input) noexcept;

    SupervisorParams params_;
    Mode mode_ = Mode::kDisarmed;
    std::uint8_t failures_ = 0;
    GroundCommandKind pending_ = GroundCommandKind::kNone;
    bool landed_ = false;
    bool took_off_ = false;
    bool kill_latched_ = false;
    bool blind_ = false;              // no motion capture since the last slot with it
    bool blind_in_air_ = false;       // ... and it was lost with the reference still descending
    bool open_loop_latched_ = false;  // ... and may be on the ground: open loop to the end
    double ground_height_ = 0.0;      // z of C resting on the ground, from mocap at arming
    control::Vec3 descent_start_ = control::Vec3::Zero();
    hal::Nanoseconds descent_started_ = 0;
    hal::Nanoseconds low_since_ = -1;
    ClimbRate climb_rate_;  // of the motion-capture height, for landed detection
};

}  // namespace rigidlift::firmware
