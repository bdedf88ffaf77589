// Where each process of the team talks (the team file's [network] table and
// each vehicle's `address`), and the real-time thread's placement ([realtime]).
//
// On the rig every vehicle and the ground station is its own host, so the
// ports repeat across hosts:
//   ground station  binds ground_station (ADDR:PORT)        peer: leader ADDR : leader_port
//   leader          binds ADDR : leader_port (ground link)  peer: ground_station
//                   binds ADDR : team_port, one socket for all its followers
//                                                           peers: each follower k ADDR : team_port
//   follower k      binds ADDR : team_port                  peer: leader ADDR : team_port
// The leader's team socket (hal/linux/udp_team_socket.hpp) tells its
// followers apart by source address, so leader_port != team_port is the one
// rule between them (on one host both would be bound).
//
// In the live SIL (`--world HOST:P`) every process runs on one host, so each
// endpoint moves onto that host's loopback and its port into the block of the
// process that owns it:
//   loopback port = P + 100 * (slot + 1) + (port - lowest port of the file)
// with slot 0 for the ground station and 1 + team index for each vehicle. The
// loader checks that the file's ports span fewer than kPortSpan values, so the
// blocks never overlap; offsets kPortSpan and kPortSpan + 1 of each block are
// the process's and the world's ends of its world link (hal/host/world_wire.hpp).
// The rig's team file thus flies unchanged in the live SIL.
#pragma once

#include <array>
#include <optional>
#include <string>

#include <vector>

#include "control/math.hpp"
#include "firmware/config/team_key.hpp"
#include "firmware/config/toml_fields.hpp"

namespace rigidlift::firmware {

struct BoardConfig;

inline constexpr int kPortSpan = 98;
inline constexpr int kPortBlock = 100;

struct NetworkConfig {
    bool present = false;        // the file has a [network] table
    std::string ground_address;  // IPv4 or IPv6 literal of the workstation
    int ground_port = 0;         // the ground station receives telemetry here
    int leader_port = 0;         // the leader receives ground data here
    int team_port = 0;           // see the table above
    std::array<std::string, control::kMaxVehicles> vehicle_address{};  // file order
    int lowest_port = 0;
    // network.key_file: the team key file rigidlift-fw and rigidlift-gcs read
    // at boot (config/team_key.hpp), unless --key-file names another. An
    // absolute path: a relative one is refused rather than resolved against
    // the team file's directory, which is often a source checkout, where a
    // key beside the team files would be one `git add` from being published.
    std::string key_file = kDefaultTeamKeyPath;
};

struct RealtimeConfig {
    int priority = 80;  // SCHED_FIFO priority of the 1 kHz thread, 1..99
    int cpu = -1;       // CPU it is pinned to, -1: any
};

// Reads [network], [realtime] and each [[vehicle]]'s `address` (board loader).
void readNetwork(TomlFields& root, std::vector<TomlFields>& vehicles, BoardConfig& config);

// "HOST:PORT", with [ ] around an IPv6 literal.
std::string endpoint(const std::string& address, int port);

// Where the live SIL moves the team's endpoints: every address becomes `host`,
// every port moves into its owner's block above `world_port`.
struct LoopbackMap {
    std::string host = "127.0.0.1";
    int world_port = 0;
};

// `--world HOST:PORT` of rigidlift-fw and rigidlift-gcs. The world server
// (`rigidlift-sim --serve`) serves 127.0.0.1, and every process's port block
// must fit below 65536: the highest world port is kHighestWorldPort.
inline constexpr int kHighestWorldPort = 65535 - kPortBlock * (control::kMaxVehicles + 2) + 1;
// Empty optional and `error` ("--world ...: why") when it is not usable.
std::optional<LoopbackMap> parseWorldOption(const std::string& text, std::string& error);

// Slot of the ground station and of a vehicle (team index) in the live SIL.
inline constexpr int kGroundSlot = 0;
inline int vehicleSlot(int team_index) {
    return 1 + team_index;
}
// The two ends of a process's world link in the live SIL (process side, world side).
std::string worldLinkClientEndpoint(const LoopbackMap& map, int slot);
std::string worldLinkServerEndpoint(const LoopbackMap& map, int slot);

// One UDP link: the endpoint bound locally and the one peer it talks to.
struct LinkEndpoints {
    std::string local;
    std::string peer;
};

struct VehicleLinks {
    LinkEndpoints ground;  // leader only
    // Leader: one per follower, team-file order, leader skipped; every local
    // is the same (ADDR:team_port, the one team socket). Follower: [0] to the leader.
    std::array<LinkEndpoints, control::kMaxVehicles> peers{};
    int peer_count = 0;
};

// The links vehicle `vehicle_id` opens: the rig's addresses when `map` is
// null, else moved onto loopback. Throws ConfigError when the file has no
// [network] table or no such vehicle.
VehicleLinks vehicleLinks(const BoardConfig& config, int vehicle_id, const LoopbackMap* map);
// The ground station's link to the leader, same rules.
LinkEndpoints groundStationLink(const BoardConfig& config, const LoopbackMap* map);

}  // namespace rigidlift::firmware
