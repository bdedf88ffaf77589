// The bounded allocator's cost per 1 kHz tick (issue 10) for n = 2, 4, 8 on
// the benchmark ring: hover (eq. 27's fast path where it fits: exact_fraction), a typical
// saturated tick in a flight-like sweep (warm-started), and the worst case, a
// cold start on a wrench far out of reach that runs to the iteration bound.
// Target: worst case under 5 us at n = 8.
#include <benchmark/benchmark.h>

#include <cmath>

#include "bench/ring_team.hpp"
#include "control/bounded_allocation.hpp"
#include "control/mixer.hpp"
#include "control/team_model.hpp"

using namespace rigidlift;
using namespace rigidlift::control;

namespace {

struct Bench {
    TeamDescription team;
    TeamModel model;
    Allocation paper;
    BoundedAllocator allocator;
    explicit Bench(int n)
        : team(bench::ringTeam(n)),
          model(buildTeamModel(team)),
          paper(computeAllocation(model.effectiveness, bench::ringWeights(team), n, {})),
          allocator(model.effectiveness, bench::ringWeights(team), paper, rotors(),
                    BoundedAllocationParams{0.23, 6.5, kBoundedAllocationMaxIterations}) {}
    static Mat4 rotors() {
        MixerParams p;
        p.max_thrust = 26.0;
        p.arm_length = 0.14;
        p.yaw_moment_per_thrust = 0.016;
        return Mixer(p).effectiveness();
    }
    Wrench hover() const {
        Wrench w = Wrench::Zero();
        w(2) = model.mass * 9.81;
        return w;
    }
};

void BM_BoundedHover(benchmark::State& state) {
    Bench b(static_cast<int>(state.range(0)));
    Wrench w = b.hover();
    w(3) = 0.1;
    int exact = 0, calls = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(w.data());
        exact += b.allocator.allocate(w).exact ? 1 : 0;
        ++calls;
        benchmark::ClobberMemory();
    }
    state.counters["exact_fraction"] = static_cast<double>(exact) / calls;
}
BENCHMARK(BM_BoundedHover)->Arg(2)->Arg(4)->Arg(8);

void BM_BoundedTypicalSaturated(benchmark::State& state) {
    // Hover plus a roll torque and lateral force sweeping in and out of reach
    // at 1 kHz (the unit test's flight-like sequence): the warm start's cost.
    Bench b(static_cast<int>(state.range(0)));
    long k = 0, iterations = 0, saturated = 0;
    for (auto _ : state) {
        Wrench w = b.hover();
        const double phase = 2.0 * M_PI * static_cast<double>(k % 2000) / 1000.0;
        w(1) += 0.1 * w(2) * std::sin(phase);
        w(3) += 2.0 * std::cos(1.3 * phase);
        w(4) += 1.0 * std::sin(0.7 * phase);
        const BoundedAllocationOutput& out = b.allocator.allocate(w);
        iterations += out.iterations;
        saturated += out.saturated ? 1 : 0;
        ++k;
        benchmark::ClobberMemory();
    }
    state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(k);
    state.counters["saturated_fraction"] = static_cast<double>(saturated) / static_cast<double>(k);
}
BENCHMARK(BM_BoundedTypicalSaturated)->Arg(2)->Arg(4)->Arg(8);

void BM_BoundedWorstCase(benchmark::State& state) {
    // A cold start on a wrench far out of reach: the solver runs to its bound.
    Bench b(static_cast<int>(state.range(0)));
    Wrench w = b.hover();
    w(0) += 0.6 * w(2);
    w(1) -= 0.8 * w(2);
    w(3) += 5.0;
    w(4) -= 4.0;
    w(5) += 3.0;
    long calls = 0, iterations = 0;
    for (auto _ : state) {
        b.allocator.reset();
        benchmark::DoNotOptimize(w.data());
        iterations += b.allocator.allocate(w).iterations;
        ++calls;
        benchmark::ClobberMemory();
    }
    state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(calls);
}
BENCHMARK(BM_BoundedWorstCase)->Arg(2)->Arg(4)->Arg(8);

}  // namespace
