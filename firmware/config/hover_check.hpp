// Can the team hover at all? Section 2's take-off check (sum_i R_i[2][2]
// f_max > m g, team_model.hpp's liftMargin) asks only for enough collective
// thrust. A team whose vehicles are tilted can also need a torque at hover
// that no rotor within its limits gives: Section 3.3's four-vehicle example
// (board/paper-x4.toml) is a pinwheel. Each tilt there puts its thrust's
// horizontal part on a 1 m lever the same way round, so hovering level needs
// -0.3 T of yaw torque (T the thrust per vehicle, about 4.1 N m), and rotor
// drag gives at most 4 x 0.2 N m. Eq. 27 without bounds hides that: its hover
// u asks the rotors for thrusts outside [t_min, t_max].
//
// The check allocates the level hover wrench [0, 0, m g, 0, 0, 0] with the
// bounded allocator (control/bounded_allocation.hpp, the rotor limits the
// leader flies with) and reports what it leaves unallocated. Boot time only
// (it builds an allocator on the heap).
#pragma once

#include <string>

#include "control/allocation.hpp"
#include "firmware/config/board_config.hpp"

namespace rigidlift::firmware {

struct HoverCheck {
    bool feasible = false;
    control::Wrench unallocated = control::Wrench::Zero();  // N and N m, body axes
    double min_rotor_thrust = 0.0;                          // N, the bounds used
    double max_rotor_thrust = 0.0;
    double weight = 0.0;  // m g, N
};

// Tolerances of `feasible`: 0.1 % of the team's weight on the force part and
// 1 mN m on the torque part (the allocator's regulariser leaves about 1e-8 of
// either when the hover is within reach).
HoverCheck checkHover(const BoardConfig& config);

// "" when the team can hover; otherwise what it lacks, naming the axes and
// the rotor limits, e.g. "the team cannot hover level within its rotor limits
// [2.76, 6.5] N: the best allocation leaves yaw torque -3.3 N m unallocated
// (vehicle attitudes and positions, airframe.max_thrust, control.min_rotor_thrust)".
std::string hoverProblem(const HoverCheck& check);

// Throws ConfigError (file: the board's, key "team") when the team cannot
// hover: rigidlift-fw and rigidlift-sim refuse such a board before flying it.
void requireHover(const BoardConfig& config);

}  // namespace rigidlift::firmware
