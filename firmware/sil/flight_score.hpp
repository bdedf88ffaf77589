// The figures of one flight (summary.json), accumulated row by row from the
// logged state, so that the lockstep run and the live SIL's merged log mean
// the same thing by construction: one row every 10 ms, the tracking error
// e = p_C (truth) - p_d (the ground station's reference), RMS and max of |e|
// per axis from the scenario's first setpoint on, the tilt of the system z
// axis, the fraction of rows with any mixer saturated, and the time airborne:
// the rows whose true CoM is above the ground (the world's ground height is
// the start z; the CoM rests exactly there), each counting the time since the
// row before it.
#pragma once

#include <string>

#include "control/math.hpp"
#include "firmware/modes.hpp"
#include "firmware/sil/scenario.hpp"

namespace rigidlift::firmware::sil {

struct SimSummary {
    bool completed = false;
    bool crashed = false;
    std::string crash_reason;
    // Not crashed, but the scenario asked for a flight the team never flew
    // (see FlightScore::finish); such a run is not completed either.
    bool failed = false;
    std::string failed_reason;
    double sim_time_s = 0.0;
    double wall_time_s = 0.0;
    control::Vec3 rms_error = control::Vec3::Zero();    // m, from the first setpoint's time on
    control::Vec3 max_error = control::Vec3::Zero();    // m, same window
    control::Vec3 final_error = control::Vec3::Zero();  // m, absolute, last row
    double max_tilt_rad = 0.0;
    double saturated_fraction = 0.0;  // of logged rows with any mixer saturated
    double airborne_time_s = 0.0;     // the true team off the ground
    int rows = 0;
};

// Beyond this tracking error the run is declared diverged.
inline constexpr double kDivergedError = 5.0;
inline constexpr const char* kDivergedReason = "diverged: tracking error above 5 m or not finite";

// The scenario asks for a flight: the operator takes off by itself
// (auto_takeoff) or a takeoff event does.
bool scenarioAsksForFlight(const Scenario& scenario) noexcept;

class FlightScore {
  public:
    explicit FlightScore(const Scenario& scenario) noexcept;

    // One logged row at time t: the true C position, the reference, the true
    // tilt (rad), whether any vehicle's mixer saturated and the leader's mode.
    void add(double t, const control::Vec3& position, const control::Vec3& reference, double tilt,
             bool any_saturated, Mode leader_mode) noexcept;
    // The error left the 5 m bound or stopped being finite (the run stops there).
    bool diverged() const noexcept { return diverged_; }
    // Fills the error, tilt, saturation, airborne and row figures of `out`;
    // `final_error` is |e| at the end of the run. Call it once `out.crashed`
    // and `out.completed` are set: when the scenario asks for a flight and the
    // run did not crash but the leader never reached flying mode or the true
    // team never left the ground, it sets `failed` with the reason and clears
    // `completed`.
    void finish(const control::Vec3& final_error, SimSummary& out) const;

  private:
    double first_setpoint_t_;
    double ground_z_;
    bool asks_for_flight_;
    control::Vec3 sum_sq_ = control::Vec3::Zero();
    control::Vec3 max_err_ = control::Vec3::Zero();
    int window_rows_ = 0;
    int rows_ = 0;
    int saturated_rows_ = 0;
    double max_tilt_ = 0.0;
    double last_t_ = 0.0;
    double airborne_time_ = 0.0;
    bool reached_flying_ = false;
    bool diverged_ = false;
};

}  // namespace rigidlift::firmware::sil
