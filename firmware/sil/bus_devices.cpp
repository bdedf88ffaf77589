#include "firmware/sil/bus_devices.hpp"

#include "base/time.hpp"

namespace rigidlift::firmware::sil {

namespace {

// Start-up steps one tick may take: the driver asks for the next one at most
// every 0.5 ms (its suspended-write gap), so two fall due in a 1 ms tick.
constexpr int kServiceStepsPerTick = 4;
constexpr int kFirstEscNodeId = 10;

}  // namespace

BusDeviceSetup busDeviceSetup(const BoardConfig& board, const hal::host::SimParams& sim,
                              std::uint64_t seed, int vehicle) {
    BusDeviceSetup s;
    const ImuDeviceConfig& imu = board.devices.imu;
    const EscDeviceConfig& esc = board.devices.esc;
    s.imu = bmi160Config(imu);
    // The chip is mounted as the board file says; the vehicle's own mounting
    // error is the World's (true R_i), so the model's axes are the nominal ones.
    s.imu_model.sensor_to_body = imu.sensor_to_body;
    s.imu_model.gyro_noise_density = sim.gyro_noise_density;
    s.imu_model.accel_noise_density = sim.accel_noise_density;
    s.imu_model.gyro_bias = sim.gyro_bias;
    s.imu_model.seed = seed + 100 + static_cast<std::uint64_t>(vehicle);
    s.escs = droneCanEscConfig(esc);
    for (int k = 0; k < hal::kRotorsPerVehicle; ++k) {
        hal::host::EscModelConfig& m = s.esc_models[k];
        m.node_id = kFirstEscNodeId + k;
        m.rotor = k;
        m.esc_index = esc.index[k];
        m.status_period = base::toNanoseconds(1.0 / esc.status_rate);
        m.command_timeout = base::toNanoseconds(esc.command_timeout);
        m.rpm_per_command = esc.full_rpm;
        m.hold_on_timeout = sim.esc_hold_on_timeout == 1.0;
    }
    return s;
}

VehicleBusDevices::VehicleBusDevices(const hal::host::ImuTruthSource& truth,
                                     hal::host::RotorSink& rotors, const hal::Clock& clock,
                                     const BusDeviceSetup& setup)
    : imu_model_(truth, clock, setup.imu_model),
      imu_driver_(imu_model_, clock, setup.imu),
      bus_(clock),
      esc_driver_(bus_.driverEndpoint(), clock, setup.escs) {
    for (int k = 0; k < hal::kRotorsPerVehicle; ++k)
        esc_models_[k] = std::make_unique<hal::host::EscModel>(bus_, rotors, setup.esc_models[k]);
}

hal::Nanoseconds VehicleBusDevices::service(hal::Nanoseconds) noexcept {
    return drivers::Bmi160::kNever;
}

void VehicleBusDevices::afterTick(hal::Nanoseconds now) noexcept {
    for (int k = 0; k < kServiceStepsPerTick && imu_driver_.nextServiceTime() <= now; ++k)
        imu_driver_.service(now);
    stepBus();
}

void VehicleBusDevices::setImuFailed(bool failed) noexcept {
    imu_model_.setPresence(failed ? hal::host::Bmi160Model::Presence::kAbsentMisoHigh
                                  : hal::host::Bmi160Model::Presence::kPresent);
}

void VehicleBusDevices::setEscSilent(int rotor, bool silent) noexcept {
    if (rotor < 0 || rotor >= hal::kRotorsPerVehicle) return;
    if (silent == scenario_esc_silent_[rotor]) return;
    scenario_esc_silent_[rotor] = silent;
    esc_models_[rotor]->setFault(silent ? hal::host::EscModelFault::kSilent
                                        : hal::host::EscModelFault::kNone);
}

void VehicleBusDevices::setImuStuck(bool stuck) noexcept {
    if (stuck == scenario_imu_stuck_) return;
    scenario_imu_stuck_ = stuck;
    imu_model_.setStuck(stuck);
}

void VehicleBusDevices::logBusTo(std::FILE* out, const char* interface, hal::Nanoseconds epoch) {
    candump_ = std::make_unique<hal::host::CandumpLog>(out, interface, epoch);
    bus_.setObserver(candump_.get());
}

bool VehicleBusDevices::flushLog() noexcept {
    return candump_ == nullptr || candump_->flush();
}

bool VehicleBusDevices::stopLog() noexcept {
    const bool ok = flushLog();
    bus_.setObserver(nullptr);
    candump_.reset();  // before its file is closed: nothing may write to it after
    return ok;
}

std::size_t BusLogRing::drainTo(hal::host::CandumpLog& log) noexcept {
    std::size_t n = 0;
    Entry e;
    while (ring_.pop(e)) {
        log.write(e.time, e.frame);
        ++n;
    }
    return n;
}

LiveBusDevices::LiveBusDevices(hal::host::WorldClient& world, const hal::Clock& clock,
                               const BusDeviceSetup& setup)
    : world_(world), devices_(world, world, clock, setup) {}

void LiveBusDevices::afterTick(hal::Nanoseconds now) noexcept {
    if (world_.poll()) {
        const hal::host::wire::ImuFrame& f = world_.lastFrame();
        if (!errors_known_) {
            devices_.imuModel().setSensorErrors(f.gyro_noise_density, f.accel_noise_density,
                                                f.gyro_bias, f.noise_seed);
            errors_known_ = true;
        }
        devices_.setImuFailed(f.failed);
    } else if (!errors_known_) {
        // No world yet: no chip on the bus either, or the driver would align
        // the estimator on a model reading zero truth.
        devices_.setImuFailed(true);
    }
    devices_.afterTick(now);
    world_.flush();
}

}  // namespace rigidlift::firmware::sil
