// From the team file to what each role flies with (firmware/flight_params.hpp):
// the one place where board keys meet equations. Runs at boot, and off the
// real-time thread for each run-time parameter change (the tunables); the
// flight core never sees the BoardConfig.
#pragma once

#include <cstdint>

#include "control/mixer.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/flight_params.hpp"

namespace rigidlift::firmware {

// An IMU is unhealthy after timeouts.imu worth of consecutive 1 kHz ticks
// without a sample (LeaderEstimationParams::imu_tick_limit says why ticks).
std::int64_t imuTickLimit(double imu_timeout_s) noexcept;

TeamIdentity makeTeamIdentity(const BoardConfig& config);
control::TeamControllerParams makeTeamControllerParams(const BoardConfig& config);
control::MixerParams makeMixerParams(const BoardConfig& config);
LeaderParams makeLeaderParams(const BoardConfig& config);
FollowerParams makeFollowerParams(const BoardConfig& config, int vehicle_id);
// The run-time tunables of `config`, everything derived included: the
// leader's (from its parameters built from the same config) and what it
// pushes to the followers. Revision 1, no changes.
LeaderTunables makeLeaderTunables(const LeaderParams& params, const BoardConfig& config);
FollowerTunables makeFollowerTunables(const BoardConfig& config);

// The role of vehicle `vehicle_id` with its parameters. Throws ConfigError
// when the id is not in the team file (boot time).
VehicleParams makeVehicleParams(const BoardConfig& config, int vehicle_id);
// The team key and this boot's session into either role's parameters (the
// loader reads no key file: the composer does, and draws the session).
void setCredentials(VehicleParams& v, const link::Credentials& credentials);

}  // namespace rigidlift::firmware
