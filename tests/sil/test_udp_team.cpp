// The timing benchmarks' team (firmware/sil/udp_team): the same firmware in
// the same host world, but every link a real UDP socket on loopback. It must
// fly as the lockstep team does, or the benchmarks time the wrong tick.
#include <cmath>
#include <string>
#include <vector>

#include "firmware/sil/udp_team.hpp"
#include "sim_run.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

TEST_GROUP(UdpTeam){};

TEST(UdpTeam, FliesAndHoversOverRealSockets) {
    const BoardConfig board = loadBoardConfig(test::source("board/qdrone-pair-tuned.toml"));
    sil::UdpTeam team(board, sil::timingHoverScenario(test::idsOf(board)), 1);
    // Arming needs the estimator converged and the follower heard (a few s);
    // the take-off is a 4 s minimum-jerk climb.
    CHECK(team.flyUntilSettled(2.0, 30.0));
    const std::uint64_t commands_before = team.follower(0).status().commands_received;
    const std::uint64_t ticks_before = team.leader().status().ticks;
    // Hover from 8 s after the climb's end, as the lockstep hover test does.
    while (team.time() < 12.0) team.step();
    double worst = 0.0, worst_x = 0.0;
    bool flying = true;
    while (team.time() < 20.0) {
        team.step();
        const control::Vec3 e = team.world().position() - control::Vec3(0, 0, 0.6);
        worst = std::max(worst, e.tail<2>().norm());
        worst_x = std::max(worst_x, std::abs(e.x()));
        flying = flying && team.leader().status().mode == Mode::kFlying;
    }
    CHECK_FALSE(team.world().crashed());
    CHECK(flying);
    // The lockstep hover stays within 1 cm with the modelled 2 ms link
    // latency; loopback delivers within the tick, so the same bound holds.
    // y and z as the lockstep hover; x (pitch only) within the paper's 5 cm.
    CHECK_TEXT(worst < 0.01, ("worst y-z hover error " + std::to_string(worst) + " m").c_str());
    CHECK_TEXT(worst_x < 0.05, ("worst x hover error " + std::to_string(worst_x) + " m").c_str());
    // One FollowerCommand a tick went through the follower's socket (loopback
    // may hold the last one or two for a tick under load, never lose them).
    const std::uint64_t sent = team.leader().status().ticks - ticks_before;
    const std::uint64_t heard = team.follower(0).status().commands_received - commands_before;
    CHECK(heard + 2 >= sent);
    CHECK(heard <= sent);
    CHECK_EQUAL(0u, team.groundLink().counters().send_failures);
    CHECK_EQUAL(0u, team.groundLink().counters().foreign);
    CHECK(team.groundLink().counters().received > 0);  // the ground station's stream
    // The followers' links: the leader's one team socket, a read and a send
    // call a tick, nothing refused or from a stranger.
    const hal::linux_board::UdpTeamSocket& socket = *team.teamSocket();
    LONGS_EQUAL(team.followerCount(), socket.peerCount());
    CHECK_EQUAL(0u, socket.counters().foreign);
    CHECK_EQUAL(socket.counters().flushes, socket.counters().send_calls);
    for (int k = 0; k < socket.peerCount(); ++k) {
        CHECK_EQUAL(0u, socket.peerCounters(k).send_refused);
        CHECK_EQUAL(0u, socket.peerCounters(k).flush_failures);
        CHECK_EQUAL(0u, socket.peerCounters(k).queue_full);
        CHECK(socket.peerCounters(k).received > 0);  // the follower's FollowerHealth
    }
}

TEST(UdpTeam, TheLeadersTelemetryCountsTicksAtTheReceiveBoundAndKernelDrops) {
    const BoardConfig board = loadBoardConfig(test::source("board/qdrone-pair-tuned.toml"));
    sil::UdpTeam team(board, sil::timingHoverScenario(test::idsOf(board)), 1);
    while (team.time() < 1.0) team.step();
    const link::Telemetry& before = team.groundStation().telemetry();
    CHECK(team.groundStation().telemetrySeen());
    CHECK_EQUAL(0u, before.links.drain_bound_ticks);
    CHECK_EQUAL(0u, before.links.kernel_drops);
    // A stranger floods the leader's ground socket, unread, far past its
    // receive buffer: the kernel drops the rest, and the leader reads the
    // queued ones kMaxDatagramsPerTick a tick (PROTOCOL.md, receive loops).
    std::string error;
    const hal::linux_board::UdpLink& ground = team.groundLink();
    auto stranger = hal::linux_board::UdpLink::open(
        "127.0.0.1:0", "127.0.0.1:" + std::to_string(ground.localPort()), error);
    CHECK(stranger.has_value());
    const std::vector<std::uint8_t> junk(256, 0xEE);
    for (int k = 0; k < 4000; ++k) stranger->send(junk);
    const std::uint64_t stranger_sent = stranger->counters().sent;
    const std::uint64_t ticks_before = team.leader().status().ticks;
    while (team.time() < 2.0) team.step();
    const std::uint64_t ticks = team.leader().status().ticks - ticks_before;
    const link::Telemetry& after = team.groundStation().telemetry();
    // Every queued stranger's datagram cost a read; a tick read at most the bound.
    const std::uint64_t foreign = ground.counters().foreign;
    CHECK(foreign > hal::kMaxDatagramsPerTick);  // the buffer held more than a tick's reads
    CHECK(foreign + ground.counters().received <= ticks * hal::kMaxDatagramsPerTick);
    CHECK(after.links.drain_bound_ticks + 1 >= foreign / hal::kMaxDatagramsPerTick);
    CHECK(after.links.drain_bound_ticks <= ticks);
    // What was not read was dropped by the kernel (the ground station's own
    // datagrams in that time too), and the telemetry reports the socket's count.
    CHECK(foreign + ground.kernelDrops() >= stranger_sent);
    CHECK(after.links.kernel_drops > 0);
    CHECK_EQUAL(ground.kernelDrops(), after.links.kernel_drops);
}

// Every follower sees its own gapless sequence of FollowerCommands (a stamp
// per link): loopback loses nothing, so no receiver may count a datagram as
// lost or out of order. With one stamp shared by the links, each of the two
// followers here would count the other's commands as lost, one a tick.
TEST(UdpTeam, EachFollowerSeesAGaplessCommandSequence) {
    const BoardConfig board = loadBoardConfig(test::source("board/triangle-3.toml"));
    sil::UdpTeam team(board, sil::timingHoverScenario(test::idsOf(board)), 1);
    CHECK(team.flyUntilSettled(1.0, 30.0));
    LONGS_EQUAL(2, team.followerCount());
    for (int k = 0; k < team.followerCount(); ++k) {
        const link::LinkCounters& c = team.follower(k).receiver().counters();
        CHECK(c.accepted > 1000);  // seconds of 1 kHz commands
        CHECK_EQUAL(0u, c.lost);
        CHECK_EQUAL(0u, c.out_of_order);
        CHECK_EQUAL(0u, c.duplicates);
    }
}
