// The checks a set of parameter values must pass before it flies, shared by
// the board loader's run-time counterparts: the console's `set` (through the
// parameter store) and the saved overlay at boot. Each value is checked
// against its table entry; the set as a whole against the rules that span
// several parameters, and against Theorem 4 (eq. 14's poles).
#pragma once

#include <optional>
#include <span>
#include <string>

#include "firmware/config/parameters.hpp"

namespace rigidlift::firmware {

struct BoardConfig;

struct ParamProblem {
    std::string key;     // "control.kd", or "control.kd[1]" for one element
    std::string reason;  // why, with the numbers
};

// One value for `spec`: the right number of elements, each finite and in range.
std::optional<ParamProblem> checkParamValue(const ParamSpec& spec, std::span<const double> value);

// A whole set, each value already in range:
//  - control.accel_match (on each axis) and control.eso_applied_force are 0 or 1;
//  - control.min_rotor_thrust is below airframe.max_thrust / 4;
//  - eq. 14 is stable on every axis (Theorem 4 needs a Hurwitz matrix): the
//    first pole with Re >= 0 is named, with the Routh-Hurwitz condition it breaks;
//  - eq. 14 sampled as the 100 Hz loop runs it is stable (|z| < 1;
//    control::sampledPositionPoles): Theorem 4 is continuous-time;
//  - the linearised attitude loop (Theorem 8, eq. C.2) is stable;
//  - the team can hover level within its rotor limits (hover_check.hpp;
//    named as control.min_rotor_thrust, the limit a set can move).
std::optional<ParamProblem> checkParameterSet(const BoardConfig& config);

}  // namespace rigidlift::firmware
