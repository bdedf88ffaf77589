#include "firmware/sil/sim_world.hpp"

#include <cmath>

namespace rigidlift::firmware::sil {

using control::Vec3;

hal::host::RotorGeometry rotorGeometry(const RotorLayout& rotors) {
    hal::host::RotorGeometry geometry;
    for (int k = 0; k < 4; ++k) {
        const double a = rotors.rotor_azimuth(k);
        geometry.positions[k] = rotors.arm_length * Vec3(std::cos(a), std::sin(a), 0.0);
        geometry.spin[k] = rotors.rotor_spin(k);
    }
    geometry.yaw_moment_per_thrust = rotors.yaw_moment_per_thrust;
    geometry.thrust_model_factor = rotors.thrust_model_factor;
    return geometry;
}

std::unique_ptr<hal::host::World> makeWorld(const BoardConfig& board, const Scenario& scenario,
                                            std::uint64_t seed) {
    const hal::host::SimParams& p = scenario.sim;
    auto world = std::make_unique<hal::host::World>(hal::host::trueTeam(board.team, p, seed), p,
                                                    scenario.start_position, scenario.start_yaw);
    const hal::host::RotorGeometry geometry = rotorGeometry(board.rotors);
    for (int i = 0; i < board.vehicle_count; ++i) world->setRotorGeometry(i, geometry);
    return world;
}

std::unique_ptr<hal::host::SimMocap> makeMocap(const hal::host::World& world,
                                               const hal::Clock& clock, const BoardConfig& board,
                                               const Scenario& scenario, std::uint64_t seed) {
    auto mocap = std::make_unique<hal::host::SimMocap>(world, clock, scenario.sim, seed + 11);
    const control::TeamModel nominal = control::buildTeamModel(board.team);
    mocap->setMarkerOffset(nominal.com_design - world.mass().com_design);
    for (const ScenarioEvent& e : scenario.events) {
        if (e.kind == EventKind::kMocapDropout) mocap->setDropout(e.t, e.t + e.duration);
    }
    return mocap;
}

void applyDisturbances(hal::host::World& world, const Scenario& scenario, double t) noexcept {
    Vec3 force = Vec3::Zero(), torque = Vec3::Zero();
    for (const Disturbance& d : scenario.disturbances) {
        if (t >= d.from && t < d.to) {
            force += d.force;
            torque += d.torque;
        }
    }
    world.setDisturbance(force, torque);
}

void applyRotorFaults(hal::host::World& world, const ActiveFaults& faults) noexcept {
    for (int i = 0; i < world.vehicleCount(); ++i) {
        for (int k = 0; k < hal::kRotorsPerVehicle; ++k)
            world.setRotorThrustScale(i, k, faults.rotor_scale[i][k]);
    }
}

bool SimMocapSource::poll(MocapFix& fix) noexcept {
    hal::host::MocapSample s;
    if (!mocap_.read(s)) return false;
    fix.valid = true;
    fix.time = s.time + offset_;
    fix.position = s.position;
    fix.yaw = s.yaw;
    return true;
}

SimTeamDevices makeTeamDevices(hal::host::World& world, const hal::Clock& clock,
                               const BoardConfig& board, const hal::host::SimParams& params,
                               std::uint64_t seed) {
    SimTeamDevices d;
    const int n = world.vehicleCount();
    for (int i = 0; i < n; ++i) {
        d.clocks.push_back(
            std::make_unique<hal::host::OffsetClock>(clock, kVehicleClockOffset * (i + 1)));
        d.world_ends.push_back(std::make_unique<hal::host::WorldVehicle>(world, i));
        hal::host::WorldVehicle& end = *d.world_ends.back();
        d.devices.push_back(std::make_unique<VehicleBusDevices>(
            end, end, *d.clocks.back(), busDeviceSetup(board, params, seed, i)));
    }
    d.clocks.push_back(std::make_unique<hal::host::OffsetClock>(clock, kGroundClockOffset));
    return d;
}

ActiveFaults activeFaults(const Scenario& scenario, const BoardConfig& board, double t) noexcept {
    ActiveFaults f;
    for (const ScenarioEvent& e : scenario.events) {
        if (!(e.t <= t && t < e.t + e.duration)) continue;
        for (int i = 0; i < board.vehicle_count; ++i) {
            if (board.vehicles[i].id != e.vehicle) continue;
            if (e.kind == EventKind::kFollowerLinkLoss) f.follower_link_down[i] = true;
            if (e.kind == EventKind::kImuFault) f.imu_failed[i] = true;
            if (e.kind == EventKind::kImuStuck) f.imu_stuck[i] = true;
            if (e.rotor >= 0 && e.rotor < hal::kRotorsPerVehicle) {
                if (e.kind == EventKind::kEscSilent) f.esc_silent[i][e.rotor] = true;
                if (e.kind == EventKind::kRotorThrust) f.rotor_scale[i][e.rotor] *= e.scale;
            }
        }
        if (e.kind == EventKind::kGroundLinkLoss) f.ground_link_down = true;
    }
    return f;
}

}  // namespace rigidlift::firmware::sil
