#include "firmware/sil/summary_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>

namespace rigidlift::firmware::sil {

nlohmann::json summaryJson(const SimSummary& s, const Scenario& scenario, const BoardConfig& board,
                           std::uint64_t seed) {
    auto vec = [](const control::Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
    nlohmann::json j;
    j["scenario"] = scenario.name;
    j["board"] = board.name;
    j["seed"] = seed;
    j["completed"] = s.completed;
    j["crashed"] = s.crashed;
    if (s.crashed) j["crash_reason"] = s.crash_reason;
    j["failed"] = s.failed;
    if (s.failed) j["failed_reason"] = s.failed_reason;
    j["sim_time_s"] = s.sim_time_s;
    j["wall_time_s"] = s.wall_time_s;
    j["realtime_factor"] = s.wall_time_s > 0 ? s.sim_time_s / s.wall_time_s : 0.0;
    j["rms_error_m"] = vec(s.rms_error);
    j["max_error_m"] = vec(s.max_error);
    j["final_error_m"] = vec(s.final_error);
    j["max_tilt_rad"] = s.max_tilt_rad;
    j["saturated_fraction"] = s.saturated_fraction;
    j["airborne_time_s"] = s.airborne_time_s;
    return j;
}

bool writeFileAtomically(const std::string& path, const std::string& content) {
    const std::string tmp = path + ".tmp";
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) return false;
    std::size_t done = 0;
    while (done < content.size()) {
        const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
        if (n <= 0) {
            ::close(fd);
            return false;
        }
        done += static_cast<std::size_t>(n);
    }
    const bool synced = ::fsync(fd) == 0;
    if (::close(fd) != 0 || !synced) return false;
    return std::rename(tmp.c_str(), path.c_str()) == 0;
}

}  // namespace rigidlift::firmware::sil
