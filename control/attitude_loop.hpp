// The 1 kHz attitude loop of Section 3.2: the disturbance observer of eq. 16
// and the geometric controller of eq. 19, for the whole team as one rigid
// body (eqs. 3-4) in the system body frame xyz.
#pragma once

#include "control/math.hpp"

namespace rigidlift::control {

// Longest take-off observer window (AttitudeLoopParams::takeoff_time), s: a
// take-off (the scenarios' take as 4-5 s) with room to spare; a window that
// runs into the flight is a second Gamma, not a take-off observer.
inline constexpr double kMaxTakeoffObserverTime = 30.0;

struct AttitudeLoopParams {
    Mat3 inertia = Mat3::Identity();  // J about C, system body axes (eq. A.3), kg m^2
    double k_r = 3.9;                 // k_R of eq. 19 (Table 2), N m per unit of e_R
    double k_omega = 1.3;             // k_Omega of eq. 19 (Table 2), N m s/rad
    // s: eq. 19's k_R e_R + k_Omega E_Omega is multiplied, body axis by body
    // axis, by s (control.attitude_axis_scale). (1, 1, 1) is eq. 19 exactly.
    // A team whose principal moments differ 47-fold (the paper's pair: 0.0167
    // on pitch against 0.78-0.79 kg m^2) has, with scalar gains, a rate loop
    // 47 times faster on one axis than on another: on the pair's pitch axis
    // k_Omega / J_yy is the pole that a link delay destabilises
    // (docs/robustness.md, cause 5). Scaling k_R and k_Omega together keeps
    // that axis's slow pole 2 k_R / k_Omega, the "actuator" of the x loop.
    Vec3 axis_scale = Vec3::Ones();
    double gamma = 0.0005;  // Gamma of eq. 16 (Table 2), 1/s; error poles at -gamma (double)
    // Take-off observer (not in the paper; control.takeoff_gamma and
    // takeoff_gamma_time): from reset() (the take-off command) until
    // takeoff_time seconds after liftedOff() (TeamController) eq. 16 runs
    // with takeoff_gamma, then with gamma from the estimate it has learned.
    // On the ground it learns the feedback torque the ground holds (an IMU's
    // mounting error; on a slope, the slope): the window's end is counted
    // from lift-off so that at least takeoff_time of flight at takeoff_gamma
    // unlearns it. Without a lift-off the window closes
    // kMaxTakeoffObserverTime after reset().
    // A CoM offset's torque appears as a step when the team leaves the
    // ground; Table 2's Gamma (a 4292 s rise) never learns it, so e_R holds it
    // for the whole flight and, through f = R^T f_d, so does the body-lateral
    // force channel (docs/robustness.md, cause 8). Table 2's Gamma then holds
    // the learned torque: its poles at -0.0005 1/s move it by 5e-5 of a new
    // step in 20 s. takeoff_gamma = 0 (or takeoff_time = 0): eq. 16 with gamma
    // throughout, the paper.
    double takeoff_gamma = 0.0;    // 1/s
    double takeoff_time = 0.0;     // s
    double dt = 0.001;             // s, the loop period (1 kHz)
    bool observer_enabled = true;  // false: d2-hat stays zero (plain eq. 19 without the observer)
};

struct AttitudeLoopInput {
    Mat3 rotation = Mat3::Identity();                  // R: system body -> inertial (eq. 3)
    Vec3 angular_velocity = Vec3::Zero();              // Omega, system body frame, rad/s
    Mat3 rotation_desired = Mat3::Identity();          // R_d (eq. 15)
    Vec3 angular_velocity_desired = Vec3::Zero();      // Omega_d, in the DESIRED body frame, rad/s
    Vec3 angular_acceleration_desired = Vec3::Zero();  // Omega_d-dot, desired body frame, rad/s^2
    // The torque that actually acted on the body over the last period (what
    // allocation and the mixers achieved after saturation), system body frame,
    // N m. eq. 16 needs the real input, not the demand, or saturation would be
    // mistaken for a disturbance.
    Vec3 applied_torque = Vec3::Zero();
};

struct AttitudeLoopOutput {
    Vec3 torque = Vec3::Zero();  // tau of eq. 19, system body frame, N m
    Vec3 rotation_error =
        Vec3::Zero();  // e_R = (R_d^T R - R^T R_d)^vee (no 1/2: ||e_R|| = 2 sin Theta)
    Vec3 rate_error = Vec3::Zero();            // E_Omega = Omega - R^T R_d Omega_d, rad/s
    Vec3 disturbance_estimate = Vec3::Zero();  // d2-hat: estimate of J^-1 d2, rad/s^2
    Vec3 disturbance_torque = Vec3::Zero();    // J d2-hat: the same as a torque, N m
    double attitude_error_angle = 0.0;         // Theta of eq. C.5, angle of R^T R_d, rad in [0, pi]
    bool fault = false;                        // non-finite input or invalid params: output held
};

// The exact zero-order-hold discretisation of eq. 16 for one Gamma (see .cpp):
// [Omega-hat; d2-hat]_k = phi [Omega-hat; d2-hat]_{k-1} + psi_omega Omega_k + psi_a a_k.
struct ObserverDiscretisation {
    double phi[2][2] = {{1.0, 0.0}, {0.0, 1.0}};
    double psi_omega[2] = {0.0, 0.0};
    double psi_a[2] = {0.0, 0.0};
};
ObserverDiscretisation observerDiscretisation(double gamma, double dt) noexcept;

// The loop's parameters with what is derived from them (J^-1 and the exact
// discretisation of eq. 16), built off the real-time thread and handed to
// AttitudeLoop::setGains() whole.
struct AttitudeLoopGains {
    AttitudeLoopParams params;
    Mat3 inertia_inverse = Mat3::Identity();
    bool valid = false;                       // see AttitudeLoop::paramsValid()
    ObserverDiscretisation observer;          // at params.gamma
    ObserverDiscretisation takeoff_observer;  // at params.takeoff_gamma
    long takeoff_ticks = 0;                   // takeoff_time in ticks (0: no take-off observer)
    long takeoff_ground_ticks = 0;            // kMaxTakeoffObserverTime in ticks (0: off)

    AttitudeLoopGains() = default;
    explicit AttitudeLoopGains(const AttitudeLoopParams& params);
};

class AttitudeLoop {
  public:
    explicit AttitudeLoop(const AttitudeLoopParams& params);

    // New gains from the next step(); the observer's state is kept.
    void setGains(const AttitudeLoopGains& gains) noexcept { gains_ = gains; }

    // Observer state: Omega-hat = angular_velocity, d2-hat = 0; output
    // cleared; the take-off observer's window opened (until lift-off, at
    // most kMaxTakeoffObserverTime).
    void reset(const Vec3& angular_velocity) noexcept;
    // The team left the ground: the take-off observer's window now ends
    // params.takeoff_time from the next step (it reopens if it had closed).
    void liftedOff() noexcept { takeoff_ticks_left_ = gains_.takeoff_ticks; }
    // True while eq. 16 runs with params.takeoff_gamma.
    bool takeoffObserverActive() const noexcept {
        return takeoff_ticks_left_ > 0 && gains_.takeoff_ticks > 0;
    }

    AttitudeLoopOutput step(const AttitudeLoopInput& in) noexcept;

    const AttitudeLoopParams& params() const noexcept { return gains_.params; }
    // False when the inertia is not symmetric positive definite or a gain is
    // negative / non-finite; step() then only ever returns a faulted zero torque.
    bool paramsValid() const noexcept { return gains_.valid; }

  private:
    AttitudeLoopGains gains_;  // exact zero-order-hold discretisation of eq. 16 (see .cpp)
    Vec3 omega_hat_ = Vec3::Zero();
    Vec3 d2_hat_ = Vec3::Zero();
    long takeoff_ticks_left_ = 0;  // steps left with the take-off observer
    AttitudeLoopOutput last_{};
};

// Theorem 8: the open interval of mu for which 0 < mu < sqrt(k_R lambda_min(J)/2)
// and the matrix of eq. 20 (= W_2 of eq. C.12) is positive definite.
struct MuInterval {
    double low = 0.0;
    double high = 0.0;
    bool valid = false;             // gains positive, J symmetric positive definite
    double high_determinant = 0.0;  // bound from det(eq. 20) > 0
    double high_lyapunov = 0.0;     // sqrt(k_R lambda_min(J) / 2), from W_0 of eq. C.8
};

MuInterval attitudeMuInterval(double k_r, double k_omega, const Mat3& inertia) noexcept;

}  // namespace rigidlift::control
