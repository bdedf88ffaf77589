// The leader's whole 1 kHz tick (LeaderCore::tick) in flight, with its links
// on real UDP sockets over loopback: receive from the ground station and the
// follower, estimator, the 100 Hz slot (mode machine, position loop, attitude
// setpoint) on every tenth tick, attitude loop, allocation, own mixer, the
// FollowerCommand sendto, and the 100 Hz telemetry sendto. Issue 6 budgets
// 20 us of CPU per tick.
//
// The team (board/qdrone-pair-tuned.toml: a leader and one follower) first
// flies in the host world until the leader has been in flying mode for 2 s;
// then each iteration times the leader's tick alone; the follower's tick, the
// world step and the ground station's tick run outside the timed part. The
// ground link is a real UdpLink too (the ground station on its far end).
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "firmware/config/board_config.hpp"
#include "firmware/sil/udp_team.hpp"

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

// This thread's CPU time (user + system: the sendto/recvfrom work the kernel
// does on the leader's behalf counts), ns.
std::int64_t threadCpuNs() {
    timespec ts{};
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// The team in flight; null (and the benchmark skipped with the reason) if not.
std::unique_ptr<sil::UdpTeam> flyingTeam(benchmark::State& state, const BoardConfig& board) {
    std::vector<int> ids;
    for (int i = 0; i < board.vehicle_count; ++i) ids.push_back(board.vehicles[i].id);
    auto team = std::make_unique<sil::UdpTeam>(board, sil::timingHoverScenario(ids), 1);
    if (!team->flyUntilSettled(2.0, 30.0)) {
        state.SkipWithError("the leader did not reach flying mode within 30 simulated s");
        return nullptr;
    }
    return team;
}

// After the loop: the leader must still fly and the follower must have heard
// it over its socket about once per tick.
bool checkFlight(benchmark::State& state, const sil::UdpTeam& team, std::uint64_t commands_before,
                 std::int64_t ticks) {
    if (team.leader().status().mode != Mode::kFlying) {
        state.SkipWithError("the leader left flying mode during the benchmark");
        return false;
    }
    const std::uint64_t heard = team.follower(0).status().commands_received - commands_before;
    if (heard + 2 < static_cast<std::uint64_t>(ticks)) {
        state.SkipWithError(("the follower received " + std::to_string(heard) +
                             " FollowerCommands in " + std::to_string(ticks) + " ticks")
                                .c_str());
        return false;
    }
    return true;
}

const BoardConfig& pairBoard() {
    static const BoardConfig board =
        loadBoardConfig(RIGIDLIFT_SOURCE_DIR "/board/qdrone-pair-tuned.toml");
    return board;
}

// The largest team: a leader and seven followers (control::kMaxVehicles = 8),
// so the tick signs seven FollowerCommands and verifies their health.
const BoardConfig& ringBoard() {
    static const BoardConfig board =
        loadBoardConfig(RIGIDLIFT_SOURCE_DIR "/tests/bench/ring-8.toml");
    return board;
}

// Google Benchmark's own CPU time of the tick: the timer is paused around
// everything else (its Pause/Resume pair costs what BM_PauseResumeOnly shows).
void leaderTickLoop(benchmark::State& state, const BoardConfig& board) {
    const std::unique_ptr<sil::UdpTeam> team = flyingTeam(state, board);
    if (!team) return;
    const std::uint64_t before = team->follower(0).status().commands_received;
    for (auto _ : state) {
        team->tickLeader();
        state.PauseTiming();
        team->stepOthers();
        state.ResumeTiming();
    }
    checkFlight(state, *team, before, static_cast<std::int64_t>(state.iterations()));
}

void BM_LeaderTickInFlightUdp(benchmark::State& state) {
    leaderTickLoop(state, pairBoard());
}
BENCHMARK(BM_LeaderTickInFlightUdp)->Unit(benchmark::kMicrosecond);

// The same with eight vehicles (issue 15: the whole tick, every
// FollowerCommand signed, under 20 us warm).
void BM_LeaderTickInFlightUdp8(benchmark::State& state) {
    leaderTickLoop(state, ringBoard());
}
BENCHMARK(BM_LeaderTickInFlightUdp8)->Unit(benchmark::kMicrosecond);

// The same tick timed by CLOCK_THREAD_CPUTIME_ID around it alone (manual time:
// the "time" of this benchmark is the tick's thread CPU time, one clock read
// included), split by the tick's slot in the 100 Hz cycle: slot 0 runs the
// mode machine and the position loop, slot 5 sends the telemetry.
// Argument 1: sleep 0.9 ms after each step, as the 1 kHz loop does, so the
// tick starts with whatever caches the rest of the machine left it (the
// figure the real-time loop sees; argument 0 is back to back, caches warm).
void BM_LeaderTickInFlightUdpThreadCpu(benchmark::State& state) {
    const bool sleep_between_ticks = state.range(0) != 0;
    const std::unique_ptr<sil::UdpTeam> team = flyingTeam(state, pairBoard());
    if (!team) return;
    const std::uint64_t before = team->follower(0).status().commands_received;
    std::int64_t sum = 0, sum_slot0 = 0, sum_slot5 = 0, max = 0;
    std::int64_t count = 0, count_slot0 = 0, count_slot5 = 0;
    for (auto _ : state) {
        const std::uint64_t slot = team->leader().status().ticks % 10;
        const std::int64_t t0 = threadCpuNs();
        team->tickLeader();
        const std::int64_t dt = threadCpuNs() - t0;
        state.SetIterationTime(1e-9 * static_cast<double>(dt));
        sum += dt;
        ++count;
        max = std::max(max, dt);
        if (slot == 0) sum_slot0 += dt, ++count_slot0;
        if (slot == 5) sum_slot5 += dt, ++count_slot5;
        team->stepOthers();
        if (sleep_between_ticks) {
            timespec rest{0, 900'000};
            ::nanosleep(&rest, nullptr);
        }
    }
    if (!checkFlight(state, *team, before, count)) return;
    auto us = [](std::int64_t ns, std::int64_t n) {
        return n > 0 ? 1e-3 * static_cast<double>(ns) / static_cast<double>(n) : 0.0;
    };
    state.counters["slot0_us"] = us(sum_slot0, count_slot0);
    state.counters["slot5_us"] = us(sum_slot5, count_slot5);
    state.counters["max_us"] = us(max, 1);
    char label[96];
    std::snprintf(label, sizeof label, "slot 0: %.1f us, slot 5: %.1f us, max %.0f us",
                  us(sum_slot0, count_slot0), us(sum_slot5, count_slot5), us(max, 1));
    state.SetLabel(label);
}
BENCHMARK(BM_LeaderTickInFlightUdpThreadCpu)
    ->ArgName("sleep")
    ->Arg(0)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LeaderTickInFlightUdpThreadCpu)
    ->ArgName("sleep")
    ->Arg(1)
    ->Iterations(2000)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

// What the measurement itself costs, to read the figure above against: one
// PauseTiming/ResumeTiming pair around nothing, and one thread-CPU clock read.
void BM_PauseResumeOnly(benchmark::State& state) {
    for (auto _ : state) {
        state.PauseTiming();
        state.ResumeTiming();
    }
}
BENCHMARK(BM_PauseResumeOnly)->Unit(benchmark::kMicrosecond);

void BM_ThreadCpuClockRead(benchmark::State& state) {
    for (auto _ : state) benchmark::DoNotOptimize(threadCpuNs());
}
BENCHMARK(BM_ThreadCpuClockRead);

}  // namespace
