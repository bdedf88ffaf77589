// A valid team file as text, and helpers to break it one key at a time.
#pragma once

#include <string>

namespace rigidlift::test {

inline const char* kValidBoard = R"(schema = 1
name = "unit"
[environment]
gravity = 9.81
[payload]
mass = 0.453
inertia = [0.0561, 0.00006, 0.0561]
center = [0.0, 0.0, 0.0]
[airframe]
mass = 1.121
inertia = [0.01, 0.0082, 0.0148]
max_thrust = 26.0
[control]
epsilon = 1e-6
delta = 1e-9
[[vehicle]]
id = 1
role = "leader"
position = [0.022, 0.56, -0.001]
attitude = [-0.102, 0.0, 0.0]
weight = [0.5, 10.0, 1.0, 1.0]
[[vehicle]]
id = 2
role = "follower"
position = [-0.022, -0.56, 0.001]
attitude = [0.107, 0.0, 0.0]
weight = [0.5, 10.0, 1.0, 1.0]
)";

// kValidBoard with the first occurrence of `from` replaced by `to`.
inline std::string boardWith(const std::string& from, const std::string& to) {
    std::string text = kValidBoard;
    const auto at = text.find(from);
    if (at == std::string::npos) return "<<test bug: '" + from + "' not in the board text>>";
    return text.replace(at, from.size(), to);
}

inline std::string vehicleBlock(int id, const char* role) {
    return "[[vehicle]]\nid = " + std::to_string(id) + "\nrole = \"" + role +
           "\"\nposition = [0.0, 0.0, 0.0]\nattitude = [0.0, 0.0, 0.0]\nweight = [1.0, 1.0, 1.0, "
           "1.0]\n";
}

}  // namespace rigidlift::test
