#include "firmware/config/network_config.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <array>
#include <cstdlib>

#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"

namespace rigidlift::firmware {
namespace {

// AF_INET, AF_INET6, or 0 when `text` is neither literal.
int addressFamily(const std::string& text) {
    unsigned char buffer[16];
    if (::inet_pton(AF_INET, text.c_str(), buffer) == 1) return AF_INET;
    if (::inet_pton(AF_INET6, text.c_str(), buffer) == 1) return AF_INET6;
    return 0;
}

// The address's bytes (16 for IPv6, 4 then zeros for IPv4): two spellings
// of one IPv6 address compare equal.
std::array<unsigned char, 16> addressBytes(const std::string& text, int family) {
    std::array<unsigned char, 16> bytes{};
    (void)::inet_pton(family, text.c_str(), bytes.data());
    return bytes;
}

int loopbackPort(const NetworkConfig& n, const LoopbackMap& map, int slot, int port) {
    return map.world_port + kPortBlock * (slot + 1) + (port - n.lowest_port);
}

const NetworkConfig& requireNetwork(const BoardConfig& config) {
    if (!config.network.present) {
        throw ConfigError(config.file, "network",
                          "this team file has no [network] table: rigidlift-fw and "
                          "rigidlift-gcs need its addresses and ports (README, board reference)");
    }
    return config.network;
}

}  // namespace

std::string endpoint(const std::string& address, int port) {
    const bool v6 = address.find(':') != std::string::npos;
    return (v6 ? "[" + address + "]" : address) + ":" + std::to_string(port);
}

std::optional<LoopbackMap> parseWorldOption(const std::string& text, std::string& error) {
    const auto colon = text.rfind(':');
    const std::string host = colon == std::string::npos ? text : text.substr(0, colon);
    const std::string port = colon == std::string::npos ? "" : text.substr(colon + 1);
    if (host != "127.0.0.1") {
        error = "--world " + text + ": the world server serves 127.0.0.1 (expected 127.0.0.1:PORT)";
        return std::nullopt;
    }
    char* end = nullptr;
    const long p = std::strtol(port.c_str(), &end, 10);
    if (port.empty() || *end != '\0' || p < 1 || p > kHighestWorldPort) {
        error = "--world " + text + ": the port must be 1.." + std::to_string(kHighestWorldPort) +
                " (the live SIL's " + std::to_string(kPortBlock) +
                "-port blocks above it must fit below 65536)";
        return std::nullopt;
    }
    return LoopbackMap{host, static_cast<int>(p)};
}

std::string worldLinkClientEndpoint(const LoopbackMap& map, int slot) {
    return endpoint(map.host, map.world_port + kPortBlock * (slot + 1) + kPortSpan);
}

std::string worldLinkServerEndpoint(const LoopbackMap& map, int slot) {
    return endpoint(map.host, map.world_port + kPortBlock * (slot + 1) + kPortSpan + 1);
}

void readNetwork(TomlFields& root, std::vector<TomlFields>& vehicles, BoardConfig& cfg) {
    NetworkConfig& n = cfg.network;
    auto table = root.optionalTable("network");
    for (std::size_t k = 0; k < vehicles.size(); ++k) {
        if (!vehicles[k].has("address")) {
            if (table) vehicles[k].fail("address", "required when the file has a [network] table");
            continue;
        }
        if (!table) vehicles[k].fail("address", "needs a [network] table with the team's ports");
        n.vehicle_address[k] = vehicles[k].string("address");
    }
    if (auto rt = root.optionalTable("realtime")) {
        cfg.realtime.priority = static_cast<int>(rt->integer("priority", 1, 99));
        cfg.realtime.cpu = static_cast<int>(rt->integer("cpu", -1, 1023));
        rt->finish();
    }
    if (!table) return;
    n.present = true;
    n.ground_address = table->string("ground_address");
    n.ground_port = static_cast<int>(table->integer("ground_port", 1, 65535));
    n.leader_port = static_cast<int>(table->integer("leader_port", 1, 65535));
    n.team_port = static_cast<int>(table->integer("team_port", 1, 65535));
    if (table->has("key_file")) {
        n.key_file = table->string("key_file");
        for (char c : n.key_file) {
            if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F)
                table->fail("key_file", "a control character in the path");
        }
        if (n.key_file.empty() || n.key_file.front() != '/') {
            table->fail("key_file", "\"" + n.key_file +
                                        "\" is not an absolute path (the team key stays out "
                                        "of the team files' directory; default " +
                                        std::string(kDefaultTeamKeyPath) + ")");
        }
    }

    const int family = addressFamily(n.ground_address);
    if (family == 0) {
        table->fail("ground_address", "\"" + n.ground_address +
                                          "\" is not an IPv4 or IPv6 address literal (names "
                                          "are not resolved on the flight path)");
    }
    for (std::size_t k = 0; k < vehicles.size(); ++k) {
        const int f = addressFamily(n.vehicle_address[k]);
        if (f == 0) {
            vehicles[k].fail("address", "\"" + n.vehicle_address[k] +
                                            "\" is not an IPv4 or IPv6 address literal");
        }
        if (f != family) {
            vehicles[k].fail("address",
                             "must be of the same family (IPv4 or IPv6) as "
                             "network.ground_address");
        }
        // The leader's one team socket tells its followers apart by source
        // address (hal/linux/udp_team_socket.hpp): each vehicle its own host.
        for (std::size_t j = 0; j < k; ++j) {
            if (addressBytes(n.vehicle_address[j], f) == addressBytes(n.vehicle_address[k], f)) {
                vehicles[k].fail("address", "\"" + n.vehicle_address[k] + "\" is also vehicle " +
                                                std::to_string(cfg.vehicles[j].id) +
                                                "'s address: each vehicle is its own host (the "
                                                "leader tells its followers apart by address)");
            }
        }
    }
    // The leader binds both leader_port (the ground link) and team_port (its
    // one socket for every follower) on its address.
    if (n.leader_port == n.team_port) {
        table->fail("leader_port",
                    "the leader also binds team_port = " + std::to_string(n.team_port) +
                        " for its followers; choose another port");
    }
    const int lowest = std::min({n.ground_port, n.leader_port, n.team_port});
    const int highest = std::max({n.ground_port, n.leader_port, n.team_port});
    if (highest - lowest >= kPortSpan) {
        table->fail("team_port",
                    "the team's ports (ground_port, leader_port, team_port) must span fewer "
                    "than " +
                        std::to_string(kPortSpan) +
                        " values, so that the live SIL can move each process's "
                        "ports into its own block (they span " +
                        std::to_string(highest - lowest + 1) + ")");
    }
    n.lowest_port = lowest;
    table->finish();
}

VehicleLinks vehicleLinks(const BoardConfig& config, int vehicle_id, const LoopbackMap* map) {
    const NetworkConfig& n = requireNetwork(config);
    int index = -1;
    for (int i = 0; i < config.vehicle_count; ++i) {
        if (config.vehicles[i].id == vehicle_id) index = i;
    }
    if (index < 0) {
        throw ConfigError(config.file, "vehicle",
                          "no vehicle with id " + std::to_string(vehicle_id) + " in the team file");
    }
    // Endpoint `port` of the process in `slot` whose rig address is `address`.
    auto at = [&](int slot, const std::string& address, int port) {
        if (map == nullptr) return endpoint(address, port);
        return endpoint(map->host, loopbackPort(n, *map, slot, port));
    };
    const int leader = config.leader_index;
    const std::string& leader_address = n.vehicle_address[leader];
    VehicleLinks links;
    if (index == leader) {
        links.ground.local = at(vehicleSlot(leader), leader_address, n.leader_port);
        links.ground.peer = at(kGroundSlot, n.ground_address, n.ground_port);
        for (int i = 0; i < config.vehicle_count; ++i) {
            if (i == leader) continue;
            LinkEndpoints& e = links.peers[links.peer_count++];
            e.local = at(vehicleSlot(leader), leader_address, n.team_port);  // one socket for all
            e.peer = at(vehicleSlot(i), n.vehicle_address[i], n.team_port);
        }
    } else {
        LinkEndpoints& e = links.peers[links.peer_count++];
        e.local = at(vehicleSlot(index), n.vehicle_address[index], n.team_port);
        e.peer = at(vehicleSlot(leader), leader_address, n.team_port);
    }
    return links;
}

LinkEndpoints groundStationLink(const BoardConfig& config, const LoopbackMap* map) {
    const NetworkConfig& n = requireNetwork(config);
    const int leader = config.leader_index;
    LinkEndpoints e;
    if (map == nullptr) {
        e.local = endpoint(n.ground_address, n.ground_port);
        e.peer = endpoint(n.vehicle_address[leader], n.leader_port);
    } else {
        e.local = endpoint(map->host, loopbackPort(n, *map, kGroundSlot, n.ground_port));
        e.peer = endpoint(map->host, loopbackPort(n, *map, vehicleSlot(leader), n.leader_port));
    }
    return e;
}

}  // namespace rigidlift::firmware
