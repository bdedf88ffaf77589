// What the ground station shows of the leader's telemetry (firmware::link::
// Telemetry) every --status-period: two lines, built in the console thread.
#pragma once

#include <cstdint>
#include <string>

#include "firmware/link_protocol.hpp"
#include "hal/clock.hpp"

namespace rigidlift::firmware {

// One look at the ground station, taken by its loop (trivially copyable).
struct GcsSnapshot {
    double t = 0.0;        // s since the scenario's (the stream's) start
    bool started = false;  // streaming (the world has started, or no world)
    bool telemetry_seen = false;
    hal::Nanoseconds telemetry_age = 0;  // ns since the last telemetry
    link::Telemetry telemetry{};
    std::uint32_t telemetry_accepted = 0;  // our receiver's counters on the leader link
    std::uint32_t telemetry_rejected = 0;  // malformed + foreign
    std::uint64_t mocap_frames = 0;        // world frames received
    std::uint64_t mocap_bad = 0;           // world datagrams dropped
    std::uint64_t gcs_deadline_misses = 0;
    hal::Nanoseconds gcs_max_lateness = 0;
};

// "t 12.30 s  flying  err +0.012 -0.003 +0.020 m  followers 2:alive/3ms
// attitude: own lane, standby ready" and
// "leader links: ... | loop: ... | gcs: ..." (no trailing newline).
std::string formatStatus(const GcsSnapshot& s);

// One accepted parameter change the leader reported (no trailing newline):
// "param control.kp 6.9 5.56 35 -> 7 5.56 35 at tick 10001 (revision 2)".
std::string formatParamChanged(const link::ParamChanged& p);

}  // namespace rigidlift::firmware
