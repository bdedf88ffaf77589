#include "firmware/gcs/status_line.hpp"

#include <algorithm>
#include <cstdio>
#include <string_view>

namespace rigidlift::firmware {

std::string formatStatus(const GcsSnapshot& s) {
    char buffer[512];
    std::string out;
    if (!s.started) {
        std::snprintf(buffer, sizeof buffer,
                      "waiting for the world's first motion-capture frame (StartFrame sent)");
        return buffer;
    }
    if (!s.telemetry_seen) {
        std::snprintf(buffer, sizeof buffer,
                      "t %7.2f s  no telemetry from the leader yet (rejected %u)", s.t,
                      s.telemetry_rejected);
        return buffer;
    }
    const link::Telemetry& m = s.telemetry;
    std::snprintf(buffer, sizeof buffer,
                  "t %7.2f s  %-8s err %+.3f %+.3f %+.3f m  pos %+.3f %+.3f %+.3f m  age %lld ms",
                  s.t, modeName(m.mode), m.position_error[0], m.position_error[1],
                  m.position_error[2], m.position[0], m.position[1], m.position[2],
                  static_cast<long long>(s.telemetry_age / 1'000'000));
    out = buffer;
    out += "  followers";
    if (m.follower_count == 0) out += " none";
    for (int k = 0; k < m.follower_count && k < link::kMaxFollowers; ++k) {
        const link::FollowerLinkStatus& f = m.followers[k];
        if (f.last_heard_age_ms == link::kNeverHeardMs) {
            std::snprintf(buffer, sizeof buffer, " %u:%s/never", f.id, f.alive ? "alive" : "DEAD");
        } else {
            std::snprintf(buffer, sizeof buffer, " %u:%s/%ums", f.id, f.alive ? "alive" : "DEAD",
                          f.last_heard_age_ms);
        }
        out += buffer;
        if (f.esc_fault != hal::EscFault::kNone) {
            out += "/ESC ";
            out += hal::escFaultName(f.esc_fault);
        }
        // Alive but not (yet) running the leader's parameters: it keeps the team from arming.
        if (f.alive && !f.params_confirmed) out += "/params unconfirmed";
    }
    // Which IMU the attitude loop flies on (leader.hpp, AttitudeLane): the
    // operator should know the leader's own failed and the team is on the
    // first follower's, or that the standby is not fit to take over.
    if (m.follower_count > 0) {
        out += m.standby_lane    ? "  attitude: STANDBY lane"
               : m.standby_ready ? "  attitude: own lane, standby ready"
                                 : "  attitude: own lane, standby not ready";
    }
    if (m.failures != 0) {
        // Why the leader refuses to arm (or failed safe), by FailureBits name.
        out += "  failing:";
        if (m.failures & kFailImu) out += " imu";
        if (m.failures & kFailMocap) out += " mocap";
        if (m.failures & kFailEstimator) out += " estimator";
        if (m.failures & kFailFollowers) out += " followers";
        if (m.failures & kFailEsc) out += " esc";
        if (m.failures & kFailParams) out += " params";
    }
    const link::LinkCounterSummary& l = m.links;
    std::snprintf(buffer, sizeof buffer,
                  "\n  leader links: accepted %u dup %u ooo %u foreign %u malformed %u lost %u "
                  "send-fail %u stale %u replayed %u unauth %u bad-mac %u strangers %u | loop: "
                  "%llu ticks, %u misses, max late %lld us | params: "
                  "revision %u | gcs: telemetry %u, rejected %u, mocap %llu (bad %llu), misses "
                  "%llu, max late %lld us",
                  l.accepted, l.duplicates, l.out_of_order, l.foreign, l.malformed, l.lost,
                  l.send_failures, l.stale, l.replayed, l.unauthenticated, l.bad_mac, l.strangers,
                  static_cast<unsigned long long>(m.timing.tick_count), m.timing.deadline_misses,
                  static_cast<long long>(m.timing.max_lateness / 1000), m.param_revision,
                  s.telemetry_accepted, s.telemetry_rejected,
                  static_cast<unsigned long long>(s.mocap_frames),
                  static_cast<unsigned long long>(s.mocap_bad),
                  static_cast<unsigned long long>(s.gcs_deadline_misses),
                  static_cast<long long>(s.gcs_max_lateness / 1000));
    out += buffer;
    return out;
}

std::string formatParamChanged(const link::ParamChanged& p) {
    const auto values = [&](const link::Vec4Wire& v) {
        std::string text;
        char number[32];
        const int width = std::clamp<int>(p.width, 1, link::kParamValues);
        for (int k = 0; k < width; ++k) {
            std::snprintf(number, sizeof number, "%s%.9g", k == 0 ? "" : " ", v[k]);
            text += number;
        }
        return text;
    };
    // The name is NUL-padded, or fills all its bytes.
    const std::size_t length = std::find(p.name.begin(), p.name.end(), '\0') - p.name.begin();
    std::string out = "param ";
    out += std::string_view(p.name.data(), length);
    out += " " + values(p.old_value) + " -> " + values(p.new_value) + " at tick " +
           std::to_string(p.tick) + " (revision " + std::to_string(p.revision) + ")";
    return out;
}

}  // namespace rigidlift::firmware
