// The reference the ground station streams: a list of setpoints, each reached
// at its time t from the previous one (or the start) by a step, a linear ramp
// or a minimum-jerk polynomial. Analytic derivatives up to jerk, because eq. 13
// needs r_d, its first and second derivatives and Omega_d needs the third.
#pragma once

#include <array>

#include "control/math.hpp"

namespace rigidlift::control {

enum class SetpointShape { kStep, kLinear, kMinJerk };

struct Setpoint {
    double t = 0.0;  // s, when the reference arrives here
    Vec3 position = Vec3::Zero();
    double yaw = 0.0;
    SetpointShape shape = SetpointShape::kMinJerk;
};

struct ReferenceSample {
    Vec3 position = Vec3::Zero();
    Vec3 velocity = Vec3::Zero();
    Vec3 acceleration = Vec3::Zero();
    Vec3 jerk = Vec3::Zero();
    double yaw = 0.0;
    double yaw_rate = 0.0;
};

inline constexpr int kMaxSetpoints = 64;

class Trajectory {
  public:
    // Starts at rest at `start_position`, `start_yaw` at t = 0.
    Trajectory(const Vec3& start_position, double start_yaw) noexcept;

    // Appends a setpoint; false when full or when t is not after the previous one.
    bool add(const Setpoint& setpoint) noexcept;
    int size() const noexcept { return count_; }

    // The reference at time t (s); holds the last setpoint after the end.
    // With a corner blend, every velocity corner is rounded (see setCornerBlend).
    ReferenceSample sample(double t) const noexcept;
    // The setpoints' own reference, never blended: what the user asked for.
    ReferenceSample sampleRaw(double t) const noexcept;

    // Corner blending with half-width T (s; 0: off, the setpoints exactly).
    // Each velocity jump dv at a setpoint's time is replaced by a
    // minimum-jerk change of velocity over [t_k - T, t_k + T], centred on the
    // corner: the ground station knows its plan, so it can start the turn
    // before the corner. Away from corners (|t - t_k| >= T) the reference is
    // the setpoints' exactly; at a corner it passes inside it by at most
    // (5/32) |dv| T, with acceleration at most (15/16) |dv| / T and a
    // continuous jerk of at most 1.44 |dv| / T^2 (docs/robustness.md).
    // Position steps are not blended.
    void setCornerBlend(double half_width) noexcept { corner_blend_ = half_width; }
    double cornerBlend() const noexcept { return corner_blend_; }

  private:
    Setpoint start_;
    std::array<Setpoint, kMaxSetpoints> setpoints_{};
    int count_ = 0;
    double corner_blend_ = 0.0;
};

}  // namespace rigidlift::control
