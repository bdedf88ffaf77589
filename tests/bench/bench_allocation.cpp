// Allocation cost: the per-tick u = K [f; tau] and the configuration-time
// construction of K (eq. 27), for n = 2, 4, 8 vehicles on a ring, tilted alternately.
#include <benchmark/benchmark.h>

#include <cmath>

#include "bench/ring_team.hpp"
#include "control/allocation.hpp"
#include "control/team_model.hpp"

using namespace rigidlift;
using namespace rigidlift::control;

namespace {

using bench::ringTeam;

void BM_AllocatePerTick(benchmark::State& state) {
    const TeamDescription t = ringTeam(static_cast<int>(state.range(0)));
    const TeamModel model = buildTeamModel(t);
    const Allocation alloc =
        computeAllocation(model.effectiveness, bench::ringWeights(t), t.vehicle_count, {});
    Wrench w;
    w << 0.1, 0.2, 30.0, 0.01, -0.02, 0.005;
    InputVector u;
    for (auto _ : state) {
        benchmark::DoNotOptimize(w.data());
        allocate(alloc, w, u);
        benchmark::DoNotOptimize(u.data());
        benchmark::ClobberMemory();
    }
}
BENCHMARK(BM_AllocatePerTick)->Arg(2)->Arg(4)->Arg(8);

void BM_AllocationConfigure(benchmark::State& state) {
    const TeamDescription t = ringTeam(static_cast<int>(state.range(0)));
    for (auto _ : state) {
        const TeamModel model = buildTeamModel(t);
        Allocation alloc =
            computeAllocation(model.effectiveness, bench::ringWeights(t), t.vehicle_count, {});
        benchmark::DoNotOptimize(alloc.matrix.data());
    }
}
BENCHMARK(BM_AllocationConfigure)->Arg(2)->Arg(4)->Arg(8);

}  // namespace

BENCHMARK_MAIN();
