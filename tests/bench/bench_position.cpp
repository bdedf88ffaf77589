// One 100 Hz step: the position loop (eq. 9 ESO + eq. 13) and the desired
// attitude with its analytic Omega_d, Omega_d' (eq. 15), Table 2's gains.
#include <benchmark/benchmark.h>

#include <cmath>

#include "control/attitude_reference.hpp"
#include "control/position_loop.hpp"

using namespace rigidlift::control;

namespace {

void BM_PositionStep(benchmark::State& state) {
    PositionLoopParams p;
    p.mass = 2.695;
    p.w0 = 1.5;
    p.kp = Vec3(6.9, 5.56, 35.0);
    p.ki = Vec3(0.492, 0.588, 2.8);
    p.kd = Vec3(10.8, 7.87, 23.3);
    p.integral_limit = 2.0;
    p.disturbance_limit = 5.0;
    p.max_force = 52.0;
    PositionLoop loop(p);
    loop.reset(Vec3::Zero(), Mat3::Identity());
    AttitudeReferenceParams ap;
    ap.max_tilt = 0.5;
    ap.min_force = 0.5;
    PositionLoopInput in;
    in.reference.position = Vec3(0.1, -0.1, 0.6);
    in.reference.yaw = 0.2;
    int k = 0;
    for (auto _ : state) {
        // A measurement that moves, so no branch is predicted from a constant.
        in.measured_position = Vec3(0.01 * std::sin(0.01 * k), 0.0, 0.5);
        ++k;
        const PositionLoopOutput out = loop.step(in);
        AttitudeReferenceInput ai;
        ai.force = out.force;
        ai.force_rate = out.force_rate;
        ai.force_acceleration = out.force_acceleration;
        ai.yaw = in.reference.yaw;
        ai.yaw_rate = in.reference.yaw_rate;
        ai.yaw_acceleration = in.reference.yaw_acceleration;
        const AttitudeSetpoint s = attitudeSetpoint(ap, ai);
        benchmark::DoNotOptimize(s.rotation.data());
        benchmark::DoNotOptimize(s.angular_acceleration.data());
        benchmark::ClobberMemory();
    }
}
BENCHMARK(BM_PositionStep);

}  // namespace
