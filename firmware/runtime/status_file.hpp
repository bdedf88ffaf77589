// The status file (rigidlift-fw --status-file PATH): what scripts/flash reads
// to refuse flashing a vehicle that is armed or flying. Lines `key value`:
//   vehicle 1 / role leader / mode flying / armed 1 / airborne 1 / time_ns N
// (time_ns: CLOCK_REALTIME when written). The log thread writes it about once
// a second, atomically: a temporary file in the same directory, then
// rename(2), so a reader sees the old file or the new one, never half of one.
// A missing file, or one older than 5 s, means the firmware is not running.
#pragma once

#include <cstdint>
#include <string>

namespace rigidlift::firmware::runtime {

struct ServiceStatus {
    bool valid = false;             // false until the real-time thread published one
    const char* mode = "disarmed";  // a static name: modeName() or followerStateName()
    bool armed = false;
    bool airborne = false;
};

std::string formatStatusFile(int vehicle, bool leader, const ServiceStatus& s,
                             std::int64_t realtime_ns);

// false, with `error` set, when the temporary file cannot be written or renamed.
bool writeFileAtomically(const std::string& path, const std::string& text, std::string& error);

}  // namespace rigidlift::firmware::runtime
