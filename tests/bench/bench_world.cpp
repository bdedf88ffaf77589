// World cost per 1 kHz lockstep tick: one World::step() plus what the
// simulator does around it every tick (every vehicle's rotor commands and IMU
// truth, the mocap tick and read, one follower link datagram each way), for
// n = 2, 4, 8 vehicles on a ring, tilted alternately, hovering in the air.
// The drivers and bus models between the world and the firmware are
// BM_VehicleBusDevicesTick (bench_devices.cpp).
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>

#include "bench/ring_team.hpp"
#include "hal/host/lockstep_clock.hpp"
#include "hal/host/sim_devices.hpp"
#include "hal/host/world.hpp"

using namespace rigidlift;
using namespace rigidlift::hal;
using namespace rigidlift::hal::host;

namespace {

using bench::ringTeam;

void BM_WorldStep(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    const SimParams params;
    const control::TeamDescription team = trueTeam(ringTeam(n), params, 1);
    LockstepClock clock;
    World world(team, params, Vec3::Zero(), 0.0);
    SimMocap mocap(world, clock, params, 2);
    SimLinkPair link(clock, followerLinkParams(params), 3);
    world.setState(Vec3(0, 0, 1e6), Vec3::Zero(), control::Mat3::Identity(), Vec3::Zero());

    // Near-hover commands with a small per-rotor pattern so the body turns.
    const double hover =
        world.mass().mass * team.gravity / (n * team.max_thrust);  // per rotor, kf = 0
    std::array<std::uint8_t, 64> datagram{};
    std::array<std::uint8_t, 256> rx{};
    MocapSample frame;
    for (auto _ : state) {
        for (int i = 0; i < n; ++i)
            world.setRotorCommands(i, {hover + 0.01, hover - 0.01, hover, hover}, true);
        world.step();
        clock.advance(kNanosecondsPerSecond / 1000);
        for (int i = 0; i < n; ++i) benchmark::DoNotOptimize(world.imuTruth(i));
        mocap.tick();
        benchmark::DoNotOptimize(mocap.read(frame));
        link.a().send(datagram);
        link.b().send(datagram);
        benchmark::DoNotOptimize(link.b().receive(rx));
        benchmark::DoNotOptimize(link.a().receive(rx));
        benchmark::ClobberMemory();
    }
    state.counters["vehicles"] = n;
}
BENCHMARK(BM_WorldStep)->Arg(2)->Arg(4)->Arg(8);

}  // namespace
