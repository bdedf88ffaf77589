// 100 Hz position loop of Section 3.1: the linear extended state observer (ESO)
// of eq. 9 and the controller of eq. 13, giving the inertial force command f_d.
//
// Discretisation. Not a forward-Euler step of eq. 9: its error poles sit at
// 1 - w0 T instead of exp(-w0 T) (0.40 vs 0.55 at w0 = 60, T = 0.01; unstable
// past w0 T = 2), and its plant model misses the T^2/2 acceleration term.
// Instead, a discrete observer of the exactly sampled plant: per
// axis the state x = [r, v, d1/m] obeys, over one tick with the acceleration
// input a = f_d/m - g z_I held (eq. 8) and d1 constant (Assumption 1),
//     x[k+1] = F x[k] + G a[k],  F = [1 T T^2/2; 0 1 T; 0 0 1],  G = [T^2/2; T; 0],
// with no approximation. The observer predicts with F, G and corrects with the
// newest mocap sample (current-estimator form, no extra tick of delay):
//     q+ = q- + M (r_c - q1-),   q-[k+1] = F q+[k] + G a[k].
// M is placed so that the error map (I - M C) F has the characteristic
// polynomial of exp(Abar T), Abar being eq. 12's matrix: all three poles at
// p = exp(-w0 T), the image of eq. 12's triple pole -w0 under z = exp(sT).
// Since Abar + w0 I is nilpotent, exp(Abar T) = p (I + N T + N^2 T^2 / 2) and
// its characteristic polynomial is (z - p)^3 exactly: no matrix exponential is
// needed at run time or in the constructor. Closed form (derivation in the .cpp):
//     M = [1 - p^3,  3 (1 - p)^2 (1 + p) / (2 T),  (1 - p)^3 / T^2],
// which tends to eq. 9's gains (3 w0, 3 w0^2, w0^3) times T as w0 T -> 0.
// This is stable for every w0 > 0 and exact for the sampled plant (a constant
// d1 is recovered with zero bias, at any speed), unlike the zero-order hold of
// eq. 9 itself, which treats the moving position sample as held for a tick.
//
// Velocity in eq. 13: the ESO's q2-hat. Motion capture gives position only
// (Section 4); q2-hat is model-based (it knows f_d), so it has no filter lag for
// the modelled acceleration, and its error q2-tilde obeys the same autonomous
// error dynamics as eq. 11, so closed-loop poles are eq. 14's plus the
// observer's (separation). A differenced mocap position would add a second
// filter with its own lag and 1/T noise gain that eq. 14's analysis ignores.
//
// Anti-windup (not in the paper): the integral term Ki int(e) of eq. 13 is
// clamped to +-integral_limit per axis and frozen while the output saturates
// (this loop's own force limit, or `output_saturated` fed back from the
// allocation / mixer, in which case the ESO also uses the force actually
// applied, see PositionLoopInput). The ESO's disturbance state is an integrator too: on the
// ground, or held down, it "learns" the ground reaction and, through -m q3-hat
// in eq. 13, would wind f_d up to the force limit. So m q3-hat is clamped to
// +-disturbance_limit per axis (Assumption 1's unmodelled terms are bounded in
// practice; an estimate beyond that bound is windup, not a disturbance).
//
// Force limit: vertical priority. f_d,3 is clamped to +-max_force first, then the
// horizontal part is scaled to the remaining budget sqrt(max^2 - f3^2), so a
// large horizontal error never trades away altitude.
//
// f_d rate (for Omega_d): eq. 13 differentiated analytically with the ESO's
// estimates, not a finite difference:
//     d f_d/dt   = -(Kp+Ki) e' - Ki e - Kd e'' + m r_d'''
//     d2 f_d/dt2 = -(Kp+Ki) e'' - Ki e' - Kd e''' + m r_d''''
// with e' = q2-hat - r_d', e'' = f_d/m - g z_I + q3-hat - r_d'',
// e''' = (d f_d/dt)/m - r_d'''. q3-hat's own derivatives are neglected: by
// Assumption 1 d1 changes slowly, and the estimate's derivative, w0^3 times the
// innovation, is dominated by mocap noise. The Ki e terms vanish while the
// integral is frozen or clamped. Both are mapped through the force limit's
// derivative when it is active.
#pragma once

#include "control/math.hpp"

namespace rigidlift::control {

// The trajectory of the team's CoM and the commanded yaw; zeros where unknown.
struct PositionReference {
    Vec3 position = Vec3::Zero();      // r_d, m
    Vec3 velocity = Vec3::Zero();      // r_d', m/s
    Vec3 acceleration = Vec3::Zero();  // r_d'', m/s^2
    Vec3 jerk = Vec3::Zero();          // r_d''', m/s^3 (for d f_d/dt)
    Vec3 snap = Vec3::Zero();          // r_d'''', m/s^4 (for d2 f_d/dt2)
    double yaw = 0.0;                  // psi_d, rad
    double yaw_rate = 0.0;             // rad/s
    double yaw_acceleration = 0.0;     // rad/s^2
};

struct PositionLoopParams {
    double mass = 0.0;               // m, kg (Section 2)
    double gravity = 9.81;           // g, m/s^2
    double dt = 0.01;                // T, s (100 Hz)
    double w0 = 0.0;                 // ESO bandwidth, rad/s (eq. 9, Table 2)
    Vec3 kp = Vec3::Zero();          // diagonal of Kp, N/m (eq. 13)
    Vec3 ki = Vec3::Zero();          // diagonal of Ki, N/(m s) (eq. 13)
    Vec3 kd = Vec3::Zero();          // diagonal of Kd, N s/m (eq. 13)
    double integral_limit = 0.0;     // N, bound on each axis of Ki int(e)
    double disturbance_limit = 0.0;  // N, bound on each axis of m q3-hat
    double max_force = 0.0;          // N, bound on |f_d| (vertical priority)
    // The ESO's model input (control.eso_applied_force). false: eq. 9 as the
    // paper writes it, u = f_d (the applied force only while the output
    // saturates). true: the force the team actually applied by the leader's
    // estimate, every tick (PositionLoopInput::applied_force_valid). On a team
    // whose body-x force is unreachable (the paper's pair, gram rank 5) that
    // part of f = R^T f_d is dropped by eq. 27 and x is driven only through
    // the pitch loop's lag; with u = f_d the ESO books that lag as the
    // disturbance d1 and -m q3-hat feeds it back at w0, which undamps a
    // 0.8 rad/s x mode under Table 2 (docs/robustness.md, "The x axis").
    bool predict_with_applied_force = false;
    // Not in the paper (control.ground_tilt_limit, docs/robustness.md cause
    // 10): at take-off the ESO's horizontal disturbance starts where f_d
    // points along the tilt the attitude estimate reads on the ground (the
    // caller keeps the tilt on its force channels' axes, levelTakeoffAttitude),
    // up to this angle, rad, in [0, kMaxGroundTilt]. On level ground that tilt is the
    // estimate's own offset (the leader IMU's mounting error, a gyro bias not
    // yet learned), so R_d starts at the attitude the team already sits at and
    // nothing turns the offset into body-lateral force at lift-off. 0: q3-hat
    // starts at zero (the paper).
    double ground_tilt_limit = 0.0;
};

// Largest ground_tilt_limit, rad (5.7 deg): beyond it the reading is a slope
// or a wrong mounting in the team file, not an offset to fly with.
inline constexpr double kMaxGroundTilt = 0.1;

// q3-hat at take-off for the ground attitude estimate R (body -> inertial):
// horizontally -g (r13, r23) / r33, so that f_d = m (g z_I - q3-hat) lies
// along R e3, its tilt scaled down to tilt_limit; vertically 0. Zero when
// tilt_limit is 0 or R's z axis does not point up.
Vec3 groundTiltDisturbance(const Mat3& ground_attitude, double gravity, double tilt_limit) noexcept;

// True when every field is finite and in range (positive mass, dt, w0, gains,
// limits; gravity >= 0). The constructor assumes this; the board loader checks it.
bool positionLoopParamsValid(const PositionLoopParams& params) noexcept;

struct PositionLoopInput {
    Vec3 measured_position = Vec3::Zero();  // r_c from motion capture, inertial, m
    PositionReference reference;
    // Fed back from the allocation / mixer about the previous tick's command:
    // set when it could not be delivered. Freezes the integral, and the ESO
    // then predicts with `applied_force`, the inertial force actually produced
    // (R times the force part of A u_saturated), N. Otherwise the ESO would
    // book the undelivered part as a disturbance and release it as a step
    // when saturation ends (the take-off windup the integral clamp cannot fix).
    bool output_saturated = false;
    Vec3 applied_force = Vec3::Zero();
    // With params.predict_with_applied_force: `applied_force` holds the
    // force applied over the last period (its mean) and the ESO predicts with
    // it even when nothing saturated. False (nothing recorded yet): f_d.
    bool applied_force_valid = false;
};

struct PositionLoopOutput {
    Vec3 force = Vec3::Zero();                 // f_d, inertial, N (eq. 13, limited)
    Vec3 force_rate = Vec3::Zero();            // d f_d/dt estimate, N/s
    Vec3 force_acceleration = Vec3::Zero();    // d2 f_d/dt2 estimate, N/s^2
    Vec3 position_estimate = Vec3::Zero();     // q1-hat, m
    Vec3 velocity_estimate = Vec3::Zero();     // q2-hat, m/s
    Vec3 disturbance_estimate = Vec3::Zero();  // q3-hat, estimate of d1/m, m/s^2
    Vec3 integral_term = Vec3::Zero();         // Ki int(e) used in this f_d, N
    bool integral_frozen = false;              // not integrated this tick (saturation)
    bool integral_limited = false;             // some axis sits at +-integral_limit
    bool disturbance_limited = false;          // some axis of m q3-hat sits at +-disturbance_limit
    bool saturated = false;                    // the force limit was active
    bool fault = false;                        // non-finite input: last valid output held
};

// M of the current-estimator form above for bandwidth w0 at period dt (the
// same on each axis). A run-time gain change computes it off the 1 kHz thread.
Vec3 esoCorrectionGains(double w0, double dt) noexcept;

// Per axis (the same for x, y, z), in the current-estimator form described above.
class ExtendedStateObserver {
  public:
    ExtendedStateObserver(double w0, double dt) noexcept;

    // New correction gains (esoCorrectionGains at this observer's dt); the state is kept.
    void setGains(const Vec3& gains) noexcept { gain_ = gains; }

    void reset(const Vec3& position, const Vec3& velocity = Vec3::Zero(),
               const Vec3& disturbance = Vec3::Zero()) noexcept;
    // Fold in the newest position sample: q+ = q- + M (r_c - q1-).
    void correct(const Vec3& measured_position) noexcept;
    // Bound each axis of q3-hat to +-limit (m/s^2); true when any axis was clipped.
    bool clampDisturbance(double limit) noexcept;
    // Advance `ticks` ticks with the held acceleration input a = f_d/m - g z_I.
    void predict(const Vec3& acceleration_input, int ticks = 1) noexcept;

    const Vec3& position() const noexcept { return q1_; }
    const Vec3& velocity() const noexcept { return q2_; }
    const Vec3& disturbance() const noexcept { return q3_; }
    // M, the correction gains (the same on each axis).
    const Vec3& gains() const noexcept { return gain_; }
    double dt() const noexcept { return dt_; }

  private:
    double dt_;
    Vec3 gain_;
    Vec3 q1_ = Vec3::Zero(), q2_ = Vec3::Zero(), q3_ = Vec3::Zero();
};

// Abar of eq. 12 for one axis: the continuous ESO error dynamics (poles at -w0).
Mat3 esoErrorMatrix(double w0) noexcept;

// The matrix of eq. 14 for one axis (0 = x, 1 = y, 2 = z): states
// [int(e), e, e'], the closed loop without observer error (eq. B.3).
Mat3 positionErrorMatrix(const PositionLoopParams& params, int axis) noexcept;

// A position loop's parameters with what is derived from them (the ESO's M),
// built off the real-time thread and handed to setGains() whole.
struct PositionLoopGains {
    PositionLoopParams params;
    Vec3 eso_gain = Vec3::Zero();  // esoCorrectionGains(params.w0, params.dt)

    PositionLoopGains() = default;
    explicit PositionLoopGains(const PositionLoopParams& p) noexcept
        : params(p), eso_gain(esoCorrectionGains(p.w0, p.dt)) {}
};

class PositionLoop {
  public:
    explicit PositionLoop(const PositionLoopParams& params) noexcept;

    // New gains and limits from the next step(); the observer's state and the
    // integral are kept (the period must be the same).
    void setGains(const PositionLoopGains& gains) noexcept;

    // Observer at `position` with zero velocity, zero integral and the
    // disturbance groundTiltDisturbance(ground_attitude, g, ground_tilt_limit)
    // (zero for a level ground attitude), scaled along its heading to fit
    // disturbance_limit; output at hover, f_d = m (g z_I - q3-hat).
    void reset(const Vec3& position, const Mat3& ground_attitude) noexcept;
    // Motion capture back after a stretch without it, in the air: the
    // observer at the returning fix with `velocity` (the caller's estimate of
    // how the team moved meanwhile), its disturbance estimate and the
    // integral kept. Without it the first step would predict one period from
    // the state before the loss (up to seconds old) and fold the whole drift
    // in as one innovation: on a failsafe descent whose frames came back 7 cm
    // above the ground that kick put f_d 4.6 N over the weight at touch-down,
    // and the team rose 10 cm.
    void resync(const Vec3& position, const Vec3& velocity) noexcept;
    PositionLoopOutput step(const PositionLoopInput& input) noexcept;

    const PositionLoopParams& params() const noexcept { return params_; }

  private:
    PositionLoopParams params_;
    ExtendedStateObserver eso_;
    Vec3 integral_ = Vec3::Zero();  // Ki int(e), N
    PositionLoopOutput last_;
    // Ticks since the last valid step whose motion the ESO has not yet
    // predicted (0 right after reset, more than 1 after faulted ticks).
    int pending_ticks_ = 0;
};

}  // namespace rigidlift::control
