// Whole-loop costs: the leader's 1 kHz control work (estimator + attitude loop
// + allocation + every vehicle's mixer) and the lockstep simulator's speed
// (simulated seconds per wall-clock second) for teams of n = 2, 4, 8.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <string>

#include "firmware/config/board_config.hpp"
#include "firmware/config/role_params.hpp"
#include "firmware/sil/lockstep_sim.hpp"
#include "firmware/sil/scenario.hpp"
#include "firmware/tuning/param_store.hpp"

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

// A team of n QDrones on a ring of radius 0.6 m, level, Table 2-like gains:
// the shape every n shares, so costs compare.
std::string ringBoard(int n) {
    std::string s = R"(schema = 1
name = "ring"
[payload]
mass = 0.5
inertia = [0.05, 0.05, 0.09]
[airframe]
mass = 1.121
inertia = [0.01, 0.0082, 0.0148]
max_thrust = 26.0
arm_length = 0.14
yaw_moment_per_thrust = 0.016
thrust_model_factor = 0.3
[control]
epsilon = 1e-6
delta = 1e-9
w0 = 1.5
kp = [6.9, 6.9, 35.0]
ki = [0.1, 0.1, 0.5]
kd = [10.8, 10.8, 23.3]
gamma = 0.0005
k_r = 10.0
k_omega = 3.0
max_tilt = 0.6
integral_limit = 5.0
)";
    for (int i = 0; i < n; ++i) {
        const double a = 2 * M_PI * i / n;
        s += "[[vehicle]]\nid = " + std::to_string(i + 1) + "\nrole = \"" +
             (i == 0 ? "leader" : "follower") + "\"\nposition = [" +
             std::to_string(0.6 * std::cos(a)) + ", " + std::to_string(0.6 * std::sin(a)) +
             ", 0.0]\nattitude = [0.0, 0.0, " +
             std::to_string(std::trunc(std::remainder(a, 2 * M_PI) * 1e5) / 1e5) +
             "]\nweight = [0.5, 10.0, 1.0, 1.0]\n";
    }
    return s;
}

void BM_LeaderFastTickControl(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    const BoardConfig board = parseBoardConfig(ringBoard(n), "ring.toml");
    const LeaderParams setup = makeLeaderParams(board);
    control::AttitudeEstimator estimator(setup.estimation.estimator);
    control::AttitudeLoop loop(setup.control.attitude);
    std::vector<control::Mixer> mixers(n, control::Mixer(setup.mixer));
    control::AttitudeEstimatorInput est_in;
    est_in.specific_force = control::Vec3(0, 0, 9.81);
    est_in.gyro = control::Vec3(0.001, -0.002, 0.0005);
    control::AttitudeLoopInput att_in;
    att_in.rotation_desired = control::rotationFromRollPitchYaw(0.02, -0.01, 0.1);
    const control::Vec3 force(0.3, -0.2, board.team.payload_mass * 9.81 + n * 1.121 * 9.81);
    control::InputVector u;
    for (auto _ : state) {
        const control::AttitudeEstimatorOutput est = estimator.step(est_in);
        att_in.rotation = est.rotation;
        att_in.angular_velocity = est.angular_velocity;
        const control::AttitudeLoopOutput att = loop.step(att_in);
        control::Wrench w;
        w.head<3>() = control::bodyForce(est.rotation, force);
        w.tail<3>() = att.torque;
        control::allocate(setup.control.allocation, w, u);
        for (int i = 0; i < n; ++i) {
            const control::MixerOutput m = mixers[i].step(control::MixerInput{u.segment<4>(4 * i)});
            benchmark::DoNotOptimize(m.command.data());
        }
        att_in.applied_torque = att.torque;
    }
}
BENCHMARK(BM_LeaderFastTickControl)->Arg(2)->Arg(8);

// A console `set control.kp ... control.k_r ...` off the real-time thread:
// checks, Theorem 4's poles, and everything derived rebuilt (makeLeaderParams:
// the team model, the allocation, the ESO's M, eq. 16's discretisation).
// What the console waits before it can hand the set over.
void BM_ParamChangePrepare(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    const BoardConfig board = parseBoardConfig(ringBoard(n), "ring.toml");
    tuning::ParamStore store(board, board);
    tuning::Assignment kp{findParameter("control.kp"), 3, {7.0, 7.0, 35.0, 0.0}};
    tuning::Assignment k_r{findParameter("control.k_r"), 1, {9.0, 0.0, 0.0, 0.0}};
    const tuning::Assignment change[] = {kp, k_r};
    for (auto _ : state) {
        auto proposal = store.prepare(change, true);
        benchmark::DoNotOptimize(&proposal);
    }
}
BENCHMARK(BM_ParamChangePrepare)->Arg(2)->Arg(8);

// What the 1 kHz thread adds to the tick at which a new set becomes current
// (LeaderCore::applyTunables): the gains and derived values copied into the
// controller, the estimation and the supervisor; nothing computed.
void BM_TunablesApplyAtBoundary(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    const BoardConfig board = parseBoardConfig(ringBoard(n), "ring.toml");
    const LeaderParams p = makeLeaderParams(board);
    const control::Mixer mixer(p.mixer);
    control::TeamController controller(p.control, mixer.effectiveness());
    LeaderEstimation estimation(p.estimation);
    FlightSupervisor supervisor(p.supervisor);
    const LeaderTunables t = p.tunables;
    for (auto _ : state) {
        controller.setGains(t.control);
        estimation.setGains(t.estimation);
        supervisor.setParams(t.supervisor);
        benchmark::ClobberMemory();
    }
}
BENCHMARK(BM_TunablesApplyAtBoundary)->Arg(2)->Arg(8);

void BM_LockstepSimulatedSecond(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    const BoardConfig board = parseBoardConfig(ringBoard(n), "ring.toml");
    std::vector<int> ids;
    for (int i = 0; i < n; ++i) ids.push_back(i + 1);
    const sil::Scenario scenario =
        sil::loadScenario(RIGIDLIFT_SOURCE_DIR "/board/scenarios/hover.toml", ids);
    sil::LockstepSim sim(board, scenario, 1);
    double simulated = 0.0, wall = 0.0;
    for (auto _ : state) {
        // One simulated second: 1000 lockstep ticks of every vehicle and the world.
        const auto t0 = std::chrono::steady_clock::now();
        for (int k = 0; k < 1000; ++k) sim.step();
        wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        simulated += 1.0;
        if (sim.time() > 24.0) break;  // stay inside the scenario (hover, then landing)
    }
    state.counters["realtime_factor"] = wall > 0 ? simulated / wall : 0.0;
    state.SetLabel("x real time: " + std::to_string(static_cast<int>(simulated / wall)));
}
BENCHMARK(BM_LockstepSimulatedSecond)
    ->Arg(2)
    ->Arg(4)
    ->Arg(8)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(20);

}  // namespace
