// No heap after initialisation: counts every operator new over a whole
// simulated flight (take-off, hover, landing) of the qdrone pair, after the
// simulator and every vehicle's firmware have been built. Zero is the only
// passing figure. Not linked with CppUTest, whose leak detector replaces the
// global operator new itself.
#include <atomic>
#include <cstddef>
#include <cstdio>
#include <cstdlib>

#include "allocation_functions.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/sil/lockstep_sim.hpp"
#include "firmware/sil/scenario.hpp"
#include "firmware/sil/udp_team.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
}  // namespace

void noteAllocation(std::size_t) noexcept {
    if (g_counting.load(std::memory_order_relaxed))
        g_allocations.fetch_add(1, std::memory_order_relaxed);
}

int main() {
    using namespace rigidlift::firmware;
    const BoardConfig board = loadBoardConfig(RIGIDLIFT_SOURCE_DIR "/board/qdrone-pair-tuned.toml");
    std::vector<int> ids = {1, 2};
    const sil::Scenario scenario =
        sil::loadScenario(RIGIDLIFT_SOURCE_DIR "/board/scenarios/hover.toml", ids);
    sil::LockstepSim sim(board, scenario, 1);
    CsvWriter log("/dev/null");
    sil::LockstepSim::writeHeader(log, board);

    // The whole flight, the log writer included: 30 s = 30000 ticks.
    g_counting = true;
    const long steps = 30000;
    for (long k = 0; k < steps; ++k) {
        sim.step();
        if (k % 10 == 9) sim.writeRow(log);
    }
    g_counting = false;

    const Mode mode = sim.leader().status().mode;
    std::printf("noheap: %ld ticks, %ld heap allocations after initialisation, final mode %s\n",
                steps, g_allocations.load(), modeName(mode));
    if (g_allocations.load() != 0) return 1;
    // The flight must really have happened, or the zero proves nothing.
    if (sim.world().touchdownCount() < 1 || mode != Mode::kDisarmed) {
        std::printf("noheap: the team did not take off, hover and land\n");
        return 1;
    }

    // The same firmware on real UDP sockets (the timing benchmarks' team):
    // the ground link's sendto/recvmsg and the team socket's recvmmsg/sendmmsg
    // (hal/linux/udp_team_socket) from take-off to 10 s of hover.
    sil::UdpTeam udp(board, sil::timingHoverScenario(ids), 1);
    g_counting = true;
    const bool flew = udp.flyUntilSettled(10.0, 30.0);
    g_counting = false;
    std::printf("noheap: UDP team: %llu ticks, %ld heap allocations in all, final mode %s\n",
                static_cast<unsigned long long>(udp.leader().status().ticks), g_allocations.load(),
                modeName(udp.leader().status().mode));
    if (g_allocations.load() != 0) return 1;
    if (!flew) {
        std::printf("noheap: the UDP team did not reach 10 s in flying mode\n");
        return 1;
    }

    // The largest team (a leader and seven followers, tests/bench/ring-8.toml):
    // the team socket with every peer slot but one in use, its batches full.
    const BoardConfig ring = loadBoardConfig(RIGIDLIFT_SOURCE_DIR "/tests/bench/ring-8.toml");
    std::vector<int> ring_ids;
    for (int i = 0; i < ring.vehicle_count; ++i) ring_ids.push_back(ring.vehicles[i].id);
    sil::UdpTeam ring_team(ring, sil::timingHoverScenario(ring_ids), 1);
    g_counting = true;
    const bool ring_flew = ring_team.flyUntilSettled(2.0, 30.0);
    g_counting = false;
    std::printf(
        "noheap: 8-vehicle UDP team: %llu ticks, %ld heap allocations in all, final mode "
        "%s\n",
        static_cast<unsigned long long>(ring_team.leader().status().ticks), g_allocations.load(),
        modeName(ring_team.leader().status().mode));
    if (g_allocations.load() != 0) return 1;
    if (!ring_flew) {
        std::printf("noheap: the 8-vehicle UDP team did not reach 2 s in flying mode\n");
        return 1;
    }
    return 0;
}
