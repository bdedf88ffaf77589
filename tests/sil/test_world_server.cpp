// The live SIL's world server over real UDP on loopback, with test clients
// standing in for the ground station and the vehicles' processes: nothing
// moves before the ground station's StartFrame, then one IMU frame per 1 ms
// step and a motion-capture frame on the 100 Hz grid; a vehicle whose motor
// frames stop has its rotors stopped by the ESC timeout (0.1 s). Ports from
// 26000 up are this file's own.
#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <thread>

#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/network_config.hpp"
#include "firmware/sil/scenario.hpp"
#include "firmware/sil/world_server.hpp"
#include "hal/host/world_wire.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/udp_link.hpp"
#include "sil/sim_run.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
namespace wire = rigidlift::hal::host::wire;
using hal::linux_board::UdpLink;

namespace {

hal::Nanoseconds now() {
    return hal::linux_board::MonotonicClock().now();
}

UdpLink client(int port, int slot) {
    const LoopbackMap map{"127.0.0.1", port};
    std::string error;
    std::optional<UdpLink> l = UdpLink::open(worldLinkClientEndpoint(map, slot),
                                             worldLinkServerEndpoint(map, slot), error);
    if (!l) FAIL(error.c_str());
    return std::move(*l);
}

template <typename Frame>
void sendFrame(UdpLink& link, const Frame& f) {
    std::array<std::uint8_t, wire::kMaxSize> b{};
    link.send(std::span(b.data(), wire::encode(f, b)));
}

// The server on its own thread, stopped and joined by the destructor.
struct Running {
    sil::WorldServer& server;
    std::atomic<bool> stop{false};
    std::thread thread;
    explicit Running(sil::WorldServer& s)
        : server(s), thread([this] { server.run(1e6, stop, nullptr); }) {}
    void join() {
        stop = true;
        if (thread.joinable()) thread.join();
    }
    ~Running() { join(); }
};

struct Received {
    int imu = 0, mocap = 0, other = 0;
    wire::ImuFrame first_imu, last_imu;
    wire::MocapFrame last_mocap;
};

// Reads everything arriving on the vehicle and ground links for `seconds`.
void listen(UdpLink& vehicle, UdpLink& ground, double seconds, Received& r) {
    std::array<std::uint8_t, wire::kMaxSize> b{};
    const hal::Nanoseconds until = now() + static_cast<hal::Nanoseconds>(seconds * 1e9);
    while (now() < until) {
        int n;
        while ((n = vehicle.receive(b)) > 0) {
            wire::ImuFrame f;
            if (wire::decode(std::span(b.data(), static_cast<std::size_t>(n)), f) !=
                wire::Status::kOk) {
                ++r.other;
                continue;
            }
            if (r.imu == 0) r.first_imu = f;
            r.last_imu = f;
            ++r.imu;
        }
        while ((n = ground.receive(b)) > 0) {
            wire::MocapFrame f;
            if (wire::decode(std::span(b.data(), static_cast<std::size_t>(n)), f) !=
                wire::Status::kOk) {
                ++r.other;
                continue;
            }
            r.last_mocap = f;
            ++r.mocap;
        }
        std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
}

}  // namespace

TEST_GROUP(WorldServer) {
    BoardConfig board;
    sil::Scenario scenario;
    void setup() override {
        board = loadBoardConfig(test::source("board/qdrone-pair.toml"));
        scenario =
            sil::loadScenario(test::source("board/scenarios/hover.toml"), test::idsOf(board));
    }
};

TEST(WorldServer, WaitsForTheStartFrameThenStepsInRealTime) {
    const int port = 26000;
    sil::WorldServer server(board, scenario, 1, port);
    UdpLink ground = client(port, kGroundSlot);
    UdpLink vehicle = client(port, vehicleSlot(0));
    Running running(server);

    Received before;
    listen(vehicle, ground, 0.2, before);
    CHECK_EQUAL(0, before.imu);
    CHECK_EQUAL(0, before.mocap);

    // Foreign datagrams on the vehicle's link: another slot's motor frame and
    // garbage, both counted and dropped.
    wire::MotorFrame wrong;
    wrong.slot = 2;
    sendFrame(vehicle, wrong);
    const std::uint8_t junk[] = {1, 2, 3};
    vehicle.send(junk);

    const hal::Nanoseconds t0 = now();
    sendFrame(ground, wire::StartFrame{});
    Received after;
    listen(vehicle, ground, 0.4, after);
    const double elapsed = static_cast<double>(now() - t0) * 1e-9;
    running.join();

    // The first step ends at world time 1 ms and carries the first IMU sample.
    CHECK_EQUAL(1'000'000, after.first_imu.world_time);
    CHECK_EQUAL(vehicleSlot(0), after.first_imu.slot);
    // One IMU frame per step (1 kHz), none lost on loopback.
    const double world_t = static_cast<double>(after.last_imu.world_time) * 1e-9;
    CHECK_EQUAL(static_cast<int>(after.last_imu.world_time / 1'000'000), after.imu);
    // Real time: the world never runs ahead of the wall clock, and keeps up
    // with it to the catch-up cap (50 ms) plus a margin for a loaded machine.
    CHECK_TEXT(world_t <= elapsed + 0.002, std::to_string(world_t).c_str());
    CHECK_TEXT(world_t >= elapsed - 0.1, std::to_string(world_t).c_str());
    // Motion capture on the 100 Hz grid from t = 0 (frames at 0, 10, ... ms).
    CHECK_EQUAL(0, after.last_mocap.world_time % 10'000'000);
    CHECK_EQUAL(static_cast<int>(after.last_mocap.world_time / 10'000'000) + 1, after.mocap);
    // Resting on the ground the IMU feels 1 g of specific force (its noise is
    // 0.056 m/s^2 per axis per sample: 180 ug/sqrt(Hz) at 1 kHz).
    const auto& a = after.last_imu.accel;
    DOUBLES_EQUAL(9.80665, std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]), 0.3);
    DOUBLES_EQUAL(0.0, after.last_mocap.true_velocity[2], 1e-9);
    CHECK_EQUAL(0, after.other);

    const sil::WorldServerStats& s = server.stats();
    CHECK_EQUAL(2, s.rejected[vehicleSlot(0)]);
    CHECK_EQUAL(0, s.rejected[kGroundSlot]);
    CHECK_EQUAL(1, s.accepted[kGroundSlot]);
}

// A flood at one slot's port: every wake-up reads at most
// hal::kMaxDatagramsPerTick datagrams from it and leaves the rest for the
// next one, so none is lost and each wake-up's work stays bounded.
TEST(WorldServer, AFloodIsReadAtMostTheBoundPerWakeUp) {
    const int port = 27600;
    sil::WorldServer server(board, scenario, 1, port);
    UdpLink vehicle = client(port, vehicleSlot(0));
    // Three wake-ups' worth of motor frames for another slot, queued in the
    // slot's socket before the server runs (its sockets are open), so the
    // first wake-up finds them all waiting.
    constexpr int kBurst = 3 * hal::kMaxDatagramsPerTick;
    wire::MotorFrame wrong;
    wrong.slot = 2;
    for (int i = 0; i < kBurst; ++i) sendFrame(vehicle, wrong);
    Running running(server);
    // Three wake-ups take 3 ms; give a loaded machine 2 s.
    const hal::Nanoseconds until = now() + 2'000'000'000;
    while (now() < until && server.stats().rejected[vehicleSlot(0)] < kBurst) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    running.join();
    const sil::WorldServerStats& s = server.stats();
    CHECK_EQUAL(kBurst, s.rejected[vehicleSlot(0)]);  // every one read in the end
    CHECK_EQUAL(hal::kMaxDatagramsPerTick, s.most_reads_per_drain[vehicleSlot(0)]);
    // The first three wake-ups each stopped at the bound (the third cannot
    // tell that nothing was behind its reads).
    CHECK_EQUAL(3, s.drains_at_bound[vehicleSlot(0)]);
    CHECK_EQUAL(0, s.drains_at_bound[kGroundSlot]);
}

TEST(WorldServer, TheEscTimeoutStopsTheRotorsOfASilentVehicle) {
    const int port = 26500;
    sil::WorldServer server(board, scenario, 1, port);
    UdpLink ground = client(port, kGroundSlot);
    UdpLink v1 = client(port, vehicleSlot(0));
    UdpLink v2 = client(port, vehicleSlot(1));
    Running running(server);
    sendFrame(ground, wire::StartFrame{});

    // Both vehicles at 5 % (far below hover: the team stays on the ground),
    // then vehicle 1's process goes silent while vehicle 2 keeps sending.
    wire::MotorFrame m;
    m.armed = true;
    m.commands = {0.05, 0.05, 0.05, 0.05};
    const hal::Nanoseconds t0 = now();
    std::array<std::uint8_t, wire::kMaxSize> sink{};
    for (hal::Nanoseconds t = t0; t < t0 + 700'000'000; t = now()) {
        m.slot = 2;
        sendFrame(v2, m);
        if (t < t0 + 300'000'000) {
            m.slot = 1;
            sendFrame(v1, m);
        }
        while (v1.receive(sink) > 0 || v2.receive(sink) > 0 || ground.receive(sink) > 0) {
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    running.join();

    const sil::WorldServerStats& s = server.stats();
    CHECK_EQUAL(1, s.esc_timeouts[vehicleSlot(0)]);
    CHECK_EQUAL(0, s.esc_timeouts[vehicleSlot(1)]);
    // Fired 0.1 s after the last frame, to the 1 ms wake-up (plus load).
    const double gap = s.esc_timeout_t[vehicleSlot(0)] - s.last_motor_t_before_timeout[1];
    CHECK_TEXT(gap >= 0.098 && gap <= 0.2, std::to_string(gap).c_str());
    // Vehicle 2: per rotor (26 N / 4) ((1 - 0.3) 0.05 + 0.3 0.05^2) = 0.232375 N
    // (THR_MDL_FAC curve, kf = 0.3), settled after > 20 motor time constants.
    // Vehicle 1: spun down for ~0.3 s = 15 time constants (0.02 s), e^-15; the
    // bound, 1e-4 of the thrust (9 time constants), leaves room for a slow machine.
    const hal::host::World& w = server.world();
    for (int k = 0; k < 4; ++k) {
        DOUBLES_EQUAL(0.232375, w.rotorThrustState(1, k), 1e-6);
        DOUBLES_EQUAL(0.0, w.rotorThrustState(0, k), 0.232375 * 1e-4);
    }
    CHECK(w.onGround());
}

TEST(WorldServer, LinkLossEventsCannotBeServed) {
    const sil::Scenario s = sil::loadScenario(
        test::source("board/scenarios/follower-link-loss.toml"), test::idsOf(board));
    try {
        sil::WorldServer server(board, s, 1, 27000);
        FAIL("no error");
    } catch (const ConfigError& e) {
        const std::string what = e.what();
        CHECK_TEXT(what.find("follower_link_loss") != std::string::npos, what.c_str());
    }
}

TEST(WorldServer, BusModelFaultsCannotBeServedButAWeakRotorIs) {
    // imu_stuck and esc_silent live in each fw process's bus models, which
    // the world wire does not reach; rotor_thrust is the world's own.
    for (const char* file :
         {"tests/faults/imu-stuck-leader.toml", "tests/faults/esc-silent-flight.toml"}) {
        const sil::Scenario s = sil::loadScenario(test::source(file), test::idsOf(board));
        try {
            sil::WorldServer server(board, s, 1, 27000);
            FAIL(file);
        } catch (const ConfigError& e) {
            const std::string what = e.what();
            CHECK_TEXT(what.find("bus model") != std::string::npos, what.c_str());
        }
    }
    const sil::Scenario weak =
        sil::loadScenario(test::source("tests/faults/rotor-half.toml"), test::idsOf(board));
    sil::WorldServer server(board, weak, 1, 27000);
    CHECK(server.world().rotorThrustScale(1, 0) == 1.0);
}

TEST(WorldServer, TheToolRefusesLinkLossAndStopsOnSigterm) {
    const std::string board_arg = " --board " + test::source("board/qdrone-pair.toml");
    test::ProcessResult r =
        test::runSim("--serve" + board_arg + " --port 27100 --scenario " +
                         test::source("board/scenarios/follower-link-loss.toml"),
                     "serve-linkloss");
    CHECK_EQUAL(2, r.status);
    CHECK_TEXT(r.err.find("follower_link_loss") != std::string::npos, r.err.c_str());

    // SIGTERM while waiting for the start: exit 0, nothing stepped, and a
    // world.csv with its header only.
    const std::string dir = "/tmp/rigidlift-serve-" + std::to_string(::getpid());
    const std::string sim = std::string(RIGIDLIFT_BIN_DIR) + "/rigidlift-sim";
    const int raw =
        std::system(("timeout --preserve-status -s TERM 1 " + sim + " --serve" + board_arg +
                     " --port 27200 --scenario " + test::source("board/scenarios/hover.toml") +
                     " --out " + dir + " >" + dir + ".out 2>&1")
                        .c_str());
    CHECK(WIFEXITED(raw));
    CHECK_EQUAL(0, WEXITSTATUS(raw));
    const std::string out = test::slurp(dir + ".out");
    CHECK_TEXT(out.find("--serve: 0 steps") != std::string::npos, out.c_str());
    STRCMP_EQUAL("clock_ns,t,x,y,z,vx,vy,vz,roll,pitch,yaw,crashed\n",
                 test::slurp(dir + "/world.csv").c_str());
}
