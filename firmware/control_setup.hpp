// From the team file to the parameters of every control/ module: the one
// place where board keys meet equations.
#pragma once

#include <cstdint>

#include "base/rates.hpp"
#include "control/allocation.hpp"
#include "control/attitude_estimator.hpp"
#include "control/attitude_loop.hpp"
#include "control/attitude_reference.hpp"
#include "control/bounded_allocation.hpp"
#include "control/mixer.hpp"
#include "control/position_loop.hpp"
#include "control/reference_shaper.hpp"
#include "control/team_model.hpp"
#include "firmware/board_config.hpp"

namespace rigidlift::firmware {

// The rate groups (Section 4): base/rates.hpp.
using base::kFastRateHz;
using base::kSlowRateHz;
using base::kTicksPerSlowTick;

// An IMU is unhealthy after timeouts.imu worth of consecutive 1 kHz ticks
// without a sample. Counted in the vehicle's own ticks, not in clock time, so
// that a stall of the whole board (its real-time thread woken late, as a VM
// or a loaded SIL host does) is not mistaken for a dead IMU: a tick that did
// not run did not miss a sample. On an undisturbed 1 kHz loop the two agree.
inline std::int64_t imuTickLimit(double imu_timeout_s) {
    return static_cast<std::int64_t>(imu_timeout_s * kFastRateHz + 0.5);
}

struct ControlSetup {
    control::TeamModel model;
    control::Allocation allocation;
    control::PositionLoopParams position;
    control::AttitudeReferenceParams reference;
    control::AttitudeLoopParams attitude;
    control::AttitudeEstimatorParams estimator;
    control::MixerParams mixer;
    control::BoundedAllocationParams bounded;
    control::ReferenceShaperParams shaper;  // used when config.allocator is kBounded
};

ControlSetup makeControlSetup(const BoardConfig& config);
// The mixer's part alone (a follower needs nothing else).
control::MixerParams makeMixerParams(const BoardConfig& config);

}  // namespace rigidlift::firmware
