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
arm_length = 0.14
yaw_moment_per_thrust = 0.016
thrust_model_factor = 0.3
[control]
epsilon = 1e-6
delta = 1e-9
w0 = 1.5
kp = [6.9, 5.56, 35.0]
ki = [0.492, 0.588, 2.8]
kd = [10.8, 7.87, 23.3]
gamma = 0.0005
k_r = 3.9
k_omega = 1.3
max_tilt = 0.6
integral_limit = 5.0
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

// 1-based line of the first occurrence of `needle` in kValidBoard.
inline int lineOf(const std::string& needle) {
    const std::string text = kValidBoard;
    const auto at = text.find(needle);
    int line = 1;
    for (std::size_t k = 0; k < at && k < text.size(); ++k) line += text[k] == '\n';
    return line;
}

inline std::string vehicleBlock(int id, const char* role) {
    return "[[vehicle]]\nid = " + std::to_string(id) + "\nrole = \"" + role +
           "\"\nposition = [0.0, 0.0, 0.0]\nattitude = [0.0, 0.0, 0.0]\nweight = [1.0, 1.0, 1.0, "
           "1.0]\n";
}

}  // namespace rigidlift::test
