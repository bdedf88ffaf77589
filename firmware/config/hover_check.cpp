#include "firmware/config/hover_check.hpp"

#include <cmath>
#include <cstdio>
#include <memory>

#include "control/bounded_allocation.hpp"
#include "control/mixer.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/role_params.hpp"

namespace rigidlift::firmware {
namespace {

constexpr double kForceTolerance = 1e-3;   // of m g
constexpr double kTorqueTolerance = 1e-3;  // N m

// The allocator is warm-started: a few calls from the cold start let the
// active set settle (each call is bounded by its own iteration limit).
constexpr int kSolves = 8;

std::string number(double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.3g", v);
    return buffer;
}

}  // namespace

HoverCheck checkHover(const BoardConfig& config) {
    const control::TeamControllerParams p = makeTeamControllerParams(config);
    const control::Mat4 rotor = control::Mixer(makeMixerParams(config)).effectiveness();
    const auto allocator = std::make_unique<control::BoundedAllocator>(
        p.model.effectiveness, p.weights, p.allocation, rotor, p.bounded);
    HoverCheck check;
    check.min_rotor_thrust = p.bounded.min_rotor_thrust;
    check.max_rotor_thrust = p.bounded.max_rotor_thrust;
    control::Wrench hover = control::Wrench::Zero();
    const double weight = p.model.mass * config.team.gravity;
    hover(2) = weight;
    check.weight = weight;
    for (int k = 0; k < kSolves; ++k) check.unallocated = allocator->allocate(hover).unallocated;
    check.feasible = check.unallocated.allFinite() &&
                     check.unallocated.head<3>().norm() <= kForceTolerance * weight &&
                     check.unallocated.tail<3>().norm() <= kTorqueTolerance;
    return check;
}

std::string hoverProblem(const HoverCheck& check) {
    if (check.feasible) return "";
    static const char* const kAxes[6] = {"body-x force", "body-y force", "body-z force",
                                         "roll torque",  "pitch torque", "yaw torque"};
    static const char* const kUnits[6] = {"N", "N", "N", "N m", "N m", "N m"};
    std::string lacks;
    for (int k = 0; k < 6; ++k) {
        const double tolerance = k < 3 ? kForceTolerance * check.weight : kTorqueTolerance;
        if (!(std::abs(check.unallocated(k)) <= tolerance)) {
            if (!lacks.empty()) lacks += ", ";
            lacks += std::string(kAxes[k]) + " " + number(check.unallocated(k)) + " " + kUnits[k];
        }
    }
    return "the team cannot hover level within its rotor limits [" +
           number(check.min_rotor_thrust) + ", " + number(check.max_rotor_thrust) +
           "] N: the best allocation leaves " + lacks +
           " unallocated (it comes from the vehicles' attitudes and positions, "
           "airframe.max_thrust, control.min_rotor_thrust and the weights)";
}

void requireHover(const BoardConfig& config) {
    const std::string problem = hoverProblem(checkHover(config));
    if (!problem.empty()) throw ConfigError(config.file, "team", problem);
}

}  // namespace rigidlift::firmware
