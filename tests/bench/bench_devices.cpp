// One vehicle's devices per 1 kHz tick in SIL: what the firmware pays on the
// board (the BMI160 driver's FIFO read, the DroneCAN driver's RawCommand,
// ArmingStatus and Status handling) plus what only the simulator pays (the
// register model's frames, the CAN bus and four ESC models). A vehicle
// hovering in the world; the drivers started before timing.
#include <benchmark/benchmark.h>

#include <string>

#include "firmware/config/board_config.hpp"
#include "firmware/sil/bus_devices.hpp"
#include "hal/host/lockstep_clock.hpp"

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

void BM_VehicleBusDevicesTick(benchmark::State& state) {
    const BoardConfig board =
        loadBoardConfig(std::string(RIGIDLIFT_SOURCE_DIR) + "/board/qdrone-pair.toml");
    const hal::host::SimParams params;
    hal::host::LockstepClock clock;
    hal::host::World world(hal::host::trueTeam(board.team, params, 1), params,
                           control::Vec3::Zero(), 0.0);
    hal::host::WorldVehicle end(world, 0);
    sil::VehicleBusDevices devices(end, end, clock, sil::busDeviceSetup(board, params, 1, 0));
    const hal::RotorCommands hover{0.45, 0.45, 0.45, 0.45};
    hal::ImuSample sample;
    // Start-up (about 0.2 s) and the ESCs' first Status, untimed.
    for (int k = 0; k < 500; ++k) {
        devices.imu().read(sample);
        devices.motors().write(hover, true);
        devices.afterTick(clock.now());
        clock.advance(1'000'000);
    }
    if (devices.imu().fault() != hal::ImuFault::kNone) state.SkipWithError("IMU not started");
    for (auto _ : state) {
        benchmark::DoNotOptimize(devices.imu().read(sample));
        devices.motors().write(hover, true);
        devices.afterTick(clock.now());
        clock.advance(1'000'000);
        benchmark::ClobberMemory();
    }
}
BENCHMARK(BM_VehicleBusDevicesTick);

}  // namespace
