// The board runtime's role logs (firmware/runtime/role_logs.hpp) with a real
// vehicle of the paper's pair on the simulator's links: which files each role
// writes, the 100 Hz rows (after slot 0) and the leader's attitude rows at
// control.attitude_log_every, the service status of a vehicle on the ground,
// and a full ring counting what it drops instead of blocking.
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>

#include "firmware/config/role_params.hpp"
#include "firmware/role_doubles.hpp"
#include "firmware/runtime/role_logs.hpp"
#include "firmware/vehicle.hpp"
#include "hal/linux/realtime.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
using namespace rigidlift::firmware::runtime;

namespace {

constexpr hal::Nanoseconds kMs = 1'000'000;

// A scratch directory, removed with its files at the end.
struct ScratchDir {
    std::string path;
    ScratchDir() {
        char name[] = "/tmp/rigidlift-role-logs-XXXXXX";
        const char* made = ::mkdtemp(name);
        if (made == nullptr) FAIL("mkdtemp failed");
        path = made;
    }
    ~ScratchDir() {
        for (const char* f : {"flight.csv", "attitude.csv", "follower.csv"})
            ::unlink((path + "/" + f).c_str());
        ::rmdir(path.c_str());
    }
    bool has(const char* name) const { return ::access((path + "/" + name).c_str(), F_OK) == 0; }
    // Lines of a file, its header included.
    int lines(const char* name) const {
        std::ifstream in(path + "/" + name);
        std::string line;
        int n = 0;
        while (std::getline(in, line)) ++n;
        return n;
    }
};

// One vehicle of the pair, on the ground with its links open and unanswered.
struct VehicleRig {
    BoardConfig board = test::pairBoard();
    hal::host::LockstepClock clock{1'000 * kMs};
    test::StillImu imu{clock, control::Mat3::Identity()};
    test::RecordingMotors motors;
    hal::host::SimLinkPair ground{clock, test::instantLink(), 1};
    hal::host::SimLinkPair peer{clock, test::instantLink(), 2};
    std::unique_ptr<Vehicle> vehicle;
    hal::linux_board::PeriodicTimer timer{kMs};  // never started: no misses, no lateness
    std::atomic<std::uint64_t> dropped{0};
    std::unique_ptr<RoleLogs> logs;

    explicit VehicleRig(int index) {
        VehicleParams params = makeVehicleParams(board, board.vehicles[index].id);
        params.leader = test::withTestCredentials(params.leader, 0x5E55'0001);
        params.follower = test::withTestCredentials(params.follower, 0x5E55'0002);
        VehicleIo io;
        io.clock = &clock;
        io.imu = &imu;
        io.motors = &motors;
        io.ground = &ground.a();
        io.peers[0] = &peer.a();
        vehicle = std::make_unique<Vehicle>(params, io);
        logs = makeRoleLogs(*vehicle, board, dropped);
    }
    // `n` ticks of the runtime's per-tick sequence, as flight_runtime.cpp runs it.
    void run(int n) {
        for (int k = 0; k < n; ++k) {
            TickTiming t;
            t.tick = static_cast<std::uint64_t>(k);
            t.start = clock.now();
            t.boot = 1'000 * kMs;
            t.timer = &timer;
            logs->beforeTick(t);
            vehicle->tick();
            logs->afterTick(t);
            clock.advance(kMs);
        }
    }
};

}  // namespace

TEST_GROUP(RoleLogs){};

TEST(RoleLogs, TheLeaderWritesFlightRowsAt100HzAndAttitudeRowsAtItsSetting) {
    VehicleRig rig(0);
    ScratchDir dir;
    std::string error;
    CHECK_TEXT(rig.logs->open(dir.path, error), error.c_str());
    CHECK(dir.has("flight.csv"));
    CHECK(dir.has("attitude.csv"));
    CHECK_FALSE(dir.has("follower.csv"));
    rig.run(100);  // ticks 0..99: slot 0 at ticks 0, 10, ..., 90
    rig.logs->drain(true);
    CHECK(rig.logs->close());
    CHECK_EQUAL(1 + 10, dir.lines("flight.csv"));
    const int every = static_cast<int>(rig.vehicle->leader()->tunables().attitude_log_every);
    CHECK(every >= 1);
    CHECK_EQUAL(1 + (100 + every - 1) / every, dir.lines("attitude.csv"));
    CHECK_EQUAL(0u, rig.dropped.load());
    // Disarmed on the ground: the service says so.
    const ServiceStatus s = rig.logs->serviceStatus();
    CHECK(s.valid);
    STRCMP_EQUAL("disarmed", s.mode);
    CHECK_FALSE(s.armed);
    CHECK_FALSE(s.airborne);
    // The console's status was published at tick 0 with the loop's timing.
    CHECK(rig.logs->latestStatus().timing.measured);
}

TEST(RoleLogs, AFollowerWritesItsOwnRowsOnly) {
    VehicleRig rig(1);
    ScratchDir dir;
    std::string error;
    CHECK_TEXT(rig.logs->open(dir.path, error), error.c_str());
    CHECK(dir.has("follower.csv"));
    CHECK_FALSE(dir.has("flight.csv"));
    CHECK_FALSE(dir.has("attitude.csv"));
    rig.run(35);  // slot 0 at ticks 0, 10, 20, 30
    rig.logs->drain(true);
    CHECK(rig.logs->close());
    CHECK_EQUAL(1 + 4, dir.lines("follower.csv"));
    const ServiceStatus s = rig.logs->serviceStatus();
    CHECK(s.valid);
    STRCMP_EQUAL(followerStateName(rig.vehicle->follower()->status().state), s.mode);
    CHECK_FALSE(s.armed);
    CHECK_FALSE(s.airborne);
    CHECK_FALSE(rig.logs->latestStatus().timing.measured);  // no console on a follower
}

TEST(RoleLogs, LogStopDropsTheRowsWithoutWritingThem) {
    VehicleRig rig(1);
    ScratchDir dir;
    std::string error;
    CHECK_TEXT(rig.logs->open(dir.path, error), error.c_str());
    rig.run(20);
    rig.logs->drain(false);
    rig.run(1);  // tick 0 again: one more row
    rig.logs->drain(true);
    CHECK(rig.logs->close());
    CHECK_EQUAL(1 + 1, dir.lines("follower.csv"));
    CHECK_EQUAL(0u, rig.dropped.load());
}

// The log thread stalled: a ring of 256 rows (2.5 s at 100 Hz) keeps the
// oldest 256 and counts every later row as dropped; the real-time side never waits.
TEST(RoleLogs, AFullRingCountsWhatItDrops) {
    VehicleRig rig(1);
    constexpr int kRows = 300;
    rig.run(10 * kRows);  // one row per 10 ticks, never drained
    CHECK_EQUAL(static_cast<std::uint64_t>(kRows - 256), rig.dropped.load());
}
