// Can the team hover at all? Section 2's take-off check (sum_i R_i[2][2]
// f_max > m g, team_model.hpp's liftMargin) asks only for enough collective
// thrust. A team whose vehicles are tilted can also need a torque at hover
// that no rotor within its limits gives. Section 3.3's four-vehicle example
// (board/paper-x4.toml) is a pinwheel: each tilt puts its thrust's horizontal
// part on a 1 m lever the same way round, a yaw torque of -0.3 T in all (T
// the thrust per vehicle), so hovering level needs the rotors to give +0.3 T,
// about 4 N m, and rotor drag gives at most 4 x 0.2 N m. Eq. 27 without
// bounds hides that: its hover u asks for rotor thrusts outside
// [t_min, t_max].
//
// The check allocates the level hover wrench [0, 0, m g, 0, 0, 0] with the
// bounded allocator (control/bounded_allocation.hpp, the rotor limits the
// leader flies with) and reports what it leaves unallocated. Off the
// real-time thread only (it builds an allocator on the heap): at boot, and
// in checkParameterSet for a saved or tuned parameter set.
#pragma once

#include <string>

#include "control/allocation.hpp"
#include "firmware/config/board_config.hpp"

namespace rigidlift::firmware {

struct HoverCheck {
    bool feasible = false;
    // Why not, when the allocator itself could not answer (an invalid
    // set-up, a fault, no convergence); "" otherwise.
    std::string solver_problem;
    control::Wrench unallocated = control::Wrench::Zero();  // N and N m, body axes
    double min_rotor_thrust = 0.0;                          // N, the bounds used
    double max_rotor_thrust = 0.0;
    double weight = 0.0;  // m g, N
    double span = 0.0;  // m, the farthest vehicle from the CoM, at least arm_length (torque scale)
};

// Tolerances of `feasible`: 0.1 % of the team's weight on the force part, and
// 0.1 % of the weight times the span on the torque part, since the
// allocator's regulariser leaves a residual that grows with both near the
// limits (up to 5e-4 N and 1e-4 N m on the pair with t_min at 2.4-2.7 N).
HoverCheck checkHover(const BoardConfig& config);

// "" when the team can hover; otherwise what it lacks, naming the axes and
// the rotor limits, e.g. "the team cannot hover level within its rotor limits
// [0.232, 6.5] N: the best allocation leaves body-x force -0.676 N, body-y
// force 0.676 N, yaw torque 3.25 N m unallocated (...)".
std::string hoverProblem(const HoverCheck& check);

// Throws ConfigError (the board's file, key "hover") when the team cannot
// hover: rigidlift-fw and rigidlift-sim refuse such a board before flying it.
void requireHover(const BoardConfig& config);

}  // namespace rigidlift::firmware
