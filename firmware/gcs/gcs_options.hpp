// rigidlift-gcs's command line:
//   rigidlift-gcs --board BOARD [--scenario SCENARIO] [--leader HOST:PORT]
//                 [--mocap world|none] [--world HOST:PORT] [--status-period S]
//                 [--key-file PATH]
// Parsed into values and checked here (pure, unit-tested); the files are
// loaded by the caller.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "firmware/config/network_config.hpp"

namespace rigidlift::firmware {

enum class MocapKind {
    kWorld,  // the live SIL's world (needs --world)
    kNone,   // no motion capture: GroundToLeader says "no fix" (link tests; the leader never arms)
};

struct GcsOptions {
    std::string board;
    std::string scenario;  // empty: the interactive prompt
    std::string leader;    // empty: the team file's leader endpoint
    MocapKind mocap = MocapKind::kWorld;
    bool world_given = false;
    LoopbackMap world;           // with --world
    double status_period = 1.0;  // s; 0: no status lines
    std::string key_file;        // empty: the team file's network.key_file
};

struct GcsOptionsResult {
    bool run = false;     // false: print `message` and exit with `exit_code`
    int exit_code = 0;    // 0 for --help, kExitBadInput for an error
    std::string message;  // help text or "rigidlift-gcs: ..." error
    GcsOptions options;
};

GcsOptionsResult parseGcsOptions(const std::vector<std::string>& args);

}  // namespace rigidlift::firmware
