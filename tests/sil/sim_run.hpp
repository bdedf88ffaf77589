// Helpers for scenario tests: fly a board + scenario in process, or run the
// rigidlift-sim executable as a real process.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/config/board_config.hpp"
#include "firmware/sil/lockstep_sim.hpp"
#include "firmware/sil/scenario.hpp"

namespace rigidlift::test {

// Take-off to 0.6 m by 2 s; 3 s long (the summary and --set tests).
inline const char* const kShortScenario = R"(schema = 1
name = "short"
duration = 3.0
[start]
position = [0.0, 0.0, 0.1]
yaw = 0.0
[[setpoint]]
t = 2.0
position = [0.0, 0.0, 0.6]
yaw = 0.0
shape = "minjerk"
)";

inline std::string source(const std::string& relative) {
    return std::string(RIGIDLIFT_SOURCE_DIR) + "/" + relative;
}

inline std::vector<int> idsOf(const firmware::BoardConfig& b) {
    std::vector<int> ids;
    for (int i = 0; i < b.vehicle_count; ++i) ids.push_back(b.vehicles[i].id);
    return ids;
}

// Steps the simulation to its end, calling `each_tick(sim)` after every 1 ms.
inline void fly(firmware::sil::LockstepSim& sim, double duration,
                const std::function<void(const firmware::sil::LockstepSim&)>& each_tick) {
    const long ticks = static_cast<long>(duration * 1000.0 + 0.5);
    for (long k = 0; k < ticks && !sim.world().crashed(); ++k) {
        sim.step();
        each_tick(sim);
    }
}

struct ProcessResult {
    int status = -1;
    std::string out, err;
};

inline std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

inline ProcessResult runSim(const std::string& args, const std::string& tag) {
    const std::string dir = "/tmp/rigidlift-sil-" + std::to_string(::getpid()) + "-" + tag;
    std::system(("mkdir -p " + dir).c_str());
    const int raw = std::system((std::string(RIGIDLIFT_BIN_DIR) + "/rigidlift-sim " + args + " >" +
                                 dir + "/stdout 2>" + dir + "/stderr")
                                    .c_str());
    ProcessResult r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = slurp(dir + "/stdout");
    r.err = slurp(dir + "/stderr");
    return r;
}

}  // namespace rigidlift::test
