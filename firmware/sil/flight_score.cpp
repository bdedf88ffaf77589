#include "firmware/sil/flight_score.hpp"

#include <algorithm>

namespace rigidlift::firmware::sil {

bool scenarioAsksForFlight(const Scenario& scenario) noexcept {
    if (scenario.auto_takeoff) return true;
    return std::any_of(scenario.events.begin(), scenario.events.end(),
                       [](const ScenarioEvent& e) { return e.kind == EventKind::kTakeoff; });
}

FlightScore::FlightScore(const Scenario& scenario) noexcept
    : first_setpoint_t_(scenario.setpoints.empty() ? 0.0 : scenario.setpoints.front().t),
      ground_z_(scenario.start_position.z()),
      asks_for_flight_(scenarioAsksForFlight(scenario)) {}

void FlightScore::add(double t, const control::Vec3& position, const control::Vec3& reference,
                      double tilt, bool any_saturated, Mode leader_mode) noexcept {
    const control::Vec3 error = position - reference;
    if (!error.allFinite() || error.norm() > kDivergedError) diverged_ = true;
    if (t >= first_setpoint_t_) {
        sum_sq_ += error.cwiseProduct(error);
        max_err_ = max_err_.cwiseMax(error.cwiseAbs());
        ++window_rows_;
    }
    max_tilt_ = std::max(max_tilt_, tilt);
    saturated_rows_ += any_saturated ? 1 : 0;
    if (position.z() > ground_z_) airborne_time_ += std::max(0.0, t - last_t_);
    last_t_ = t;
    reached_flying_ = reached_flying_ || leader_mode == Mode::kFlying;
    ++rows_;
}

void FlightScore::finish(const control::Vec3& final_error, SimSummary& out) const {
    if (window_rows_ > 0) out.rms_error = (sum_sq_ / window_rows_).cwiseSqrt();
    out.max_error = max_err_;
    out.final_error = final_error;
    out.max_tilt_rad = max_tilt_;
    out.saturated_fraction = rows_ > 0 ? static_cast<double>(saturated_rows_) / rows_ : 0.0;
    out.airborne_time_s = airborne_time_;
    out.rows = rows_;
    if (out.crashed || !asks_for_flight_) return;
    const bool took_off = airborne_time_ > 0.0;
    if (took_off && reached_flying_) return;
    out.failed = true;
    out.completed = false;
    out.failed_reason = !took_off && !reached_flying_ ? "never took off: never reached flying mode"
                        : !took_off ? "never took off: flying mode, but never left the ground"
                                    : "never reached flying mode (airborne without it)";
}

}  // namespace rigidlift::firmware::sil
