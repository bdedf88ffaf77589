// A `rigidlift-fw --hal host` process's end of the world link: the newest
// frame of its own slot gives the truth the bus models read, every other
// datagram is counted and dropped, and flush() sends the rotors the ESC
// models set as one frame. The link here is the simulator's channel (no
// sockets needed to test the framing; the live SIL tests run it over real
// UDP), except for the flood, which runs over a real socket on loopback.
#include <array>
#include <chrono>
#include <thread>

#include "hal/host/lockstep_clock.hpp"
#include "hal/host/sim_devices.hpp"
#include "hal/host/world_client.hpp"
#include "hal/host/world_wire.hpp"
#include "hal/linux/udp_link.hpp"

#include "test_data.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::hal;
using namespace rigidlift::hal::host;

namespace {

void sendImu(DatagramLink& link, int slot, double gyro_x, bool failed = false) {
    wire::ImuFrame f;
    f.slot = static_cast<std::uint8_t>(slot);
    f.world_time = 5;
    f.gyro = {gyro_x, 0.0, 0.0};
    f.accel = {0.0, 0.0, 9.81};
    f.failed = failed;
    f.gyro_noise_density = 1e-4;
    f.noise_seed = 77;
    std::array<std::uint8_t, wire::kMaxSize> buffer{};
    const std::size_t n = wire::encode(f, buffer);
    CHECK(n > 0);
    CHECK(link.send(std::span<const std::uint8_t>(buffer.data(), n)));
}

}  // namespace

TEST_GROUP(WorldClient){};

TEST(WorldClient, TakesTheNewestFrameOfItsOwnSlot) {
    LockstepClock clock;
    SimLinkPair pair(clock, LinkParams{0.0, 0.0, 0.0}, 1);
    WorldClient client(pair.b(), 2);
    CHECK_FALSE(client.poll());
    CHECK_FALSE(client.heard());
    sendImu(pair.a(), 2, 0.1);
    sendImu(pair.a(), 3, 0.7);  // another vehicle's
    sendImu(pair.a(), 2, 0.2, true);
    const std::array<std::uint8_t, 3> junk{1, 2, 3};
    pair.a().send(junk);
    clock.advance(1'000'000);
    CHECK(client.poll());
    DOUBLES_EQUAL(0.2, client.imuTruth().gyro.x(), 0.0);
    DOUBLES_EQUAL(9.81, client.imuTruth().accel.z(), 0.0);
    CHECK(client.lastFrame().failed);
    DOUBLES_EQUAL(1e-4, client.lastFrame().gyro_noise_density, 0.0);
    CHECK_EQUAL(77u, client.lastFrame().noise_seed);
    LONGS_EQUAL(2, client.counters().imu_frames);
    LONGS_EQUAL(2, client.counters().rejected);
    CHECK_FALSE(client.poll());
    DOUBLES_EQUAL(0.2, client.imuTruth().gyro.x(), 0.0);  // kept until the next frame
}

TEST(WorldClient, FlushSendsTheRotorsAsOneMotorFrame) {
    LockstepClock clock;
    SimLinkPair pair(clock, LinkParams{0.0, 0.0, 0.0}, 1);
    WorldClient client(pair.b(), 1);
    client.setRotor(0, 0.5, true);
    client.setRotor(1, 1.2, true);    // clamped to the unit range
    client.setRotor(2, -0.1, true);   // likewise
    client.setRotor(3, 0.25, false);  // a stopped ESC: 0
    client.setRotor(4, 0.9, true);    // no such rotor: ignored
    client.flush();
    std::array<std::uint8_t, wire::kMaxSize> buffer{};
    const int n = pair.a().receive(buffer);
    CHECK(n > 0);
    wire::MotorFrame f;
    CHECK(wire::decode(std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)),
                       f) == wire::Status::kOk);
    LONGS_EQUAL(1, f.slot);
    DOUBLES_EQUAL(0.5, f.commands[0], 0.0);
    DOUBLES_EQUAL(1.0, f.commands[1], 0.0);
    DOUBLES_EQUAL(0.0, f.commands[2], 0.0);
    DOUBLES_EQUAL(0.0, f.commands[3], 0.0);
    LONGS_EQUAL(0, pair.a().receive(buffer));
}

TEST(WorldClient, AFloodIsReadAtMostTheBoundPerPollTheRestNextPoll) {
    if (rigidlift::test::skippedUnderEmulator("SO_RXQ_OVFL (every UdpLink sets it)")) return;
    std::string error;
    linux_board::UdpLinkPair p = linux_board::openUdpLinkPair("127.0.0.1", error);
    CHECK(p.a && p.b);
    WorldClient client(*p.b, 2);
    const int bound = kMaxDatagramsPerTick;
    for (int k = 1; k <= 2 * bound + 3; ++k) sendImu(*p.a, 2, k);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // loopback has delivered
    // Each poll takes the newest of the datagrams it read, not of all waiting.
    CHECK(client.poll());
    DOUBLES_EQUAL(bound, client.imuTruth().gyro.x(), 0.0);
    CHECK(client.poll());
    DOUBLES_EQUAL(2 * bound, client.imuTruth().gyro.x(), 0.0);
    LONGS_EQUAL(2, client.counters().reads_at_bound);
    CHECK(client.poll());
    DOUBLES_EQUAL(2 * bound + 3, client.imuTruth().gyro.x(), 0.0);
    CHECK_FALSE(client.poll());
    LONGS_EQUAL(2 * bound + 3, client.counters().imu_frames);
    LONGS_EQUAL(2, client.counters().reads_at_bound);
}
