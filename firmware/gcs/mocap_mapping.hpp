// From the motion-capture system's rigid body to what the leader needs: the
// team's CoM C in the world frame and the system's yaw (Section 4: the
// workstation sends the leader the whole system's position and yaw).
//
// Conventions (the team file's [mocap] table, firmware/config/mocap_config.hpp):
//   axes "z-up": the stream's axes are the world's.
//   axes "y-up" (OptiTrack Motive's default): stream (X, Y up, Z) -> world
//     (x, y, z) = (X, -Z, Y), i.e. A = Rx(+90 deg), a proper rotation. Motive
//     gives a rigid body the stream's axes when it is created, so its body
//     frame is y-up too and the orientation converts as R = A R_stream A^T.
//   yaw_offset: the system body frame is the tracked body's turned by
//     yaw_offset about its z: R_sys = R_tracked Rz(yaw_offset).
//   marker_offset: C - (the rigid body's origin), in the system body frame:
//     C = p_tracked + R_sys marker_offset (a tilted team moves C with it).
// The absent table is the identity: the live SIL's world streams C, z-up.
#pragma once

#include <Eigen/Geometry>

#include "control/math.hpp"
#include "firmware/config/mocap_config.hpp"
#include "firmware/ground/ground_station.hpp"

namespace rigidlift::firmware {

// One rigid body as the motion-capture system streams it, in its own axes.
struct RigidBodyPose {
    control::Vec3 position = control::Vec3::Zero();                   // m
    Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // body -> stream axes
};

struct TeamPose {
    control::Vec3 position = control::Vec3::Zero();  // C, world frame, m
    double yaw = 0.0;                                // rad, (-pi, pi]
};

// Pure; the quaternion need not be normalised (it is normalised here).
TeamPose mapRigidBody(const MocapConfig& config, const RigidBodyPose& raw) noexcept;

// A motion-capture client that delivers raw rigid bodies (a NatNet or VRPN
// client on the rig: a later issue).
class RigidBodySource {
  public:
    virtual ~RigidBodySource() = default;
    // The newest pose, if one arrived since the last call; `time` is when it
    // was taken, on the ground station's clock.
    virtual bool poll(RigidBodyPose& pose, hal::Nanoseconds& time) noexcept = 0;
};

// A RigidBodySource seen through the team file's mapping, as GroundStation wants it.
class MappedMocapSource final : public MocapSource {
  public:
    MappedMocapSource(const MocapConfig& config, RigidBodySource& source) noexcept
        : config_(config), source_(source) {}
    bool poll(MocapFix& fix) noexcept override;

  private:
    const MocapConfig& config_;
    RigidBodySource& source_;
};

}  // namespace rigidlift::firmware
