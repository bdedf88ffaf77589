// rigidlift-gcs as a real process on real UDP sockets: it streams
// GroundToLeader at 100 Hz to the --leader endpoint (a socket this test owns),
// a typed `arm` arrives as a GroundCommand, a bad line is reported and
// survived, SIGTERM exits 0; with --scenario it plays the operator and exits 1
// when no leader ever answered.
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/config/board_config.hpp"
#include "firmware/config/network_config.hpp"
#include "firmware/config/team_key.hpp"
#include "firmware/link_protocol.hpp"
#include "hal/host/world_wire.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/udp_link.hpp"

#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
using hal::Nanoseconds;
using hal::linux_board::UdpLink;

namespace {

constexpr Nanoseconds kMs = 1'000'000;
const std::string kBoard = rigidlift::test::testDataPath("board/qdrone-pair.toml");

std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// A world port whose loopback blocks no other test uses: the world-server
// tests (sil_tests) take 26000-27999, the live tests 30000-34999 (run alone),
// and ctest runs firmware_tests beside sil_tests.
int worldPort() {
    return 40000 + 100 * static_cast<int>(::getpid() % 240);
}

// A throw-away team key for every gcs of this test program (removed at exit).
// Plain arrays: a function-local static std::string would be heap that
// CppUTest's leak check counts against the first test that made it.
std::string sharedKeyFile() {
    struct KeyDir {
        char dir[40] = "/tmp/rigidlift-gcs-key-XXXXXX";
        char key[64] = {};
        KeyDir() {
            if (::mkdtemp(dir) == nullptr) return;
            std::snprintf(key, sizeof key, "%s/team.key", dir);
            writeNewTeamKeyFile(key, randomTeamKey());
        }
        ~KeyDir() {
            ::unlink(key);
            ::rmdir(dir);
        }
    };
    static const KeyDir k;
    return k.key;
}

struct Gcs {
    pid_t pid = -1;
    int stdin_fd = -1;
    std::string out_path, err_path;

    // `add_key`: --key-file sharedKeyFile() after `args`.
    Gcs(const std::vector<std::string>& args, const std::string& tag, bool add_key = true) {
        std::vector<std::string> all = args;
        if (add_key) all.insert(all.end(), {"--key-file", sharedKeyFile()});
        const std::string dir = "/tmp/rigidlift-gcs-test-" + std::to_string(::getpid());
        ::mkdir(dir.c_str(), 0755);
        out_path = dir + "/" + tag + ".out";
        err_path = dir + "/" + tag + ".err";
        int fds[2];
        if (::pipe(fds) != 0) return;
        pid = ::fork();
        if (pid == 0) {
            ::dup2(fds[0], 0);
            ::close(fds[1]);
            std::freopen(out_path.c_str(), "w", stdout);
            std::freopen(err_path.c_str(), "w", stderr);
            std::vector<char*> argv;
            std::vector<std::string> copy = rigidlift::test::testProgramArgv("rigidlift-gcs");
            copy.insert(copy.end(), all.begin(), all.end());
            for (std::string& a : copy) argv.push_back(a.data());
            argv.push_back(nullptr);
            ::execvp(argv[0], argv.data());
            ::_exit(127);
        }
        ::close(fds[0]);
        stdin_fd = fds[1];
    }
    void type(const std::string& line) const {
        const ssize_t n = ::write(stdin_fd, line.data(), line.size());
        (void)n;
    }
    // Exit status, or -1 when it did not exit within `timeout` (then killed).
    int wait(Nanoseconds timeout) {
        const hal::linux_board::MonotonicClock clock;
        const Nanoseconds end = clock.now() + timeout;
        int status = 0;
        while (clock.now() < end) {
            if (::waitpid(pid, &status, WNOHANG) == pid) {
                pid = -1;
                return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
            }
            ::usleep(5000);
        }
        return -1;
    }
    ~Gcs() {
        if (stdin_fd >= 0) ::close(stdin_fd);
        if (pid > 0) {
            ::kill(pid, SIGKILL);
            ::waitpid(pid, nullptr, 0);
        }
    }
};

// Everything decodable from `link` until `until` (monotonic ns).
std::vector<link::DecodeResult> collect(UdpLink& link, std::uint64_t team_hash, Nanoseconds until) {
    const hal::linux_board::MonotonicClock clock;
    std::vector<link::DecodeResult> out;
    std::array<std::uint8_t, link::kMaxDatagramSize> buffer{};
    while (clock.now() < until) {
        const int n = link.receive(buffer);
        if (n <= 0) {
            ::usleep(500);
            continue;
        }
        out.push_back(link::decodeUnverified(
            std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)), team_hash));
    }
    return out;
}

}  // namespace

TEST_GROUP(GcsProcess){};

TEST(GcsProcess, StreamsAt100HzAndSendsATypedArm) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    const BoardConfig board = loadBoardConfig(kBoard);
    const std::uint64_t hash = link::teamFileHash(board.text);
    const int world = worldPort();
    // The gcs binds the ground station's loopback port: world + 100 * (slot 0 + 1)
    // + (ground_port - lowest port of the file) = world + 100 (network_config.hpp).
    std::string error;
    auto leader = UdpLink::open("127.0.0.1:0", "127.0.0.1:" + std::to_string(world + 100), error);
    CHECK_TEXT(leader.has_value(), error.c_str());
    Gcs gcs(
        {"--board", kBoard, "--world", "127.0.0.1:" + std::to_string(world), "--mocap", "none",
         "--leader", "127.0.0.1:" + std::to_string(leader->localPort()), "--status-period", "0"},
        "stream");
    const hal::linux_board::MonotonicClock clock;
    // Start-up (sanitizer build) and then 1.5 s of stream.
    std::vector<link::DecodeResult> got;
    const Nanoseconds give_up = clock.now() + 10'000 * kMs;
    while (got.empty() && clock.now() < give_up)
        got = collect(*leader, hash, clock.now() + 50 * kMs);
    CHECK_TEXT(!got.empty(), slurp(gcs.err_path).c_str());
    const auto more = collect(*leader, hash, clock.now() + 1500 * kMs);
    got.insert(got.end(), more.begin(), more.end());

    // Count by the sender's timestamps (the same CLOCK_MONOTONIC), so this
    // test's own scheduling does not matter: one second after the first
    // GroundToLeader there must be 100, one per 10 ms. +1 for where the
    // window falls between two sends; -5 for up to 50 ms in which the gcs
    // does not run at all (a stall of this shared 2-core machine under the
    // sanitizers: a 100 Hz slot missed by more than a period is skipped, not
    // bunched up).
    Nanoseconds first = -1;
    int in_window = 0;
    std::uint32_t previous_sequence = 0;
    int sequence_gaps = 0;
    for (const link::DecodeResult& d : got) {
        CHECK_TEXT(d.ok(), link::toString(d.status));
        const auto* g = d.get<link::GroundToLeader>();
        if (g == nullptr) continue;
        CHECK_EQUAL(link::kGroundStationId, d.header.sender_id);
        CHECK_FALSE(g->mocap_valid);  // --mocap none
        DOUBLES_EQUAL(0.0, g->ref_position[2], 0.0);
        if (first < 0) {
            first = d.header.timestamp;
        } else if (d.header.sequence != previous_sequence + 1) {
            ++sequence_gaps;
        }
        previous_sequence = d.header.sequence;
        if (d.header.timestamp - first < 1000 * kMs) ++in_window;
    }
    CHECK_EQUAL(0, sequence_gaps);  // loopback loses nothing
    CHECK_TEXT(in_window >= 95 && in_window <= 101, std::to_string(in_window).c_str());

    gcs.type("gotoo 1 2\n");
    gcs.type("arm\n");
    const auto after = collect(*leader, hash, clock.now() + 1000 * kMs);
    int arms = 0, streamed = 0;
    std::set<std::uint32_t> sequences;
    for (const link::DecodeResult& d : after) {
        if (d.get<link::GroundToLeader>() != nullptr) ++streamed;
        const auto* c = d.get<link::GroundCommand>();
        if (c == nullptr) continue;
        CHECK(c->command == link::Command::kArm);
        sequences.insert(c->command_sequence);
        ++arms;
    }
    // One command, repeated for 0.2 s at 100 Hz with one command_sequence.
    CHECK_EQUAL(20, arms);
    CHECK_EQUAL(1u, sequences.size());
    CHECK_TEXT(streamed >= 90, std::to_string(streamed).c_str());  // the bad line stopped nothing

    ::kill(gcs.pid, SIGTERM);
    CHECK_EQUAL(0, gcs.wait(3000 * kMs));
    const std::string err = slurp(gcs.err_path);
    CHECK_TEXT(
        err.find("stdin line 1: \"gotoo 1 2\": unknown command \"gotoo\"") != std::string::npos,
        err.c_str());
}

TEST(GcsProcess, ScenarioOperatorArmsEveryHalfSecondUntilItsKillAndExits1WithoutTelemetry) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    // kill.toml: 4 s, a kill event at 2 s. Nobody answers, so the team never
    // reports armed: arm at 0, 0.5, 1.0 and 1.5 s (command sequences 1-4),
    // the kill at 2.0 s (5) ends the automatic arming; exit 1 at 4 s.
    const BoardConfig board = loadBoardConfig(kBoard);
    const std::uint64_t hash = link::teamFileHash(board.text);
    const int world = worldPort();  // the previous test's gcs has exited
    std::string error;
    auto leader = UdpLink::open("127.0.0.1:0", "127.0.0.1:" + std::to_string(world + 100), error);
    CHECK_TEXT(leader.has_value(), error.c_str());
    Gcs gcs({"--board", kBoard, "--scenario",
             rigidlift::test::testDataPath("board/scenarios/kill.toml"), "--world",
             "127.0.0.1:" + std::to_string(world), "--mocap", "none", "--leader",
             "127.0.0.1:" + std::to_string(leader->localPort()), "--status-period", "0"},
            "scenario");
    const hal::linux_board::MonotonicClock clock;
    const auto got = collect(*leader, hash, clock.now() + 6000 * kMs);
    const int status = gcs.wait(5000 * kMs);
    CHECK_EQUAL(1, status);
    Nanoseconds start = -1;
    std::vector<std::pair<std::uint32_t, Nanoseconds>> firsts;  // sequence, first send time
    std::vector<link::Command> kinds;
    for (const link::DecodeResult& d : got) {
        if (d.get<link::GroundToLeader>() != nullptr && start < 0) start = d.header.timestamp;
        const auto* c = d.get<link::GroundCommand>();
        if (c == nullptr) continue;
        if (!firsts.empty() && firsts.back().first == c->command_sequence) continue;
        firsts.emplace_back(c->command_sequence, d.header.timestamp);
        kinds.push_back(c->command);
    }
    CHECK_EQUAL(5u, firsts.size());
    for (std::size_t k = 0; k < firsts.size() && k < 5; ++k) {
        CHECK_EQUAL(k + 1, firsts[k].first);
        // Due at 0.5 s steps from the scenario's start (the first stream
        // datagram, stamped microseconds after it: -1 ms); sent in the next
        // 100 Hz slot, so up to 10 ms later (+10 ms for scheduling).
        const Nanoseconds due = static_cast<Nanoseconds>(k) * 500 * kMs;
        const Nanoseconds at = firsts[k].second - start;
        CHECK_TEXT(at >= due - kMs && at <= due + 20 * kMs, std::to_string(at).c_str());
        CHECK(kinds[k] == (k < 4 ? link::Command::kArm : link::Command::kKill));
    }
    const std::string err = slurp(gcs.err_path);
    CHECK_TEXT(err.find("no telemetry from the leader") != std::string::npos, err.c_str());
}

TEST(GcsProcess, WorldMocapStartsTheStreamAndIsForwarded) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    namespace wire = rigidlift::hal::host::wire;
    const BoardConfig board = loadBoardConfig(kBoard);
    const std::uint64_t hash = link::teamFileHash(board.text);
    const int world_port = worldPort();
    const LoopbackMap map{"127.0.0.1", world_port};
    std::string error;
    auto leader =
        UdpLink::open("127.0.0.1:0", "127.0.0.1:" + std::to_string(world_port + 100), error);
    CHECK_TEXT(leader.has_value(), error.c_str());
    // This test plays the world's end of the ground station's world link.
    auto world = UdpLink::open(worldLinkServerEndpoint(map, kGroundSlot),
                               worldLinkClientEndpoint(map, kGroundSlot), error);
    CHECK_TEXT(world.has_value(), error.c_str());
    Gcs gcs({"--board", kBoard, "--world", "127.0.0.1:" + std::to_string(world_port), "--leader",
             "127.0.0.1:" + std::to_string(leader->localPort()), "--status-period", "0"},
            "world");
    const hal::linux_board::MonotonicClock clock;
    std::array<std::uint8_t, wire::kMaxSize> buffer{};
    // StartFrames, one per 100 ms: wait for the first, then count 1 s of them
    // by arrival (+-1 for the window, -1 for scheduling).
    auto countStarts = [&](Nanoseconds until) {
        int starts = 0;
        while (clock.now() < until) {
            const int n = world->receive(buffer);
            if (n <= 0) {
                ::usleep(500);
                continue;
            }
            wire::StartFrame s;
            s.slot = 7;
            if (wire::decode(std::span<const std::uint8_t>(buffer.data(), std::size_t(n)), s) ==
                    wire::Status::kOk &&
                s.slot == 0)
                ++starts;
        }
        return starts;
    };
    const Nanoseconds give_up = clock.now() + 10'000 * kMs;
    while (countStarts(clock.now() + 20 * kMs) == 0 && clock.now() < give_up) {
    }
    const int starts = countStarts(clock.now() + 1000 * kMs);
    CHECK_TEXT(starts >= 9 && starts <= 11, std::to_string(starts).c_str());
    // Not a datagram to the leader before the world has started.
    CHECK_EQUAL(0u, collect(*leader, hash, clock.now() + 10 * kMs).size());

    // The world starts: frames at 100 Hz for 0.5 s, C at (0.5, -0.25, 0.02), yaw 0.3.
    wire::MocapFrame frame;
    frame.position = {0.5, -0.25, 0.02};
    frame.yaw = 0.3;
    std::vector<link::DecodeResult> got;
    for (int k = 0; k < 50; ++k) {
        frame.world_time = k * 10 * kMs;
        const std::size_t size = wire::encode(frame, buffer);
        CHECK(world->send(std::span<const std::uint8_t>(buffer.data(), size)));
        const auto some = collect(*leader, hash, clock.now() + 10 * kMs);
        got.insert(got.end(), some.begin(), some.end());
    }
    int streamed = 0;
    for (const link::DecodeResult& d : got) {
        const auto* g = d.get<link::GroundToLeader>();
        if (g == nullptr) continue;
        ++streamed;
        CHECK(g->mocap_valid);
        DOUBLES_EQUAL(0.5, g->mocap_position[0], 0.0);
        DOUBLES_EQUAL(-0.25, g->mocap_position[1], 0.0);
        DOUBLES_EQUAL(0.3, g->mocap_yaw, 0.0);
        // Frames and sends both at 100 Hz: a fix is at most 10 ms old when
        // sent, +20 ms for scheduling on this shared machine.
        CHECK_TEXT(g->mocap_age >= 0 && g->mocap_age <= 30 * kMs,
                   std::to_string(g->mocap_age).c_str());
        // The prompt's reference rests where the team stands (the first fix).
        DOUBLES_EQUAL(0.5, g->ref_position[0], 0.0);
        DOUBLES_EQUAL(0.02, g->ref_position[2], 0.0);
        DOUBLES_EQUAL(0.3, g->ref_yaw, 0.0);
    }
    CHECK_TEXT(streamed >= 40, std::to_string(streamed).c_str());  // 0.5 s at 100 Hz, -10 %
    ::kill(gcs.pid, SIGINT);
    CHECK_EQUAL(0, gcs.wait(3000 * kMs));
}

// The team key (issue 15): read right after the team file; a world-readable
// or missing one is refused with its path and reason, exit 2, before any link.
TEST(GcsProcess, RefusesAMissingOrWorldReadableTeamKey) {
    char pattern[] = "/tmp/rigidlift-gcs-badkey-XXXXXX";
    const std::string dir = ::mkdtemp(pattern);
    const std::string key = dir + "/team.key";
    writeNewTeamKeyFile(key, randomTeamKey());
    ::chmod(key.c_str(), 0644);
    {
        Gcs gcs({"--board", kBoard, "--mocap", "none", "--key-file", key}, "key644", false);
        LONGS_EQUAL(2, gcs.wait(10'000 * kMs));
        const std::string err = slurp(gcs.err_path);
        CHECK_TEXT(err.find("rigidlift-gcs: " + key +
                            ": mode 0644 lets every user read the team key") != std::string::npos,
                   err.c_str());
    }
    {
        Gcs gcs({"--board", kBoard, "--mocap", "none", "--key-file", dir + "/none.key"}, "nokey",
                false);
        LONGS_EQUAL(2, gcs.wait(10'000 * kMs));
        const std::string err = slurp(gcs.err_path);
        CHECK_TEXT(err.find(dir + "/none.key: no team key file") != std::string::npos, err.c_str());
    }
    std::remove(key.c_str());
    ::rmdir(dir.c_str());
}
