#include "firmware/sil/flight_score.hpp"

#include <algorithm>

namespace rigidlift::firmware::sil {

void FlightScore::add(double t, const control::Vec3& position, const control::Vec3& reference,
                      double tilt, bool any_saturated) noexcept {
    const control::Vec3 error = position - reference;
    if (!error.allFinite() || error.norm() > kDivergedError) diverged_ = true;
    if (t >= first_setpoint_t_) {
        sum_sq_ += error.cwiseProduct(error);
        max_err_ = max_err_.cwiseMax(error.cwiseAbs());
        ++window_rows_;
    }
    max_tilt_ = std::max(max_tilt_, tilt);
    saturated_rows_ += any_saturated ? 1 : 0;
    ++rows_;
}

void FlightScore::finish(const control::Vec3& final_error, SimSummary& out) const noexcept {
    if (window_rows_ > 0) out.rms_error = (sum_sq_ / window_rows_).cwiseSqrt();
    out.max_error = max_err_;
    out.final_error = final_error;
    out.max_tilt_rad = max_tilt_;
    out.saturated_fraction = rows_ > 0 ? static_cast<double>(saturated_rows_) / rows_ : 0.0;
    out.rows = rows_;
}

}  // namespace rigidlift::firmware::sil
