#include "firmware/gcs/mocap_mapping.hpp"

namespace rigidlift::firmware {
namespace {

// Stream axes -> world axes (see the header).
control::Mat3 axesRotation(MocapAxes axes) noexcept {
    control::Mat3 a = control::Mat3::Identity();
    if (axes == MocapAxes::kYUp) {
        a << 1, 0, 0,  //
            0, 0, -1,  //
            0, 1, 0;
    }
    return a;
}

}  // namespace

TeamPose mapRigidBody(const MocapConfig& config, const RigidBodyPose& raw) noexcept {
    const control::Mat3 a = axesRotation(config.axes);
    const control::Mat3 r_stream = raw.orientation.normalized().toRotationMatrix();
    const control::Mat3 r_tracked = a * r_stream * a.transpose();
    const control::Mat3 r_sys =
        r_tracked * Eigen::AngleAxisd(config.yaw_offset, control::Vec3::UnitZ()).toRotationMatrix();
    TeamPose out;
    out.position = a * raw.position + r_sys * config.marker_offset;
    out.yaw = control::rollPitchYawFromRotation(r_sys).z();  // atan2: in (-pi, pi]
    return out;
}

bool MappedMocapSource::poll(MocapFix& fix) noexcept {
    RigidBodyPose pose;
    hal::Nanoseconds time = 0;
    if (!source_.poll(pose, time)) return false;
    const TeamPose team = mapRigidBody(config_, pose);
    fix.valid = team.position.allFinite() && std::isfinite(team.yaw);
    fix.time = time;
    fix.position = team.position;
    fix.yaw = team.yaw;
    return true;
}

}  // namespace rigidlift::firmware
