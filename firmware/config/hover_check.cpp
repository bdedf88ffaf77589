#include "firmware/config/hover_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "control/bounded_allocation.hpp"
#include "control/mixer.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/role_params.hpp"

namespace rigidlift::firmware {
namespace {

constexpr double kTolerance = 1e-3;  // of m g (force) and of m g x span (torque)

// The allocator is warm-started from its last active set: calls from the
// cold start until it reports convergence, each bounded by its own iteration
// limit. A hover that needs more than this is reported as unanswered.
constexpr int kMaxSolves = 64;

std::string number(double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.3g", v);
    return buffer;
}

double forceTolerance(const HoverCheck& c) {
    return kTolerance * c.weight;
}
double torqueTolerance(const HoverCheck& c) {
    return kTolerance * c.weight * c.span;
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
    check.weight = p.model.mass * config.team.gravity;
    // At least one airframe's arm: a team at its CoM (one vehicle) still has
    // its rotors' lever for a torque scale.
    check.span = config.rotors.arm_length;
    for (int i = 0; i < config.vehicle_count; ++i)
        check.span = std::max(
            check.span, (config.team.vehicles[i].position_design - p.model.com_design).norm());
    if (!allocator->valid()) {
        check.solver_problem =
            "the bounded allocator cannot be set up for this team (a singular "
            "mixer or allocation: airframe.rotor_azimuth, rotor_spin, "
            "arm_length)";
        return check;
    }
    control::Wrench hover = control::Wrench::Zero();
    hover(2) = check.weight;
    bool converged = false;
    for (int k = 0; k < kMaxSolves && !converged; ++k) {
        const control::BoundedAllocationOutput& a = allocator->allocate(hover);
        if (a.fault) {
            check.solver_problem = "the bounded allocator faulted on the hover wrench";
            return check;
        }
        check.unallocated = a.unallocated;
        converged = a.converged;
    }
    if (!converged) {
        check.solver_problem = "the bounded allocator did not converge on the hover wrench in " +
                               std::to_string(kMaxSolves) + " solves";
        return check;
    }
    check.feasible = check.unallocated.allFinite() &&
                     check.unallocated.head<3>().norm() <= forceTolerance(check) &&
                     check.unallocated.tail<3>().norm() <= torqueTolerance(check);
    return check;
}

std::string hoverProblem(const HoverCheck& check) {
    if (check.feasible) return "";
    if (!check.solver_problem.empty())
        return "cannot tell whether the team can hover: " + check.solver_problem;
    static const char* const kAxes[6] = {"body-x force", "body-y force", "body-z force",
                                         "roll torque",  "pitch torque", "yaw torque"};
    static const char* const kUnits[6] = {"N", "N", "N", "N m", "N m", "N m"};
    std::string lacks;
    for (int k = 0; k < 6; ++k) {
        const double tolerance = k < 3 ? forceTolerance(check) : torqueTolerance(check);
        if (!(std::abs(check.unallocated(k)) <= tolerance)) {
            if (!lacks.empty()) lacks += ", ";
            lacks += std::string(kAxes[k]) + " " + number(check.unallocated(k)) + " " + kUnits[k];
        }
    }
    return "the team cannot hover level within its rotor limits [" +
           number(check.min_rotor_thrust) + ", " + number(check.max_rotor_thrust) +
           "] N: the best allocation leaves " + lacks +
           " unallocated (it comes from the vehicles' attitudes and positions, "
           "airframe.max_thrust, airframe.yaw_moment_per_thrust and control.min_rotor_thrust)";
}

void requireHover(const BoardConfig& config) {
    const std::string problem = hoverProblem(checkHover(config));
    if (!problem.empty()) throw ConfigError(config.file, "hover", problem);
}

}  // namespace rigidlift::firmware
