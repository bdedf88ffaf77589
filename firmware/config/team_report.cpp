#include "firmware/config/team_report.hpp"

#include <cmath>
#include <string>

#include "control/allocation.hpp"
#include "control/attitude_loop.hpp"
#include "control/stability.hpp"
#include "control/team_model.hpp"
#include "firmware/config/hover_check.hpp"

namespace rigidlift::firmware {
namespace {

template <typename Derived>
nlohmann::json rows(const Eigen::MatrixBase<Derived>& m) {
    nlohmann::json out = nlohmann::json::array();
    for (int r = 0; r < m.rows(); ++r) {
        nlohmann::json row = nlohmann::json::array();
        for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
        out.push_back(row);
    }
    return out;
}

template <typename Derived>
nlohmann::json flat(const Eigen::MatrixBase<Derived>& v) {
    nlohmann::json out = nlohmann::json::array();
    for (int k = 0; k < v.size(); ++k) out.push_back(v(k));
    return out;
}

// Which board keys each report value is derived from, for the message.
struct ReportSource {
    const char* report_key;
    const char* board_keys;
};
constexpr ReportSource kReportSources[] = {
    {"mass", "payload.mass, airframe.mass"},
    {"com", "payload.center, vehicle positions"},
    {"inertia", "payload.inertia, airframe.inertia, vehicle positions"},
    {"effectiveness", "vehicle positions and attitudes"},
    {"gram_det", "vehicleK.weight"},
    {"allocation", "control.delta, control.epsilon, vehicleK.weight"},
    {"hover_u", "control.delta, control.epsilon, vehicleK.weight"},
    {"lift_margin", "airframe.max_thrust"},
    {"hover_unallocated", "vehicle positions and attitudes, airframe.max_thrust, vehicleK.weight"},
    {"position_poles", "control.kp, control.ki, control.kd"},
    {"position_time_constant_s", "control.kp, control.ki, control.kd"},
    {"eso_time_constant_s", "control.w0"},
    {"attitude_time_constant_s", "control.k_r, control.k_omega, control.attitude_axis_scale"},
    {"disturbance_observer_time_constant_s", "control.gamma"},
    {"attitude_mu_range", "control.k_r, control.k_omega, control.attitude_axis_scale"},
};

// The path of the first non-finite number under `j` ("" when none).
bool findNonFinite(const nlohmann::json& j, std::string& path) {
    if (j.is_number_float()) return !std::isfinite(j.get<double>());
    if (j.is_array()) {
        for (std::size_t k = 0; k < j.size(); ++k) {
            std::string inner;
            if (findNonFinite(j[k], inner)) {
                path = "[" + std::to_string(k) + "]" + inner;
                return true;
            }
        }
    }
    return false;
}

}  // namespace

std::string nonFiniteReportValue(const nlohmann::json& report) {
    for (const auto& [key, value] : report.items()) {
        std::string path;
        if (!findNonFinite(value, path)) continue;
        std::string message = key + path + " is not finite";
        for (const ReportSource& s : kReportSources) {
            if (key == s.report_key)
                message += std::string(" (it comes from ") + s.board_keys + ")";
        }
        return message;
    }
    return "";
}

nlohmann::json teamReport(const BoardConfig& config) {
    using namespace control;
    const TeamModel model = buildTeamModel(config.team);
    const Allocation alloc = computeAllocation(model.effectiveness, allocationWeights(config),
                                               model.vehicle_count, config.allocation);
    const int m = kInputsPerVehicle * model.vehicle_count;

    Wrench hover = Wrench::Zero();
    hover(2) = model.mass * config.team.gravity;
    InputVector u;
    allocate(alloc, hover, u);

    nlohmann::json axes = nlohmann::json::array();
    const unsigned mask = directForceAxes(alloc);
    const char* names[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
        if (mask & (1u << k)) axes.push_back(names[k]);
    }

    nlohmann::json j;
    j["name"] = config.name;
    j["vehicles"] = model.vehicle_count;
    j["mass"] = model.mass;
    j["com"] = flat(model.com_design);
    j["inertia"] = rows(model.inertia);
    j["effectiveness"] = rows(model.effectiveness.leftCols(m));
    j["gram_det"] = alloc.gram_det;
    j["gram_rank"] = alloc.gram_rank;
    j["allocation_mode"] = alloc.mode == AllocationMode::kExact ? "exact" : "damped";
    j["allocation"] = rows(alloc.matrix.topRows(m));
    j["hover_u"] = flat(u.head(m));
    j["lift_margin"] = liftMargin(config.team, model);
    // Section 2's lift check is not enough for tilted vehicles (hover_check.hpp).
    const HoverCheck hover_check = checkHover(config);
    j["hover_feasible"] = hover_check.feasible;
    j["hover_unallocated"] = flat(hover_check.unallocated);
    if (!hover_check.feasible) j["hover_problem"] = hoverProblem(hover_check);
    j["direct_force_axes"] = axes;

    // Theorem 4: the position error is bounded when eq. 14's poles are all in
    // the left half-plane; how fast it settles is set by the slowest one.
    const ControlGains& g = config.gains;
    const auto poles = positionPoles(g.kp, g.ki, g.kd, model.mass);
    nlohmann::json position_poles = nlohmann::json::array();
    bool stable = true;
    for (const AxisPoles& axis : poles) {
        nlohmann::json list = nlohmann::json::array();
        for (const auto& p : axis) {
            list.push_back({p.real(), p.imag()});
            stable = stable && p.real() < 0.0;
        }
        position_poles.push_back(list);
    }
    j["position_poles"] = position_poles;
    j["position_stable"] = stable;
    j["position_time_constant_s"] = slowestTimeConstant(poles);
    j["eso_time_constant_s"] = 1.0 / g.w0;  // eq. 12: triple pole at -w0
    const auto attitude =
        attitudeLinearPoles(g.k_r, g.k_omega, model.inertia, g.attitude_axis_scale);
    j["attitude_time_constant_s"] = slowestTimeConstant(attitude);
    j["disturbance_observer_time_constant_s"] = 1.0 / g.gamma;  // eqs. 17-18: double pole at -Gamma
    // Theorem 8: exponential stability (almost global) for mu in this open
    // interval; its width tells how much margin the gains leave.
    // Theorem 8 is proved for scalar k_R and k_Omega: with a non-uniform
    // control.attitude_axis_scale it certifies nothing, and no interval is shown.
    const control::Vec3& scale = g.attitude_axis_scale;
    if (scale.maxCoeff() != scale.minCoeff()) {
        j["attitude_mu_range"] = nullptr;
        j["attitude_mu_bound"] =
            "none: control.attitude_axis_scale is not uniform (Theorem 8 is for scalar gains)";
    } else {
        const MuInterval mu =
            attitudeMuInterval(scale.x() * g.k_r, scale.x() * g.k_omega, model.inertia);
        j["attitude_mu_range"] = {mu.low, mu.high};
        j["attitude_mu_bound"] =
            mu.high_determinant < mu.high_lyapunov ? "eq. 20 determinant" : "eq. C.8 (W_0)";
    }
    return j;
}

}  // namespace rigidlift::firmware
