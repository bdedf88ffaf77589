// Reference shaping (issue 10): the position loop's reference made smooth when
// the ground station's is not.
//
// A piecewise-linear reference steps its velocity: eq. 13's K_d term then steps
// f_d, eq. 15 asks for a tilt the attitude loop needs a second to reach, and in
// between f = R^T f_d (Section 3.2) demands the missing force as body-lateral
// force. A rolled pair makes that by differential thrust whose roll moment the
// vehicles' own torques must cancel, far beyond their authority
// (docs/robustness.md). The shaper follows the input with its derivatives fed
// forward,
//     j_s = j + 3 w (a - a_s) + 3 w^2 (v - v_s) + w^3 (p - p_s),
// so the error e = p_s - p obeys e''' + 3 w e'' + 3 w^2 e' + w^3 e = 0 (a triple
// pole at -w, critically damped): a smooth reference with consistent
// derivatives (minjerk) passes unchanged, and a velocity step becomes a
// transient that decays at w instead of an impulse of acceleration.
// Yaw passes through. bandwidth = 0 turns it off (the paper's reference).
#pragma once

#include "control/trajectory.hpp"

namespace rigidlift::control {

struct ReferenceShaperParams {
    double bandwidth = 0.0;  // w, 1/s; 0: off
    double dt = 0.01;        // s, the position loop's period
};

class ReferenceShaper {
  public:
    explicit ReferenceShaper(const ReferenceShaperParams& params) noexcept : params_(params) {}
    bool enabled() const noexcept { return params_.bandwidth > 0.0; }
    // Start on `reference` exactly (take-off: no transient).
    void reset(const ReferenceSample& reference) noexcept;
    // New bandwidth from the next step(); the shaped state is kept.
    void setParams(const ReferenceShaperParams& params) noexcept { params_ = params; }
    ReferenceSample step(const ReferenceSample& reference) noexcept;

  private:
    ReferenceShaperParams params_;
    ReferenceSample state_{};
    bool started_ = false;
};

}  // namespace rigidlift::control
