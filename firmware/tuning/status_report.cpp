#include "firmware/tuning/status_report.hpp"

#include <cstdio>

#include "base/rates.hpp"
#include "base/time.hpp"

namespace rigidlift::firmware::tuning {
namespace {

std::string failureText(std::uint8_t failures) {
    if (failures == 0) return "none";
    std::string s;
    const auto add = [&](std::uint8_t bit, const char* name) {
        if (failures & bit) s += (s.empty() ? "" : ", ") + std::string(name);
    };
    add(kFailImu, "imu");
    add(kFailMocap, "mocap");
    add(kFailEstimator, "estimator");
    add(kFailFollowers, "followers");
    add(kFailEsc, "esc");
    add(kFailParams, "params (a follower has not confirmed its parameters)");
    return s;
}

// A pushed revision: the leader's salt (its boot session) in the high 16 bits.
// Every receive counter of one link end, by reason (link_receiver.hpp).
std::string linkCountersText(const link::LinkCounters& c) {
    return std::to_string(c.accepted) + " accepted, " + std::to_string(c.lost) +
           " lost; dropped: " + std::to_string(c.duplicates) + " duplicates, " +
           std::to_string(c.out_of_order) + " out of order, " + std::to_string(c.stale) +
           " stale, " + std::to_string(c.replayed) + " replayed, " +
           std::to_string(c.unauthenticated) + " unauthenticated, " + std::to_string(c.bad_mac) +
           " bad MAC, " + std::to_string(c.foreign) + " foreign, " + std::to_string(c.malformed) +
           " malformed, " + std::to_string(c.strangers) + " from strangers; " +
           std::to_string(c.sessions) + " sessions";
}

std::string pushedRevision(std::uint32_t r) {
    if ((r >> 16) == 0) return std::to_string(r);
    char text[48];
    std::snprintf(text, sizeof text, "%u of boot session %04x", r & 0xFFFFu, r >> 16);
    return text;
}

std::string format(const char* pattern, double a, double b, double c) {
    char text[128];
    std::snprintf(text, sizeof text, pattern, a, b, c);
    return text;
}

}  // namespace

StatusSnapshot snapshotOf(const LeaderCore& leader) noexcept {
    StatusSnapshot s;
    const LeaderStatus& st = leader.status();
    s.valid = true;
    s.tick = st.ticks;
    s.mode = st.mode;
    s.failures = st.failures;
    s.position = st.position;
    s.velocity = st.velocity;
    s.attitude = control::rollPitchYawFromRotation(st.rotation);
    s.position_error = st.position - st.reference.position;
    s.mocap_fresh = st.mocap_fresh;
    s.imu_healthy = st.imu_healthy;
    s.estimator_converged = st.estimator_converged;
    s.imu_fault = st.imu_fault;
    s.own_esc = st.own_esc.fault;
    s.esc_fault_vehicle = st.esc_fault_vehicle;
    s.follower_count = leader.followerCount();
    for (int k = 0; k < s.follower_count; ++k) {
        const FollowerLink& f = leader.follower(k);
        FollowerSnapshot& out = s.followers[k];
        out.id = f.id;
        out.heard = f.heard;
        out.params_confirmed = f.params_confirmed;
        out.params_revision = f.health.params_revision;
        out.esc_fault = f.health.esc_fault;
        out.commands_received = f.health.commands_received;
        const link::LinkCounters& c = leader.followerReceiver(k).counters();
        out.link = c;
        out.link_send_failures = leader.followerSendFailures(k);
        out.follower_dropped = f.health.link_dropped;
        s.follower_link_accepted += c.accepted;
        s.follower_link_malformed += c.malformed;
        s.follower_link_lost += c.lost;
    }
    s.ground_link = leader.groundReceiver().counters();
    s.tunables_revision = leader.tunables().revision;
    s.followers_revision = st.params_revision;
    s.unconfirmed_follower = st.unconfirmed_follower;
    s.tunables_tick = leader.tunablesTick();
    s.tunables_rejected = leader.tunablesRejected();
    return s;
}

std::string formatStatus(const StatusSnapshot& s) {
    if (!s.valid) return "no status yet (the leader has not run)";
    std::string out;
    out +=
        "mode " + std::string(modeName(s.mode)) + ", tick " + std::to_string(s.tick) + " (t = " +
        format("%.3f s", base::toSeconds(static_cast<hal::Nanoseconds>(s.tick) * base::kTickPeriod),
               0, 0) +
        "), failures: " + failureText(s.failures) + "\n";
    out += format("position %.3f %.3f %.3f m", s.position.x(), s.position.y(), s.position.z()) +
           format(", velocity %.3f %.3f %.3f m/s", s.velocity.x(), s.velocity.y(), s.velocity.z()) +
           format(", attitude %.4f %.4f %.4f rad", s.attitude.x(), s.attitude.y(), s.attitude.z()) +
           "\n";
    out += format("position error %.3f %.3f %.3f m", s.position_error.x(), s.position_error.y(),
                  s.position_error.z()) +
           "\n";
    out += std::string("leader: mocap ") + (s.mocap_fresh ? "fresh" : "stale") + ", imu " +
           (s.imu_healthy ? "healthy" : "unhealthy") + " (" + hal::imuFaultName(s.imu_fault) +
           "), estimator " + (s.estimator_converged ? "converged" : "converging") + ", esc " +
           hal::escFaultName(s.own_esc) + "\n";
    for (int k = 0; k < s.follower_count; ++k) {
        const FollowerSnapshot& f = s.followers[k];
        out += "follower " + std::to_string(f.id) + ": " + (f.heard ? "heard" : "never heard") +
               ", parameters revision " + pushedRevision(f.params_revision) +
               (f.params_confirmed ? " (confirmed)" : " (NOT CONFIRMED: arming refused)") +
               ", esc " + hal::escFaultName(f.esc_fault) + ", " +
               std::to_string(f.commands_received) + " commands received\n";
    }
    const link::LinkCounters& g = s.ground_link;
    out += "ground link: " + linkCountersText(g) + "\n";
    for (int k = 0; k < s.follower_count; ++k)
        out += "link to follower " + std::to_string(s.followers[k].id) + ": " +
               linkCountersText(s.followers[k].link) + ", " +
               std::to_string(s.followers[k].link_send_failures) + " send failures; its own end " +
               std::to_string(s.followers[k].follower_dropped) + " dropped\n";
    out += "team links: " + std::to_string(s.follower_link_accepted) + " accepted, " +
           std::to_string(s.follower_link_malformed) + " malformed, " +
           std::to_string(s.follower_link_lost) + " lost\n";
    if (s.timing.measured) {
        const LoopTimingSnapshot& t = s.timing;
        const auto us = [](hal::Nanoseconds ns) {
            return format("%.0f", base::toMicroseconds(ns), 0, 0);
        };
        out += "loop: wake-up lateness p50 <= " + us(t.lateness_p50) +
               " us, p99 <= " + us(t.lateness_p99) + " us, p99.9 <= " + us(t.lateness_p999) +
               " us, max " + us(t.lateness_max) + " us; longest tick " + us(t.tick_max) + " us; " +
               std::to_string(t.deadline_misses) + " deadline misses\n";
    } else {
        out += "loop: simulated clock (no timing)\n";
    }
    out += "parameters: revision " + std::to_string(s.tunables_revision) + " in force since tick " +
           std::to_string(s.tunables_tick);
    out += "; followers' revision " + pushedRevision(s.followers_revision);
    if (s.unconfirmed_follower != 0)
        out += ", not confirmed by follower " + std::to_string(s.unconfirmed_follower);
    if (s.tunables_rejected > 0)
        out += ", " + std::to_string(s.tunables_rejected) + " dropped (the team armed meanwhile)";
    return out;
}

std::string linkReport(const Vehicle& vehicle) {
    std::string out;
    if (const LeaderCore* l = vehicle.leader()) {
        out += "ground link: " + linkCountersText(l->groundReceiver().counters()) + ", " +
               std::to_string(l->groundSendFailures()) + " send failures\n";
        for (int k = 0; k < l->followerCount(); ++k)
            out += "link to follower " + std::to_string(l->follower(k).id) + ": " +
                   linkCountersText(l->followerReceiver(k).counters()) + ", " +
                   std::to_string(l->followerSendFailures(k)) + " send failures\n";
    } else if (const FollowerCore* f = vehicle.follower()) {
        out += "leader link: " + linkCountersText(f->receiver().counters()) + ", " +
               std::to_string(f->sendFailures()) + " send failures\n";
    }
    return out;
}

}  // namespace rigidlift::firmware::tuning
