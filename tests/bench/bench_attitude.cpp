// Per-tick cost of the 1 kHz attitude path: one attitude-loop step (eqs. 16
// and 19), one leader-estimator step, one per-vehicle mixer step. Inputs vary
// a little every iteration so no branch or result is constant-folded.
#include <benchmark/benchmark.h>

#include <cmath>

#include "control/attitude_estimator.hpp"
#include "control/attitude_loop.hpp"
#include "control/mixer.hpp"

using namespace rigidlift::control;

namespace {

void BM_AttitudeLoopStep(benchmark::State& state) {
    AttitudeLoopParams p;
    p.inertia << 0.779193442, -0.02762144, 0.000049324, -0.02762144, 0.0176910741, 0.0012232383,
        0.000049324, 0.0012232383, 0.7897326239;
    p.gamma = 5.0;
    AttitudeLoop loop(p);
    loop.reset(Vec3::Zero());
    AttitudeLoopInput in;
    in.rotation = rotationFromRollPitchYaw(0.05, -0.03, 0.4);
    in.rotation_desired = rotationFromRollPitchYaw(0.0, 0.02, 0.5);
    in.angular_velocity = Vec3(0.1, -0.05, 0.02);
    in.angular_velocity_desired = Vec3(0.0, 0.0, 0.1);
    in.angular_acceleration_desired = Vec3(0.01, 0.0, 0.0);
    double phase = 0.0;
    for (auto _ : state) {
        phase += 1e-6;
        in.angular_velocity.x() = 0.1 + phase;
        const AttitudeLoopOutput out = loop.step(in);
        in.applied_torque = out.torque;
        benchmark::DoNotOptimize(out.torque.data());
        benchmark::ClobberMemory();
    }
}
BENCHMARK(BM_AttitudeLoopStep);

void BM_AttitudeEstimatorStep(benchmark::State& state) {
    AttitudeEstimatorParams p;
    p.leader_mounting = rotationFromRollPitchYaw(-0.102, 0.0, 0.0);
    AttitudeEstimator est(p);
    est.reset(Mat3::Identity());
    AttitudeEstimatorInput in;
    in.gyro = Vec3(0.01, -0.02, 0.03);
    in.specific_force = p.leader_mounting.transpose() * Vec3(0.1, 0.0, 9.81);
    long k = 0;
    for (auto _ : state) {
        in.mocap_valid = (++k % 10) == 0;  // 100 Hz mocap, as in the paper
        in.mocap_yaw = 1e-6 * static_cast<double>(k % 1000);
        const AttitudeEstimatorOutput out = est.step(in);
        benchmark::DoNotOptimize(out.rotation.data());
        benchmark::ClobberMemory();
    }
}
BENCHMARK(BM_AttitudeEstimatorStep);

void BM_MixerStep(benchmark::State& state) {
    Mixer mixer(MixerParams{});
    MixerInput in;
    in.u << 11.0, 0.05, -0.03, 0.002;
    double phase = 0.0;
    for (auto _ : state) {
        phase += 1e-7;
        in.u(3) = 0.002 + phase;
        const MixerOutput out = mixer.step(in);
        benchmark::DoNotOptimize(out.command.data());
        benchmark::ClobberMemory();
    }
}
BENCHMARK(BM_MixerStep);

}  // namespace
