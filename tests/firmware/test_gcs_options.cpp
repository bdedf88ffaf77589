// rigidlift-gcs's command line (firmware/gcs/gcs_options.hpp) and its prompt
// lines (firmware/gcs/operator_line.hpp).
#include <cmath>
#include <string>
#include <vector>

#include "firmware/config/config_error.hpp"
#include "firmware/gcs/gcs_options.hpp"
#include "firmware/gcs/operator_line.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

GcsOptionsResult parse(const std::vector<std::string>& args) {
    return parseGcsOptions(args);
}

void expectError(const std::vector<std::string>& args, const std::string& reason) {
    const GcsOptionsResult r = parse(args);
    std::string line;
    for (const std::string& a : args) line += a + " ";
    const std::string context = line + "-> message was: '" + r.message + "'";
    CHECK_FALSE_TEXT(r.run, context.c_str());
    CHECK_EQUAL_TEXT(kExitBadInput, r.exit_code, context.c_str());
    CHECK_TEXT(r.message.rfind("rigidlift-gcs: ", 0) == 0, context.c_str());
    CHECK_TEXT(r.message.find(reason) != std::string::npos, context.c_str());
}

}  // namespace

TEST_GROUP(GcsOptions){};

TEST(GcsOptions, WorldDefaultsToWorldMocap) {
    const GcsOptionsResult r = parse({"--board", "b.toml", "--world", "127.0.0.1:30000"});
    CHECK_TEXT(r.run, r.message.c_str());
    const GcsOptions& o = r.options;
    STRCMP_EQUAL("b.toml", o.board.c_str());
    CHECK(o.scenario.empty());
    CHECK(o.leader.empty());
    CHECK(o.world_given);
    STRCMP_EQUAL("127.0.0.1", o.world.host.c_str());
    CHECK_EQUAL(30000, o.world.world_port);
    CHECK(o.mocap == MocapKind::kWorld);
    DOUBLES_EQUAL(1.0, o.status_period, 0.0);
}

TEST(GcsOptions, EveryOption) {
    const GcsOptionsResult r = parse(
        {"--board", "b.toml", "--scenario", "s.toml", "--leader", "[::1]:14551", "--mocap", "none",
         "--world", "127.0.0.1:20000", "--status-period", "0.25", "--key-file", "/srv/team.key"});
    CHECK_TEXT(r.run, r.message.c_str());
    STRCMP_EQUAL("/srv/team.key", r.options.key_file.c_str());
    STRCMP_EQUAL("s.toml", r.options.scenario.c_str());
    STRCMP_EQUAL("[::1]:14551", r.options.leader.c_str());
    STRCMP_EQUAL("127.0.0.1", r.options.world.host.c_str());
    CHECK_EQUAL(20000, r.options.world.world_port);
    CHECK(r.options.mocap == MocapKind::kNone);
    DOUBLES_EQUAL(0.25, r.options.status_period, 0.0);
}

TEST(GcsOptions, HelpExitsZero) {
    const GcsOptionsResult r = parse({"--help"});
    CHECK_FALSE(r.run);
    CHECK_EQUAL(0, r.exit_code);
    CHECK(r.message.find("--mocap") != std::string::npos);
}

TEST(GcsOptions, BadCommandLinesSayWhy) {
    expectError({}, "--board is required");
    expectError({"--board", "b.toml"}, "without --world there is no motion-capture source");
    expectError({"--board", "b.toml", "--mocap", "natnet", "--world", "127.0.0.1:30000"},
                "--mocap natnet: unknown motion-capture source; available: world");
    expectError({"--board", "b.toml", "--mocap", "vrpn"}, "not implemented yet");
    expectError({"--board", "b.toml", "--mocap", "world"}, "--mocap world needs --world");
    expectError({"--board", "b.toml", "--world", "localhost:30000"},
                "the world server serves 127.0.0.1");
    expectError({"--board", "b.toml", "--world", "[::1]:30000"},
                "the world server serves 127.0.0.1");
    // Nine blocks of 100 above P + 100: P + 999 <= 65535.
    expectError({"--board", "b.toml", "--world", "127.0.0.1:64537"}, "the port must be 1..64536");
    CHECK(parse({"--board", "b.toml", "--world", "127.0.0.1:64536"}).run);
    expectError({"--board", "b.toml", "--world", "127.0.0.1"}, "the port must be 1..64536");
    expectError({"--board", "b.toml", "--mocap", "none", "--leader", "10.0.0.1:99999"},
                "port must be 0..65535");
    expectError({"--board", "b.toml", "--mocap", "none", "--status-period", "-1"},
                "must be in [0, 3600] s");
    expectError({"--board", "b.toml", "--mocap", "none", "--status-period", "soon"},
                "--status-period");
    expectError({"--board", "b.toml", "--mocap", "none", "--speed", "3"}, "--speed");
}

TEST_GROUP(OperatorLine){};

TEST(OperatorLine, CommandsAndWords) {
    const struct {
        const char* text;
        link::Command command;
    } cases[] = {{"arm", link::Command::kArm},
                 {"  takeoff\t", link::Command::kTakeoff},
                 {"land # now", link::Command::kLand},
                 {"disarm\r", link::Command::kDisarm},
                 {"kill", link::Command::kKill}};
    for (const auto& c : cases) {
        const OperatorLineResult r = parseOperatorLine(c.text);
        CHECK_TEXT(r.ok, c.text);
        CHECK_TEXT(r.line.action == OperatorAction::kCommand, c.text);
        CHECK_TEXT(r.line.command == c.command, c.text);
    }
    CHECK(parseOperatorLine("status").line.action == OperatorAction::kStatus);
    CHECK(parseOperatorLine("quit").line.action == OperatorAction::kQuit);
    const OperatorLineResult empty = parseOperatorLine("   # a comment");
    CHECK(empty.ok);
    CHECK(empty.line.action == OperatorAction::kNothing);
}

TEST(OperatorLine, Goto) {
    const OperatorLineResult r = parseOperatorLine("goto 1.5 -2 0.6 -1.25e0");
    CHECK_TEXT(r.ok, r.error.c_str());
    CHECK(r.line.action == OperatorAction::kGoto);
    DOUBLES_EQUAL(1.5, r.line.position.x(), 0.0);
    DOUBLES_EQUAL(-2.0, r.line.position.y(), 0.0);
    DOUBLES_EQUAL(0.6, r.line.position.z(), 0.0);
    DOUBLES_EQUAL(-1.25, r.line.yaw, 0.0);
}

TEST(OperatorLine, BadLinesSayWhy) {
    const struct {
        const char* text;
        const char* reason;
    } cases[] = {
        {"amr", "unknown command \"amr\": expected arm, takeoff"},
        {"ARM", "unknown command \"ARM\""},
        {"arm now", "\"arm\" takes no arguments (got 1)"},
        {"quit 1 2", "\"quit\" takes no arguments (got 2)"},
        {"goto 1 2 3", "goto takes 4 numbers X Y Z YAW (m, m, m, rad), got 3"},
        {"goto 1 2 3 4 5", "got 5"},
        {"goto 1 two 3 0", "goto: Y \"two\" is not a finite number"},
        {"goto 1 2 0.5m 0", "goto: Z \"0.5m\" is not a finite number"},
        {"goto nan 0 1 0", "goto: X \"nan\" is not a finite number"},
        {"goto 0 0 inf 0", "goto: Z \"inf\" is not a finite number"},
        {"goto 101 0 1 0", "X = 101 m is outside [-100, 100] m"},
        {"goto 0 0 -0.1 0", "Z = -0.1 m is outside [0, 20] m"},
        {"goto 0 0 1 13", "YAW = 13 rad is outside [-4 pi, 4 pi]"},
    };
    for (const auto& c : cases) {
        const OperatorLineResult r = parseOperatorLine(c.text);
        const std::string context = std::string(c.text) + " -> '" + r.error + "'";
        CHECK_FALSE_TEXT(r.ok, context.c_str());
        CHECK_TEXT(r.error.find(c.reason) != std::string::npos, context.c_str());
    }
}
