// The leader's control law for the whole team, from the reference to the
// input vector u (Section 3): one object, two steps, no I/O (Crazyflie's
// controller idea: a state and a step function).
//
//   100 Hz  positionStep   reference shaper -> ESO position loop (eqs. 9-13)
//                          -> f_d -> R_d, Omega_d (eq. 15)
//   1 kHz   attitudeStep   geometric attitude loop with the disturbance
//                          observer (eqs. 16-19) -> tau; f = R^T f_d
//                          (Section 3.2); u = K [f; tau] (eq. 27), or the
//                          bounded allocator that knows the rotor limits
//
// What the team actually produced (recordApplied) closes eq. 16 and the
// ESO's saturation feedback.
#pragma once

#include <cstdint>

#include "control/allocation.hpp"
#include "control/attitude_loop.hpp"
#include "control/attitude_reference.hpp"
#include "control/bounded_allocation.hpp"
#include "control/position_loop.hpp"
#include "control/reference_shaper.hpp"
#include "control/team_model.hpp"
#include "control/trajectory.hpp"

namespace rigidlift::control {

// control.allocator: eq. 27 with per-vehicle mixers (the paper), or the
// system-level allocator that knows the rotor bounds (bounded_allocation.hpp).
enum class AllocatorKind : std::uint8_t { kPaper, kBounded };

// Lift-off, for the take-off observer (AttitudeLoopParams::takeoff_gamma):
// the team's CoM this far above where it rested at take-off, m. Well above
// motion capture's noise (about a millimetre); the scenarios' 0.6 m min-jerk
// references reach it 0.65 s (4 s climb) and 0.81 s (5 s climb) after the
// take-off command.
inline constexpr double kLiftoffHeight = 0.02;

// Largest tilt trim (AttitudeReferenceParams::tilt_trim_rate), rad: a CoM
// 3 cm off on the paper's pair (3.4 mrad per mm held by Table 2's k_R);
// beyond it the board file's CoM is wrong, and no trim should hide that.
inline constexpr double kMaxTiltTrim = 0.1;

struct TeamControllerParams {
    TeamModel model;
    Allocation allocation;                      // eq. 27's K
    InputVector weights = InputVector::Ones();  // diagonal of W (eq. 22), file order
    AllocatorKind allocator = AllocatorKind::kBounded;
    PositionLoopParams position;
    AttitudeReferenceParams reference;
    AttitudeLoopParams attitude;
    BoundedAllocationParams bounded;
    ReferenceShaperParams shaper;
};

// What may change in flight, with what is derived from it, built off the
// real-time thread (the constructor does the derivations) and handed to
// TeamController::setGains() whole. The model, the weights and the
// allocation matrix are fixed at boot.
struct TeamControllerGains {
    PositionLoopGains position;
    AttitudeReferenceParams reference;
    AttitudeLoopGains attitude;
    BoundedAllocationParams bounded;
    ReferenceShaperParams shaper;
    // The allocation for the weights (eq. 22): eq. 27's K and the bounded
    // allocator built on it, its factorisations done (about 85 KB).
    InputVector weights = InputVector::Ones();
    Allocation allocation;
    BoundedAllocator bounded_allocator;
    unsigned trim_axes = 0;  // tiltTrimAxes(allocation)

    TeamControllerGains() = default;
    // `rotor_effectiveness`: one airframe's mixer matrix, as for TeamController.
    TeamControllerGains(const TeamControllerParams& params, const Mat4& rotor_effectiveness);
};

struct TeamPositionInput {
    ReferenceSample reference;              // what the team is asked to track
    bool mocap_fresh = false;               // false: the open-loop descent below
    Vec3 measured_position = Vec3::Zero();  // r_c from motion capture, m
    bool output_saturated = false;          // some rotor could not give what was asked
    // Without motion capture: hold level and descend open loop with the ESO's
    // last disturbance estimate frozen, at this downward acceleration, m/s^2.
    double open_loop_descent_acceleration = 0.0;
};

// The body axes the tilt trim acts on (bit 0 x, bit 1 y): the lateral ones no
// pure force reaches (directForceAxes). A rotor out changes what the bounded
// allocator reaches, not this: its deficit is then a saturation, left alone.
unsigned tiltTrimAxes(const Allocation& allocation) noexcept;

// The ground attitude estimate the level take-off starts the ESO from
// (PositionLoop::reset, ground_tilt_limit): its tilt kept on the body axes with
// a body-lateral force channel (bits of `channel_axes`: 0 x, 1 y; the paper's
// pair has y), level on the others. Only on a channel does the offset become
// a demand at lift-off (f = R^T f_d); elsewhere that part is dropped by the
// allocation, and a start there would only be a guess at the disturbance, so
// the paper's zero start is kept (it measured better on x, docs/robustness.md
// cause 10).
Mat3 levelTakeoffAttitude(const Mat3& ground_attitude, unsigned channel_axes) noexcept;

// PositionReference (eq. 13's r_d and its derivatives) from a reference sample.
PositionReference positionReference(const ReferenceSample& sample) noexcept;

class TeamController {
  public:
    // `rotor_effectiveness`: one airframe's mixer matrix M (u_i = M T_i).
    TeamController(const TeamControllerParams& params, const Mat4& rotor_effectiveness);

    // New gains: the position loop's and eq. 15's from the next positionStep(),
    // the attitude loop's and the allocator's from the next attitudeStep().
    // No state is reset but, when the weights changed, the bounded
    // allocator's warm start. The same period and model as at construction.
    void setGains(const TeamControllerGains& gains) noexcept;

    // Motion capture back after positionStep ran without it: the ESO is
    // resynchronised at the returning fix (PositionLoop::resync) with the
    // velocity the open-loop descent gave: the ESO's velocity when the fixes
    // stopped, integrated through the stretch with the ESO's model (eq. 9):
    // the descent's acceleration vertically, the held disturbance estimate
    // sideways (the open loop holds level with no horizontal force).
    //
    // Take-off: observers at the team's state, integrals cleared, the shaper
    // restarted on the next reference, the allocator's warm start forgotten.
    // The ESO's disturbance starts at the tilt of `ground_attitude`, the
    // attitude estimate on the ground, on the body-lateral force channels'
    // axes (levelTakeoffAttitude; PositionLoop::reset, ground_tilt_limit).
    // Lift-off (for the take-off observer's window): the first fresh fix
    // kLiftoffHeight above `position`.
    void resetForTakeoff(const Vec3& position, const Vec3& angular_velocity,
                         const Mat3& ground_attitude) noexcept;

    // 100 Hz, airborne.
    void positionStep(const TeamPositionInput& input) noexcept;
    // 100 Hz, on the ground: level at `yaw`, no force.
    void holdLevel(double yaw) noexcept;

    // Rotors that deliver nothing, held at 0 by the bounded allocator from the
    // next attitudeStep() (bounded_allocation.hpp). The paper's allocator
    // (eq. 27 and the mixers) has no notion of them and ignores this.
    void setRotorsOut(const RotorsOut& out) noexcept { bounded_.setRotorsOut(out); }
    const RotorsOut& rotorsOut() const noexcept { return bounded_.rotorsOut(); }

    // 1 kHz, airborne: tau (eq. 19), f = R^T f_d, the allocation.
    void attitudeStep(const Mat3& rotation, const Vec3& angular_velocity) noexcept;
    // 1 kHz, on the ground: no wrench; armed, every vehicle at `idle_input`.
    void groundStep(bool armed, const Vec4& idle_input) noexcept;

    // What the team produced last tick, as u in file order (the own vehicle's
    // achieved input, the followers' commanded ones), with the estimated R.
    void recordApplied(const InputVector& applied, const Mat3& rotation) noexcept;

    const PositionLoopOutput& position() const noexcept { return position_; }
    // eq. 15's R_d and rates, before the tilt trim.
    const AttitudeSetpoint& setpoint() const noexcept { return setpoint_; }
    // The tilt trim, a rotation vector in R_d's frame (z = 0), rad; the
    // attitude loop tracks R_d exp(trim^x).
    const Vec3& tiltTrim() const noexcept { return trim_; }
    // The attitude the loop tracks: R_d exp(trim^x).
    Mat3 trackedRotation() const noexcept { return setpoint_.rotation * trim_rotation_; }
    const AttitudeLoopOutput& attitude() const noexcept { return attitude_; }
    // The team has lifted off since the last take-off (kLiftoffHeight).
    bool liftedOff() const noexcept { return lifted_off_; }
    // eq. 16 runs with the take-off observer's Gamma (AttitudeLoop).
    bool takeoffObserverActive() const noexcept { return attitude_loop_.takeoffObserverActive(); }
    const Wrench& wrench() const noexcept { return wrench_; }
    const InputVector& u() const noexcept { return u_; }
    // Bounded allocator: the rotor bounds changed the answer this tick.
    bool allocationSaturated() const noexcept { return allocation_saturated_; }
    const TeamControllerParams& params() const noexcept { return params_; }

  private:
    TeamControllerParams params_;
    ReferenceShaper shaper_;
    bool shaper_reset_ = false;
    PositionLoop position_loop_;
    AttitudeLoop attitude_loop_;
    BoundedAllocator bounded_;

    PositionLoopOutput position_{};
    AttitudeSetpoint setpoint_{};
    AttitudeLoopOutput attitude_{};
    Wrench wrench_ = Wrench::Zero();
    InputVector u_ = InputVector::Zero();
    bool allocation_saturated_ = false;
    Vec3 applied_torque_ = Vec3::Zero();
    Vec3 applied_force_world_ = Vec3::Zero();
    // Sum and count of applied_force_world_ since the last positionStep: the
    // mean force over the position loop's period, for the ESO's prediction
    // when params.position.predict_with_applied_force.
    Vec3 applied_force_sum_ = Vec3::Zero();
    int applied_force_count_ = 0;
    // Without motion capture (the open-loop branch of positionStep): how the
    // team is taken to move, from the ESO's last velocity, its disturbance
    // estimate and the open-loop descent's acceleration, for
    // PositionLoop::resync when the fixes return.
    bool blind_ = false;
    Vec3 blind_velocity_ = Vec3::Zero();
    double takeoff_height_ = 0.0;  // z of the team at take-off, m
    bool lifted_off_ = false;
    // Tilt trim (AttitudeReferenceParams::tilt_trim_rate): a rotation of R_d
    // about its own x and y axes, integrated from the body-lateral force the
    // allocation could not deliver (demand f = R^T f_d minus what the team
    // produced), so that a steady attitude error (a CoM offset held by e_R)
    // is flown as tilt instead of as lateral force the team does not have.
    Vec3 demanded_body_force_ = Vec3::Zero();
    Vec3 deficit_sum_ = Vec3::Zero();
    int deficit_count_ = 0;
    unsigned trim_axes_ = 0;  // bit k: body axis k (x, y) is trimmed
    Vec3 trim_ = Vec3::Zero();
    Mat3 trim_rotation_ = Mat3::Identity();
    void updateTrim() noexcept;
    // Bit k: a pure force reaches body axis k (x, y), the complement of the
    // trimmed axes (the paper's pair: y only).
    unsigned lateralChannelAxes() const noexcept { return ~trim_axes_ & 0b011u; }
};

}  // namespace rigidlift::control
