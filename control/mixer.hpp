// Per-vehicle mixer: u_i = [f_i, tau_i] (vehicle body frame, eq. 5-6) to four
// rotor thrusts and normalised motor commands for an X quadrotor, with
// saturation priority thrust > roll/pitch > yaw.
//
// Vehicle body frame: z up along the thrust (z_bi of eq. 6), x forward, y left.
// A rotor at angle a (from +x towards +y, seen from above) sits at
// L [cos a, sin a, 0]; its thrust T gives torque r x (T z) = T L [sin a, -cos a, 0]
// and a reaction torque -spin k T about z (a rotor spinning counter-clockwise
// seen from above, spin = +1, turns the body clockwise).
#pragma once

#include <array>
#include <numbers>

#include "control/math.hpp"

namespace rigidlift::control {

inline constexpr int kRotors = 4;

struct MixerParams {
    double max_thrust = 26.0;              // N, total of the four rotors; each rotor max_thrust / 4
    double arm_length = 0.17;              // m, centre to rotor
    double yaw_moment_per_thrust = 0.016;  // m: rotor reaction torque = k * thrust
    double thrust_model_factor = 0.0;  // PX4's k in [0, 1]: T = (max_thrust/4)((1 - k) c + k c^2)
    // PX4 quad-X order: 1 front-right CCW, 2 rear-left CCW, 3 front-left CW, 4 rear-right CW.
    std::array<double, kRotors> rotor_angle = {-std::numbers::pi / 4, 3 * std::numbers::pi / 4,
                                               std::numbers::pi / 4, -3 * std::numbers::pi / 4};
    std::array<int, kRotors> rotor_spin = {+1, +1, -1, -1};  // +1 CCW seen from above, -1 CW
    // When the exact inverse M^-1 u_i lies within [0, max_thrust / 4], use it
    // as is. The bounded allocator sends u_i = M T_i with T_i within bounds, and
    // this makes every mixer reproduce T_i; the sequential priority below could
    // otherwise scale roll/pitch before yaw brings a rotor back inside. Off for
    // the paper's allocator, whose mixers stay as they were.
    bool exact_when_feasible = false;
};

struct MixerInput {
    Vec4 u = Vec4::Zero();  // [f_i (N), tau_i (N m)] in the vehicle body frame
};

struct MixerOutput {
    Vec4 thrust = Vec4::Zero();       // per rotor, N, in [0, max_thrust / 4]
    Vec4 command = Vec4::Zero();      // per rotor, normalised c in [0, 1]
    Vec4 achieved = Vec4::Zero();     // the u_i the thrusts produce
    Vec4 unallocated = Vec4::Zero();  // u_i demanded - achieved (for anti-windup)
    double roll_pitch_scale = 1.0;    // fraction of the roll/pitch demand kept, [0, 1]
    double yaw_scale = 1.0;           // fraction of the yaw demand kept, [0, 1]
    bool thrust_saturated = false;    // f_i outside [0, feasible max]
    bool roll_pitch_saturated = false;
    bool yaw_saturated = false;
    bool saturated = false;  // any of the three
    bool fault = false;      // non-finite input or invalid params: output held
};

class Mixer {
  public:
    explicit Mixer(const MixerParams& params);
    void reset() noexcept { last_ = MixerOutput{}; }
    MixerOutput step(const MixerInput& in) noexcept;

    // False when a parameter is out of range or the layout cannot produce all
    // four axes; step() then only returns a faulted zero output.
    bool paramsValid() const noexcept { return valid_; }
    // Rows f, tau_x, tau_y, tau_z; one column per rotor: u = effectiveness * thrust.
    const Eigen::Matrix4d& effectiveness() const noexcept { return effectiveness_; }
    // The inverse of the thrust model: c for a rotor thrust in N.
    double commandFromThrust(double thrust) const noexcept;

  private:
    MixerParams params_;
    bool valid_ = false;
    double rotor_max_ = 0.0;       // N
    double collective_max_ = 0.0;  // largest f_i every rotor can carry with zero torque
    Eigen::Matrix4d effectiveness_ = Eigen::Matrix4d::Zero();
    Eigen::Matrix4d inverse_ = Eigen::Matrix4d::Zero();
    MixerOutput last_{};
};

}  // namespace rigidlift::control
