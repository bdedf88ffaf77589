#include "firmware/config/param_checks.hpp"

#include <cmath>
#include <cstdio>

#include "base/rates.hpp"
#include "control/stability.hpp"
#include "control/team_model.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/config/hover_check.hpp"

namespace rigidlift::firmware {
namespace {

std::string formatNumber(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", v);
    return text;
}

std::string formatPole(const std::complex<double>& p) {
    std::string s = formatNumber(p.real());
    if (p.imag() != 0.0)
        s += (p.imag() > 0 ? " + " : " - ") + formatNumber(std::abs(p.imag())) + "i";
    return s;
}

std::string keyName(const ParamSpec& spec) {
    return std::string(spec.table) + "." + spec.key;
}

}  // namespace

std::optional<ParamProblem> checkParamValue(const ParamSpec& spec, std::span<const double> value) {
    const int width = paramWidth(spec.shape);
    if (static_cast<int>(value.size()) != width) {
        return ParamProblem{keyName(spec), "takes " + std::to_string(width) + " value" +
                                               (width == 1 ? "" : "s") + " (got " +
                                               std::to_string(value.size()) + ")"};
    }
    for (int k = 0; k < width; ++k) {
        const std::string key =
            width == 1 ? keyName(spec) : keyName(spec) + "[" + std::to_string(k) + "]";
        if (!std::isfinite(value[k])) return ParamProblem{key, "must be finite"};
        if (!spec.range.contains(value[k]))
            return ParamProblem{key,
                                spec.range.describe() + " (got " + formatNumber(value[k]) + ")"};
    }
    return std::nullopt;
}

std::optional<ParamProblem> checkParameterSet(const BoardConfig& config) {
    const ControlGains& g = config.gains;
    for (int k = 0; k < 3; ++k) {
        if (g.accel_match[k] != 0.0 && g.accel_match[k] != 1.0)
            return ParamProblem{"control.accel_match", "must be 0 or 1 on each axis (got " +
                                                           formatNumber(g.accel_match[k]) + " on " +
                                                           "xyz"[k] + ")"};
    }
    if (g.eso_applied_force != 0.0 && g.eso_applied_force != 1.0)
        return ParamProblem{"control.eso_applied_force",
                            "must be 0 or 1 (got " + formatNumber(g.eso_applied_force) + ")"};
    if (g.min_rotor_thrust >= config.team.max_thrust / 4)
        return ParamProblem{"control.min_rotor_thrust",
                            "must be below airframe.max_thrust / 4 = " +
                                formatNumber(config.team.max_thrust / 4) + " N"};

    if (const double every = 1000.0 / config.log.attitude_rate; every != std::floor(every))
        return ParamProblem{"log.attitude_rate",
                            "must divide 1000 (a row every whole number of 1 kHz ticks; got " +
                                formatNumber(config.log.attitude_rate) + ")"};

    const control::TeamModel model = control::buildTeamModel(config.team);
    const auto poles = control::positionPoles(g.kp, g.ki, g.kd, model.mass);
    static const char* const kAxis[3] = {"x", "y", "z"};
    for (int axis = 0; axis < 3; ++axis) {
        for (const std::complex<double>& p : poles[axis]) {
            if (p.real() < 0.0) continue;
            const double kp = g.kp(axis), ki = g.ki(axis), kd = g.kd(axis);
            return ParamProblem{"control.kp/ki/kd",
                                std::string("eq. 14 is unstable on the ") + kAxis[axis] +
                                    " axis: pole at " + formatPole(p) +
                                    " 1/s (Theorem 4 needs every pole in Re < 0; Routh-Hurwitz: " +
                                    "Kd (Kp + Ki) > m Ki, here " + formatNumber(kd * (kp + ki)) +
                                    " <= " + formatNumber(model.mass * ki) +
                                    " with m = " + formatNumber(model.mass) + " kg)"};
        }
    }
    const auto sampled =
        control::sampledPositionPoles(g.kp, g.ki, g.kd, model.mass, 1.0 / base::kSlowRateHz);
    for (int axis = 0; axis < 3; ++axis) {
        for (const std::complex<double>& z : sampled[axis]) {
            if (std::abs(z) < 1.0) continue;
            return ParamProblem{
                "control.kp/ki/kd",
                std::string("the 100 Hz sampled position loop is unstable on the ") + kAxis[axis] +
                    " axis: pole at z = " + formatPole(z) + " (|z| = " + formatNumber(std::abs(z)) +
                    " >= 1; eq. 14 with a zero-order hold of 10 ms: gains this high are beyond "
                    "the loop's rate)"};
        }
    }
    for (const auto& axis :
         control::attitudeLinearPoles(g.k_r, g.k_omega, model.inertia, g.attitude_axis_scale)) {
        for (const std::complex<double>& p : axis) {
            if (p.real() < 0.0) continue;
            return ParamProblem{"control.k_r/k_omega/attitude_axis_scale",
                                "the linearised attitude loop (eq. C.2) has a pole at " +
                                    formatPole(p) + " 1/s (Theorem 8 needs Re < 0)"};
        }
    }
    const auto sampled_attitude = control::sampledAttitudePoles(
        g.k_r, g.k_omega, model.inertia, g.attitude_axis_scale, 1.0 / base::kFastRateHz);
    for (int axis = 0; axis < 3; ++axis) {
        for (const std::complex<double>& z : sampled_attitude[axis]) {
            if (std::abs(z) < 1.0) continue;
            return ParamProblem{
                "control.k_r/k_omega/attitude_axis_scale",
                "the 1 kHz sampled attitude loop is unstable about principal axis " +
                    std::to_string(axis + 1) + " (of the smallest moment first): pole at z = " +
                    formatPole(z) + " (|z| = " + formatNumber(std::abs(z)) +
                    " >= 1; eq. 19 with a zero-order hold of 1 ms: the rate loop k_Omega s / J "
                    "is beyond the loop's rate)"};
        }
    }
    // Last, as the dearest check (an allocator built on the heap): a saved or
    // tuned set whose rotor limits leave the team unable to hover level (on
    // the pair, t_min from about 2.8 N leaves more than the weight even at
    // t_min, and the team can no longer descend).
    if (const std::string hover = hoverProblem(checkHover(config)); !hover.empty())
        return ParamProblem{"control.min_rotor_thrust", hover};
    return std::nullopt;
}

}  // namespace rigidlift::firmware
