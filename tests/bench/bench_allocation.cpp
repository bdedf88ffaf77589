// Allocation cost: the per-tick u = K [f; tau] and the configuration-time
// construction of K (eq. 27), for n = 2, 4, 8 vehicles on a ring, tilted alternately.
#include <benchmark/benchmark.h>

#include <cmath>

#include "control/allocation.hpp"
#include "control/team_model.hpp"

using namespace rigidlift::control;

namespace {

TeamDescription ringTeam(int n) {
    TeamDescription t;
    t.payload_mass = 0.5;
    t.payload_inertia = Vec3(0.05, 0.05, 0.08).asDiagonal();
    t.airframe_mass = 1.121;
    t.airframe_inertia = Vec3(0.01, 0.0082, 0.0148).asDiagonal();
    t.max_thrust = 26.0;
    t.vehicle_count = n;
    for (int i = 0; i < n; ++i) {
        const double a = 2 * M_PI * i / n;
        t.vehicles[i].position_design = Vec3(0.6 * std::cos(a), 0.6 * std::sin(a), 0.0);
        t.vehicles[i].rotation =
            rotationFromRollPitchYaw((i % 2 ? 0.1 : -0.1), 0.05 * std::cos(a), a);
        t.vehicles[i].weight = Vec4(0.5, 10.0, 1.0, 1.0);
    }
    return t;
}

InputVector weights(const TeamDescription& t) {
    InputVector w = InputVector::Ones();
    for (int i = 0; i < t.vehicle_count; ++i) w.segment<4>(4 * i) = t.vehicles[i].weight;
    return w;
}

void BM_AllocatePerTick(benchmark::State& state) {
    const TeamDescription t = ringTeam(static_cast<int>(state.range(0)));
    const TeamModel model = buildTeamModel(t);
    const Allocation alloc =
        computeAllocation(model.effectiveness, weights(t), t.vehicle_count, {});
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
        Allocation alloc = computeAllocation(model.effectiveness, weights(t), t.vehicle_count, {});
        benchmark::DoNotOptimize(alloc.matrix.data());
    }
}
BENCHMARK(BM_AllocationConfigure)->Arg(2)->Arg(4)->Arg(8);

}  // namespace

BENCHMARK_MAIN();
