// What the team does when one of its processes dies in flight and systemd
// restarts it (Restart=on-failure), in the live SIL: real rigidlift-fw
// processes over loopback UDP, SIGKILL as a crash, the same command line
// started again as the restart (docs/service.md, "When a process dies").
// Each vehicle also writes --status-file, read here during the flight.
#include <time.h>

#include <cmath>
#include <map>
#include <sstream>
#include <string>

#include "firmware/config/board_config.hpp"
#include "live_team.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using test::Csv;

namespace {

const char* kBoard = "board/qdrone-pair-tuned.toml";
const char* kScenario = "board/scenarios/live-hover.toml";

std::string dirFor(const char* tag) {
    return "/tmp/rigidlift-live-" + std::to_string(::getpid()) + "-" + tag;
}

using Status = std::map<std::string, std::string>;

Status readStatus(const std::string& path) {
    Status s;
    std::istringstream in(test::slurp(path));
    std::string key, value;
    while (in >> key >> value) s[key] = value;
    return s;
}

long long realtimeNs() {
    timespec ts{};
    ::clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<long long>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

std::string show(const Status& s) {
    std::string t;
    for (const auto& [k, v] : s) t += k + " " + v + "; ";
    return t;
}

// The status file as the contract has it for a running vehicle in `mode`.
void checkStatus(const Status& s, const char* vehicle, const char* role, const char* mode,
                 const char* armed, const char* airborne) {
    CHECK_EQUAL_TEXT(std::string(vehicle), s.count("vehicle") ? s.at("vehicle") : "",
                     show(s).c_str());
    CHECK_EQUAL_TEXT(std::string(role), s.count("role") ? s.at("role") : "", show(s).c_str());
    CHECK_EQUAL_TEXT(std::string(mode), s.count("mode") ? s.at("mode") : "", show(s).c_str());
    CHECK_EQUAL_TEXT(std::string(armed), s.count("armed") ? s.at("armed") : "", show(s).c_str());
    CHECK_EQUAL_TEXT(std::string(airborne), s.count("airborne") ? s.at("airborne") : "",
                     show(s).c_str());
    // Rewritten about once a second: never older than 1 s plus 1 s for a loaded machine.
    const double age =
        1e-9 *
        static_cast<double>(realtimeNs() - std::stoll(s.count("time_ns") ? s.at("time_ns") : "0"));
    CHECK_TEXT(age >= 0.0 && age < 2.0, std::to_string(age).c_str());
}

// Waits up to `seconds` for the status file at `path` to say `mode`, written after `after_ns`
// (CLOCK_REALTIME); the last one read.
Status waitStatus(const std::string& path, const std::string& mode, long long after_ns,
                  double seconds) {
    const long long end = test::monotonicNs() + static_cast<long long>(seconds * 1e9);
    Status s;
    while (test::monotonicNs() < end) {
        s = readStatus(path);
        if (s.count("mode") && s["mode"] == mode && s.count("time_ns") &&
            std::stoll(s["time_ns"]) > after_ns)
            return s;
        test::sleepSeconds(0.05);
    }
    return s;
}

long firstRow(const Csv& log, const char* column, const std::string& value, long long from_ns) {
    for (std::size_t r = 0; r < log.rows.size(); ++r) {
        if (static_cast<long long>(log.num(r, "clock_ns")) >= from_ns &&
            log.text(r, column) == value)
            return static_cast<long>(r);
    }
    return -1;
}

long long clockAt(const Csv& log, long row) {
    return static_cast<long long>(log.num(static_cast<std::size_t>(row), "clock_ns"));
}

}  // namespace

TEST_GROUP(ProcessDeath){};

// (a) The leader's process killed in the hover: its follower, no longer
// commanded, ramps its thrust down over timeouts.command_hold after
// timeouts.command, then stops its motors. (c) The leader started again
// boots disarmed, and its follower, hearing it, stays with its motors off.
TEST(ProcessDeath, LeaderKilledFollowerRampsDownRestartedLeaderBootsDisarmed) {
    const firmware::BoardConfig b = firmware::loadBoardConfig(test::source(kBoard));
    const std::string dir = dirFor("leaderdeath");
    test::LiveTeam team(test::source(kBoard), test::source(kScenario), {1, 2}, 37000, dir);
    team.addVehicleArgs(1, {"--status-file", dir + "/status-1"});
    team.addVehicleArgs(2, {"--status-file", dir + "/status-2"});
    team.startAll();
    // Hovering: the take-off's min-jerk ends 4 s into the ground station's clock.
    while (test::monotonicNs() < team.groundStationStartedNs() + 7'000'000'000LL)
        test::sleepSeconds(0.05);
    checkStatus(readStatus(dir + "/status-1"), "1", "leader", "flying", "1", "1");
    checkStatus(readStatus(dir + "/status-2"), "2", "follower", "following", "1", "1");

    const long long killed_at = test::monotonicNs();
    team.vehicle(0).signal(SIGKILL);
    LONGS_EQUAL(128 + SIGKILL, team.vehicle(0).wait(2.0));
    // The ramp's end: command + command_hold after the last command; the follower's
    // status file says it within its second.
    const Status stopped = waitStatus(dir + "/status-2", "stopped", realtimeNs(),
                                      b.timeouts.command + b.timeouts.command_hold + 2.0);
    checkStatus(stopped, "2", "follower", "stopped", "0", "0");

    // systemd's restart (RestartSec=1 in the unit would wait 1 s; here at once).
    const long long restarted_at = test::monotonicNs();
    const long long restarted_rt = realtimeNs();
    team.restartVehicle(0, team.vehicleDir(1) + "-restart");
    const Status boot = waitStatus(dir + "/status-1", "disarmed", restarted_rt, 10.0);
    checkStatus(boot, "1", "leader", "disarmed", "0", "0");
    test::sleepSeconds(1.5);
    checkStatus(readStatus(dir + "/status-1"), "1", "leader", "disarmed", "0", "0");
    team.stopAll();
    LONGS_EQUAL_TEXT(0, team.vehicle(0).status(), team.vehicle(0).output().c_str());
    LONGS_EQUAL_TEXT(0, team.vehicle(1).status(), team.vehicle(1).output().c_str());
    // A clean exit removes the status file (no file: not running).
    CHECK_FALSE(std::ifstream(dir + "/status-1").good());

    const Csv f = test::readCsv(team.vehicleDir(2) + "/follower.csv");
    CHECK(f.complete);
    const long before = firstRow(f, "state", "following", killed_at - 30'000'000);
    CHECK_TEXT(before >= 0 && clockAt(f, before) <= killed_at, "the follower was not following");
    const long loss = firstRow(f, "state", "command_loss", killed_at);
    CHECK_TEXT(loss > 0, "no command loss");
    // Nothing between following and command_loss.
    CHECK_EQUAL(std::string("following"), f.text(static_cast<std::size_t>(loss - 1), "state"));
    // The last command came at most one leader tick (1 ms) before the kill;
    // the follower judges it lost timeouts.command later, logs it at the next
    // 100 Hz row (10 ms); 50 ms for a loaded machine. At the earliest, the
    // leader's last command was 10 ms late already.
    const double loss_delay = 1e-9 * static_cast<double>(clockAt(f, loss) - killed_at);
    CHECK_TEXT(loss_delay <= b.timeouts.command + 0.001 + 0.01 + 0.05,
               std::to_string(loss_delay).c_str());
    CHECK_TEXT(loss_delay >= b.timeouts.command - 0.01, std::to_string(loss_delay).c_str());
    // The ramp: f from its last commanded value to zero, linearly over
    // command_hold, zero torques. Tolerance: the loss began up to one row
    // (10 ms, 0.5 % of 2 s) before its first row, and the last following
    // row's f may differ from the last command's by the hover's 10 ms
    // variation (2 % of the hover thrust).
    const double f0 = f.num(static_cast<std::size_t>(loss - 1), "f");
    CHECK(f0 > 1.0);  // a share of the team's weight, N
    const long long loss_ns = clockAt(f, loss);
    const long stop = firstRow(f, "state", "stopped", loss_ns);
    CHECK_TEXT(stop > loss, "the ramp never ended");
    for (long r = loss; r < stop; ++r) {
        const double elapsed = 1e-9 * static_cast<double>(clockAt(f, r) - loss_ns);
        const double expected = f0 * std::max(0.0, 1.0 - elapsed / b.timeouts.command_hold);
        const double got = f.num(static_cast<std::size_t>(r), "f");
        CHECK_TEXT(std::abs(got - expected) <= 0.005 * f0 + 0.02 * f0,
                   (std::to_string(elapsed) + " s: " + std::to_string(got) + " N, expected " +
                    std::to_string(expected))
                       .c_str());
        for (const char* t : {"tx", "ty", "tz"})
            CHECK(f.num(static_cast<std::size_t>(r), t) == 0.0);
    }
    const double ramp = 1e-9 * static_cast<double>(clockAt(f, stop) - loss_ns);
    CHECK_TEXT(std::abs(ramp - b.timeouts.command_hold) <= 0.01 + 0.05,
               std::to_string(ramp).c_str());
    // After the ramp, and after the restarted leader came up: motors off for good.
    bool idle_seen = false;
    for (std::size_t r = static_cast<std::size_t>(stop); r < f.rows.size(); ++r) {
        CHECK(f.num(r, "f") == 0.0);
        const std::string& state = f.text(r, "state");
        CHECK_TEXT(state == "stopped" || state == "idle", state.c_str());
        if (clockAt(f, static_cast<long>(r)) > restarted_at && state == "idle") idle_seen = true;
    }
    // The follower hears the restarted leader (disarmed commands: idle).
    CHECK_TEXT(idle_seen, "the follower never heard the restarted leader");
    // The restarted leader: disarmed in every row of its log.
    const Csv l = test::readCsv(team.vehicleDir(1) + "-restart/flight.csv");
    CHECK(l.rows.size() > 100);
    for (std::size_t r = 0; r < l.rows.size(); ++r)
        CHECK_EQUAL(std::string("disarmed"), l.text(r, "mode"));
    std::printf("\n  leader killed: follower command_loss %.3f s after the kill, ramp %.3f s\n",
                loss_delay, ramp);
}

// (b) A follower's process killed in the hover: the leader goes to failsafe
// (the descent at land_speed) within timeouts.follower. (c) The follower
// started again while the leader descends: it boots awaiting_disarm and keeps
// its motors off through the descent, whatever the leader asks of it
// (docs/service.md says why), until the leader has landed and disarmed. The
// leader says so in its status file.
TEST(ProcessDeath, FollowerKilledLeaderFailsafeRestartedFollowerStaysOffUntilTheTeamDisarms) {
    const firmware::BoardConfig b = firmware::loadBoardConfig(test::source(kBoard));
    const std::string dir = dirFor("followerdeath");
    test::LiveTeam team(test::source(kBoard), test::source(kScenario), {1, 2}, 38000, dir);
    team.addVehicleArgs(1, {"--status-file", dir + "/status-1"});
    team.addVehicleArgs(2, {"--status-file", dir + "/status-2"});
    team.startAll();
    while (test::monotonicNs() < team.groundStationStartedNs() + 7'000'000'000LL)
        test::sleepSeconds(0.05);
    const long long killed_at = test::monotonicNs();
    team.vehicle(1).signal(SIGKILL);
    LONGS_EQUAL(128 + SIGKILL, team.vehicle(1).wait(2.0));
    test::sleepSeconds(0.3);  // the leader is in failsafe by then (timeouts.follower 0.1 s)
    const long long restarted_at = test::monotonicNs();
    team.restartVehicle(1, team.vehicleDir(2) + "-restart");
    // The descent from 0.6 m at land_speed, then 1 s to be judged landed.
    const double descent = 0.6 / b.timeouts.land_speed + 1.0;
    const Status landed = waitStatus(dir + "/status-1", "disarmed", realtimeNs(), descent + 5.0);
    checkStatus(landed, "1", "leader", "disarmed", "0", "0");
    checkStatus(waitStatus(dir + "/status-2", "idle", realtimeNs() - 1'000'000'000LL, 3.0), "2",
                "follower", "idle", "0", "0");
    team.stopAll();
    LONGS_EQUAL_TEXT(0, team.vehicle(0).status(), team.vehicle(0).output().c_str());
    LONGS_EQUAL_TEXT(0, team.vehicle(1).status(), team.vehicle(1).output().c_str());

    const Csv l = test::readCsv(team.vehicleDir(1) + "/flight.csv");
    const long failsafe = firstRow(l, "mode", "failsafe", killed_at);
    CHECK_TEXT(failsafe > 0 && l.text(static_cast<std::size_t>(failsafe - 1), "mode") == "flying",
               "the leader did not go from flying to failsafe");
    // As LiveFlights.FollowerProcessKilledBringsTheLeaderToFailsafe: lost
    // timeouts.follower after the last health message (100 Hz: up to 10 ms
    // before the kill), judged at the next 100 Hz slot (10 ms), logged in the
    // next row (10 ms); 50 ms for the load.
    const double failsafe_delay = 1e-9 * static_cast<double>(clockAt(l, failsafe) - killed_at);
    CHECK_TEXT(failsafe_delay <= b.timeouts.follower + 0.03 + 0.05,
               std::to_string(failsafe_delay).c_str());
    CHECK_TEXT(failsafe_delay >= b.timeouts.follower - 0.011,
               std::to_string(failsafe_delay).c_str());

    // The restarted follower booted while its leader flew the failsafe
    // descent and asked the dead vehicle for its full thrust: its motors stay
    // off (awaiting_disarm) until it hears the leader disarmed, motors off,
    // after the landing (FollowerMachine's boot latch). It never followed.
    const Csv f = test::readCsv(team.vehicleDir(2) + "-restart/follower.csv");
    CHECK(f.rows.size() > 10);
    CHECK_EQUAL(std::string("awaiting_disarm"), f.text(0, "state"));
    CHECK_EQUAL(-1L, firstRow(f, "state", "following", 0));
    const long released = firstRow(f, "state", "idle", 0);
    CHECK_TEXT(released > 0, "the restarted follower never heard the team disarmed");
    for (long r = 0; r < released; ++r) {
        CHECK_EQUAL(std::string("awaiting_disarm"), f.text(static_cast<std::size_t>(r), "state"));
        DOUBLES_EQUAL(0.0, f.num(static_cast<std::size_t>(r), "f"), 0.0);
    }
    // It was released only once the leader had landed and disarmed.
    const long long released_ns = clockAt(f, released);
    const long disarmed_row = firstRow(l, "mode", "disarmed", killed_at);
    CHECK(disarmed_row > 0);
    CHECK_TEXT(clockAt(l, disarmed_row) <= released_ns,
               "the restarted follower was released before the leader disarmed");
    std::printf(
        "\n  follower killed: leader failsafe %.3f s after the kill; restarted follower "
        "(first row %.3f s after its restart) kept its motors off, released %.3f s after "
        "the leader disarmed\n",
        failsafe_delay, 1e-9 * static_cast<double>(clockAt(f, 0) - restarted_at),
        1e-9 * static_cast<double>(released_ns - clockAt(l, disarmed_row)));
    const Csv world = test::readCsv(dir + "/world.csv");
    CHECK(world.rows.size() > 0);
    std::printf("  world: crashed %g at the end, z %.3f m\n",
                world.num(world.rows.size() - 1, "crashed"), world.num(world.rows.size() - 1, "z"));
}
