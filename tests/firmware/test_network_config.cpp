// The team's UDP endpoints ([network] and each vehicle's address) on the rig,
// and the live SIL's move of them onto loopback ports, worked out by hand from
// the rule in firmware/config/network_config.hpp.
#include <string>

#include "board_text.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/network_config.hpp"

#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

const std::string kNetwork =
    "[network]\nground_address = \"192.168.2.10\"\nground_port = 14550\nleader_port = "
    "14551\nteam_port = 14560\n[[vehicle]]\nid = 1\naddress = \"192.168.2.11\"\n";

// kValidBoard with a [network] table and addresses for vehicles 1 and 2.
std::string networked(const std::string& network = kNetwork,
                      const std::string& second = "id = 2\naddress = \"192.168.2.12\"\n") {
    std::string text = test::kValidBoard;
    text.replace(text.find("[[vehicle]]\nid = 1\n"), 19, network);
    text.replace(text.find("id = 2\n"), 7, second);
    return text;
}

std::string errorOf(const std::string& text) {
    try {
        parseBoardConfig(text, "unit.toml");
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "";
}

void expectRejected(const std::string& text, const std::string& key, const std::string& reason) {
    const std::string message = errorOf(text);
    const std::string context = "message was: '" + message + "'";
    CHECK_TEXT(message.rfind("unit.toml:", 0) == 0, context.c_str());
    CHECK_TEXT(message.find(" " + key + ": ") != std::string::npos, context.c_str());
    CHECK_TEXT(message.find(reason) != std::string::npos, context.c_str());
}

}  // namespace

TEST_GROUP(NetworkConfig){};

TEST(NetworkConfig, RigEndpointsFollowTheTable) {
    const BoardConfig b = parseBoardConfig(networked(), "unit.toml");
    CHECK(b.network.present);
    const VehicleLinks leader = vehicleLinks(b, 1, nullptr);
    STRCMP_EQUAL("192.168.2.11:14551", leader.ground.local.c_str());
    STRCMP_EQUAL("192.168.2.10:14550", leader.ground.peer.c_str());
    LONGS_EQUAL(1, leader.peer_count);
    STRCMP_EQUAL("192.168.2.11:14560", leader.peers[0].local.c_str());  // the one team socket
    STRCMP_EQUAL("192.168.2.12:14560", leader.peers[0].peer.c_str());
    const VehicleLinks follower = vehicleLinks(b, 2, nullptr);
    LONGS_EQUAL(1, follower.peer_count);
    STRCMP_EQUAL("192.168.2.12:14560", follower.peers[0].local.c_str());
    STRCMP_EQUAL("192.168.2.11:14560", follower.peers[0].peer.c_str());
    const LinkEndpoints gcs = groundStationLink(b, nullptr);
    STRCMP_EQUAL("192.168.2.10:14550", gcs.local.c_str());
    STRCMP_EQUAL("192.168.2.11:14551", gcs.peer.c_str());
}

TEST(NetworkConfig, LoopbackMapMovesEachEndpointIntoItsOwnersBlock) {
    // P = 20000, lowest port 14550; blocks: ground 20100.., leader (slot 1)
    // 20200.., follower (slot 2) 20300..; offset = port - 14550.
    const BoardConfig b = parseBoardConfig(networked(), "unit.toml");
    const LoopbackMap map{"127.0.0.1", 20000};
    const VehicleLinks leader = vehicleLinks(b, 1, &map);
    STRCMP_EQUAL("127.0.0.1:20201", leader.ground.local.c_str());
    STRCMP_EQUAL("127.0.0.1:20100", leader.ground.peer.c_str());
    STRCMP_EQUAL("127.0.0.1:20210", leader.peers[0].local.c_str());
    STRCMP_EQUAL("127.0.0.1:20310", leader.peers[0].peer.c_str());
    const VehicleLinks follower = vehicleLinks(b, 2, &map);
    STRCMP_EQUAL("127.0.0.1:20310", follower.peers[0].local.c_str());
    STRCMP_EQUAL("127.0.0.1:20210", follower.peers[0].peer.c_str());
    const LinkEndpoints gcs = groundStationLink(b, &map);
    STRCMP_EQUAL("127.0.0.1:20100", gcs.local.c_str());
    STRCMP_EQUAL("127.0.0.1:20201", gcs.peer.c_str());
    // The world link sits above the team's span in each block.
    STRCMP_EQUAL("127.0.0.1:20298", worldLinkClientEndpoint(map, vehicleSlot(0)).c_str());
    STRCMP_EQUAL("127.0.0.1:20299", worldLinkServerEndpoint(map, vehicleSlot(0)).c_str());
    STRCMP_EQUAL("[::1]:20198", worldLinkClientEndpoint(LoopbackMap{"::1", 20000}, 0).c_str());
}

TEST(NetworkConfig, ShippedBoardsHaveTheirNetwork) {
    for (const char* name :
         {"qdrone-pair", "qdrone-pair-tuned", "paper-x4", "triangle-3", "quad-4"}) {
        const BoardConfig b =
            loadBoardConfig(rigidlift::test::testDataPath(std::string("board/") + name + ".toml"));
        CHECK_TEXT(b.network.present, name);
        for (int i = 0; i < b.vehicle_count; ++i) (void)vehicleLinks(b, b.vehicles[i].id, nullptr);
        LONGS_EQUAL(80, b.realtime.priority);
    }
}

TEST(NetworkConfig, IPv6AddressesAreBracketed) {
    std::string net = kNetwork;
    net.replace(net.find("192.168.2.10"), 12, "fd00::a");
    net.replace(net.find("192.168.2.11"), 12, "fd00::b");
    const BoardConfig b =
        parseBoardConfig(networked(net, "id = 2\naddress = \"fd00::c\"\n"), "unit.toml");
    STRCMP_EQUAL("[fd00::b]:14551", vehicleLinks(b, 1, nullptr).ground.local.c_str());
    STRCMP_EQUAL("[fd00::a]:14550", vehicleLinks(b, 1, nullptr).ground.peer.c_str());
}

TEST(NetworkConfig, BadNetworkTablesAreRejected) {
    expectRejected(networked(kNetwork, "id = 2\n"), "vehicle[2].address",
                   "required when the file has a [network] table");
    expectRejected(networked(kNetwork, "id = 2\naddress = \"qdrone2.local\"\n"),
                   "vehicle[2].address", "not an IPv4 or IPv6 address literal");
    expectRejected(networked(kNetwork, "id = 2\naddress = \"fd00::2\"\n"), "vehicle[2].address",
                   "same family");
    std::string net = kNetwork;
    net.replace(net.find("ground_address = \"192.168.2.10\""), 31, "ground_address = \"gcs\"");
    expectRejected(networked(net), "network.ground_address", "not an IPv4 or IPv6");
    net = kNetwork;
    net.replace(net.find("leader_port = 14551"), 19, "leader_port = 14560");
    expectRejected(networked(net), "network.leader_port", "also binds team_port = 14560");
    // team_port + a follower's id is no port of the leader's any more.
    net = kNetwork;
    net.replace(net.find("leader_port = 14551"), 19, "leader_port = 14562");
    (void)parseBoardConfig(networked(net), "unit.toml");
    // The leader tells its followers apart by address: two vehicles on one
    // address (spelt alike or not) are refused.
    expectRejected(networked(kNetwork, "id = 2\naddress = \"192.168.2.11\"\n"),
                   "vehicle[2].address", "also vehicle 1's address");
    net = kNetwork;
    net.replace(net.find("192.168.2.10"), 12, "fd00::a");
    net.replace(net.find("192.168.2.11"), 12, "fd00::b");
    expectRejected(networked(net, "id = 2\naddress = \"fd00:0:0::b\"\n"), "vehicle[2].address",
                   "also vehicle 1's address");
    net = kNetwork;
    net.replace(net.find("team_port = 14560"), 17, "team_port = 14700");
    expectRejected(networked(net), "network.team_port", "span fewer than 98");
    net = kNetwork;
    net.replace(net.find("ground_port = 14550"), 19, "ground_port = 70000");
    expectRejected(networked(net), "network.ground_port", "must be in [1, 65535]");
    net = kNetwork;
    net.replace(net.find("team_port = 14560"), 17, "team_port = 14560\nspare = 1");
    expectRejected(networked(net), "network.spare", "");
    // An address needs the table.
    expectRejected(test::boardWith("id = 2\n", "id = 2\naddress = \"10.0.0.2\"\n"),
                   "vehicle[2].address", "needs a [network] table");
    expectRejected(test::boardWith("[[vehicle]]", "[realtime]\npriority = 100\n[[vehicle]]"),
                   "realtime.priority", "must be in [1, 99]");
}

TEST(NetworkConfig, TheRuntimeRefusesATeamFileWithoutNetwork) {
    const BoardConfig b = parseBoardConfig(test::kValidBoard, "unit.toml");
    CHECK_FALSE(b.network.present);
    try {
        (void)vehicleLinks(b, 1, nullptr);
        FAIL("expected a ConfigError");
    } catch (const ConfigError& e) {
        CHECK(std::string(e.what()).find("no [network] table") != std::string::npos);
    }
}

// network.key_file (issue 15): the default, an absolute path, a relative one refused.
TEST(NetworkConfig, KeyFileDefaultsToTheEtcPath) {
    const BoardConfig b = parseBoardConfig(networked(), "unit.toml");
    STRCMP_EQUAL("/etc/rigidlift/team.key", b.network.key_file.c_str());
}

TEST(NetworkConfig, KeyFileTakesAnAbsolutePath) {
    std::string network = kNetwork;
    network.insert(network.find("[[vehicle]]"), "key_file = \"/srv/keys/team-a.key\"\n");
    const BoardConfig b = parseBoardConfig(networked(network), "unit.toml");
    STRCMP_EQUAL("/srv/keys/team-a.key", b.network.key_file.c_str());
}

TEST(NetworkConfig, KeyFileRelativePathRefused) {
    std::string network = kNetwork;
    network.insert(network.find("[[vehicle]]"), "key_file = \"team.key\"\n");
    expectRejected(networked(network), "network.key_file", "is not an absolute path");
}
