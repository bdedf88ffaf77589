// The physical world of software-in-the-loop: the whole team (payload + n
// rigidly mounted quadrotors) as ONE rigid body (eqs. 1-4) with its TRUE
// parameters, 4n rotors each pushing at its own place, and the ground.
//
// Frames: world = the paper's inertial West-South-Up frame (z up). System body
// frame xyz: origin at the TRUE total CoM C, axes of the design frame; R maps
// it to the world (eq. 3). Vehicle body frame i: origin at that vehicle's CoM,
// x forward, y left, z up along the thrust; R_i maps it to xyz.
//
// The world never uses control/'s effectiveness matrix A or its allocation:
// it sums each rotor's force and torque itself, about the true CoM it computes
// itself (Appendix A), so a wrong model or allocation shows up in flight.
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include "control/math.hpp"
#include "control/team_model.hpp"
#include "hal/clock.hpp"
#include "hal/motors.hpp"

namespace rigidlift::hal::host {

using control::kMaxVehicles;
using control::Mat3;
using control::Vec3;

// Every default of the simulated world and its devices, by the name a
// scenario's [sim] table uses to override it. SI units throughout (the
// datasheet figures the defaults come from are quoted beside them).
struct SimParams {
    // Integration: one step() advances physics_step, split in physics_substeps.
    double physics_step = 0.001;  // s (1 kHz, the firmware's fast rate group)
    int physics_substeps = 1;     // e.g. 4 for 0.25 ms substeps

    // Rotors (per vehicle, PX4 quad-X; see RotorGeometry).
    double motor_time_constant = 0.02;     // s, first-order thrust lag
    double arm_length = 0.15;              // m, vehicle centre to each rotor hub
    double yaw_moment_per_thrust = 0.016;  // m, k: reaction torque / thrust
    double thrust_model_factor = 0.0;      // kf in [0, 1], PX4 THR_MDL_FAC (0 = linear)

    // Ground and crash detection.
    double crash_touchdown_speed = 3.0;  // m/s, touching down faster is a crash
    double crash_tilt = 0.8;             // rad, touching down more tilted is a crash
    // The ground under the team, tilted in the world: Ry(ground_pitch) Rx(ground_roll).
    // The team rests on it at the start and after each touch-down (its yaw
    // kept); level (0, 0) by default, as a motion-capture floor is to a few mrad.
    double ground_roll = 0.0;   // rad
    double ground_pitch = 0.0;  // rad

    // True parameters apart from the board file's nominal ones (trueTeam()).
    double mass_error = 0.02;       // relative: every mass and inertia 2 % above nominal
    double com_error = 0.003;       // m, true total CoM off the nominal one
    double mounting_error = 0.005;  // rad, each mounting roll/pitch/yaw off by +-this

    // Leader <-> follower datagram links.
    double follower_latency = 0.002;  // s
    double follower_jitter = 0.001;   // s, uniform +-jitter around the latency
    double follower_loss = 0.0;       // probability a datagram is lost

    // Ground station -> leader link (not among the defaults: a LAN hop).
    double ground_latency = 0.001;  // s
    double ground_jitter = 0.0005;  // s
    double ground_loss = 0.0;

    // Motion capture of the system's position and yaw.
    double mocap_rate = 100.0;             // Hz
    double mocap_latency = 0.005;          // s
    double mocap_position_noise = 0.0005;  // m, 1 sigma per axis
    double mocap_yaw_noise = 0.002;        // rad, 1 sigma

    // IMU (BMI160 typical figures).
    double gyro_noise_density = 0.007 * M_PI / 180.0;  // rad/s/sqrt(Hz) (0.007 deg/s/sqrt(Hz))
    double accel_noise_density = 180e-6 * 9.80665;     // m/s^2/sqrt(Hz) (180 micro-g/sqrt(Hz))
    double gyro_bias = 0.1 * M_PI / 180.0;             // rad/s per axis (0.1 deg/s), random sign

    // The ESC models: 1 keeps the last throttle when RawCommand stops (what
    // AM32's code does, on a reading of it), 0 stops after esc.command_timeout.
    double esc_hold_on_timeout = 0.0;
};

// A small deterministic random source owned by each simulated object: the
// standard-specified mt19937_64 engine and our own Box-Muller transform, so a
// seed gives bit-identical draws whatever the standard library's distributions do.
class SimRandom {
  public:
    explicit SimRandom(std::uint64_t seed) : engine_(seed) {}
    // Uniform in [0, 1) with 53 random bits.
    double uniform() noexcept { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
    // Standard normal (Box-Muller; both values of a pair are used).
    double normal() noexcept;

  private:
    std::mt19937_64 engine_;
    double spare_ = 0.0;
    bool has_spare_ = false;
};

// Where one vehicle's four rotors sit and how they turn, in its own body frame.
// Sign convention: spin = +1 when the rotor turns counter-clockwise seen from
// above (its angular velocity along +z_i), -1 clockwise. The drag on the blades
// pushes the airframe the other way, so the reaction torque is
//     tau_k = -spin_k * k * T_k * z_i.
// A CCW rotor therefore yaws the vehicle clockwise (negative about z up), as in
// PX4: to yaw left (positive about z up) speed up the CW rotors 3 and 4.
struct RotorGeometry {
    std::array<Vec3, kRotorsPerVehicle> positions{};  // hubs relative to the vehicle CoM, m
    std::array<double, kRotorsPerVehicle> spin{};     // +1 CCW, -1 CW (seen from above)
    double yaw_moment_per_thrust = 0.016;             // k, m
    double thrust_model_factor = 0.0;                 // kf in [0, 1]

    // PX4 quad-X in a z-up body frame (x forward, y left), rotors on the
    // diagonals at `arm_length` from the centre: 1 front-right CCW, 2 rear-left
    // CCW, 3 front-left CW, 4 rear-right CW.
    static RotorGeometry quadX(double arm_length, double yaw_moment_per_thrust,
                               double thrust_model_factor);
};

// Thrust of one rotor at normalised command c (clamped to [0, 1]; NaN gives 0):
// (max_thrust / 4) ((1 - kf) c + kf c^2), PX4's THR_MDL_FAC curve.
double rotorThrust(double command, double rotor_max_thrust, double thrust_model_factor) noexcept;

// The true physical description the world flies: the nominal one with the
// SimParams errors applied. Masses and inertias are scaled by 1 + mass_error;
// the payload CoM is moved so the TOTAL CoM moves com_error along
// com_direction (normalised; default x+y); each mounting is turned by
// Rz(+-e) Ry(+-e) Rx(+-e), e = mounting_error, signs drawn from `seed`.
control::TeamDescription trueTeam(const control::TeamDescription& nominal, const SimParams& params,
                                  std::uint64_t seed, Vec3 com_direction = Vec3(1.0, 1.0, 0.0));

// Mass properties of a team computed by the world itself (Appendix A: the
// parallel-axis sum about the total CoM), independently of control/.
struct MassProperties {
    double mass = 0.0;
    Vec3 com_design = Vec3::Zero();            // C in the design frame
    Mat3 inertia = Mat3::Zero();               // J about C, system axes
    std::array<Vec3, kMaxVehicles> offsets{};  // r_i: C -> vehicle i CoM, system axes
};
MassProperties massProperties(const control::TeamDescription& team);

// The IMU-relevant truth at one vehicle, in that vehicle's body frame.
struct ImuTruth {
    Vec3 gyro = Vec3::Zero();   // omega_i = R_i^T Omega, rad/s
    Vec3 accel = Vec3::Zero();  // specific force, m/s^2
};

struct Touchdown {
    double time = 0.0;            // s, world time of the touch-down
    double vertical_speed = 0.0;  // m/s, downward speed just before it (>= 0)
    double tilt = 0.0;            // rad, angle of the system z axis from world z
};

enum class CrashReason { kNone, kHardLanding, kTiltedLanding, kFlipped, kNonFinite };
const char* crashReasonName(CrashReason reason) noexcept;

class World {
  public:
    // The team starts resting on the ground, its CoM at `start_position` (which
    // also fixes the ground height: the CoM never goes below start z), with yaw
    // `start_yaw`, level or on the ground's tilt (ground_roll, ground_pitch). Every vehicle gets
    // the quad-X geometry of `params`.
    World(const control::TeamDescription& true_team, const SimParams& params,
          const Vec3& start_position, double start_yaw);

    // Configuration (before flight): one vehicle's rotor layout.
    void setRotorGeometry(int vehicle, const RotorGeometry& geometry) noexcept;

    // Normalised commands in [0, 1] for vehicle `vehicle` (0-based, file order).
    // Disarmed rotors aim at zero thrust through the motor lag (a spin-down);
    // kill() zeroes the thrust at once.
    void setRotorCommands(int vehicle, const RotorCommands& commands, bool armed) noexcept;
    // One rotor alone (an ESC model driving its rotor), same rules.
    void setRotorCommand(int vehicle, int rotor, double command, bool armed) noexcept;
    void kill(int vehicle) noexcept;
    // A rotor that delivers only `scale` (in [0, 1]) of the thrust its command
    // asks for (a chipped propeller, a weak motor): its thrust and with it its
    // reaction torque, through the same motor lag. Held until changed; 1 is
    // the healthy rotor. The ESC behind it knows nothing of it.
    void setRotorThrustScale(int vehicle, int rotor, double scale) noexcept;
    double rotorThrustScale(int vehicle, int rotor) const noexcept {
        return thrust_scale_[vehicle][rotor];
    }

    // External disturbance held until changed: force in the world frame (N),
    // torque in the system body frame (N m, about C).
    void setDisturbance(const Vec3& force_world, const Vec3& torque_body) noexcept;

    // Scenario and test hooks. setState puts the team in the air with this
    // state, or resting on the ground (yaw kept) when position.z is at
    // or below the ground height. settleMotors ends every motor lag at once.
    void setState(const Vec3& position, const Vec3& velocity, const Mat3& rotation,
                  const Vec3& omega) noexcept;
    void settleMotors() noexcept;

    // Advances one physics_step (physics_substeps substeps). No allocation.
    void step() noexcept;

    // State (eqs. 1-4): C position and velocity in the world, R, Omega in body.
    double time() const noexcept { return time_; }
    const Vec3& position() const noexcept { return position_; }
    const Vec3& velocity() const noexcept { return velocity_; }
    const Mat3& rotation() const noexcept { return rotation_; }
    const Vec3& angularVelocity() const noexcept { return omega_; }
    const Vec3& acceleration() const noexcept { return accel_; }             // a_C, world
    const Vec3& angularAcceleration() const noexcept { return omega_dot_; }  // body
    double yaw() const noexcept;   // ZYX yaw of R (eq. 21)
    double tilt() const noexcept;  // angle between system z and world z, rad

    bool onGround() const noexcept { return on_ground_; }
    bool crashed() const noexcept { return crash_ != CrashReason::kNone; }
    CrashReason crashReason() const noexcept { return crash_; }
    int touchdownCount() const noexcept { return touchdowns_; }
    const Touchdown& lastTouchdown() const noexcept { return last_touchdown_; }

    // Rotor k (0..3) of vehicle i: current (lagged) thrust, N.
    double rotorThrustState(int vehicle, int rotor) const noexcept {
        return thrust_[vehicle][rotor];
    }
    // The body-frame force and torque (about the true CoM) of the rotors now.
    void rotorWrench(Vec3& force_body, Vec3& torque_body) const noexcept;

    // True IMU quantities at vehicle i's CoM (where its IMU is taken to sit).
    ImuTruth imuTruth(int vehicle) const noexcept;

    int vehicleCount() const noexcept { return n_; }
    const MassProperties& mass() const noexcept { return props_; }
    const Mat3& mounting(int vehicle) const noexcept { return mounting_[vehicle]; }
    const SimParams& params() const noexcept { return params_; }

  private:
    void precomputeRotor(int vehicle) noexcept;
    // Resting on the ground: its tilt with `yaw` about the world z axis.
    void restOnGround(double yaw) noexcept;
    void substep(double h) noexcept;
    void updateDerivatives() noexcept;
    void checkState() noexcept;

    SimParams params_;
    int n_ = 0;
    double gravity_ = 9.81;
    double rotor_max_thrust_ = 0.0;
    MassProperties props_;
    Mat3 inertia_inv_ = Mat3::Identity();
    std::array<Mat3, kMaxVehicles> mounting_{};  // R_i (true)
    std::array<RotorGeometry, kMaxVehicles> geometry_{};
    // Per rotor, per unit thrust: force direction and torque about C, body axes.
    std::array<std::array<Vec3, kRotorsPerVehicle>, kMaxVehicles> unit_force_{};
    std::array<std::array<Vec3, kRotorsPerVehicle>, kMaxVehicles> unit_torque_{};
    std::array<std::array<double, kRotorsPerVehicle>, kMaxVehicles> thrust_{};
    std::array<std::array<double, kRotorsPerVehicle>, kMaxVehicles> thrust_target_{};
    // What the command asks for, before the rotor's thrust scale.
    std::array<std::array<double, kRotorsPerVehicle>, kMaxVehicles> thrust_asked_{};
    std::array<std::array<double, kRotorsPerVehicle>, kMaxVehicles> thrust_scale_{};

    Vec3 disturbance_force_ = Vec3::Zero();
    Vec3 disturbance_torque_ = Vec3::Zero();

    std::int64_t steps_ = 0;  // time is steps_ * physics_step: no summed round-off
    double time_ = 0.0;
    Vec3 position_ = Vec3::Zero();
    Vec3 velocity_ = Vec3::Zero();
    Eigen::Quaterniond attitude_ = Eigen::Quaterniond::Identity();
    Mat3 rotation_ = Mat3::Identity();  // cached attitude_.toRotationMatrix()
    Vec3 omega_ = Vec3::Zero();
    Vec3 accel_ = Vec3::Zero();
    Vec3 omega_dot_ = Vec3::Zero();

    bool on_ground_ = true;
    double ground_height_ = 0.0;
    Eigen::Quaterniond ground_tilt_ = Eigen::Quaterniond::Identity();  // world-fixed
    CrashReason crash_ = CrashReason::kNone;
    int touchdowns_ = 0;
    Touchdown last_touchdown_{};
};

}  // namespace rigidlift::hal::host
