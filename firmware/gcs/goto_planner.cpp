#include "firmware/gcs/goto_planner.hpp"

#include <algorithm>
#include <cmath>

namespace rigidlift::firmware {

double GotoPlanner::moveDuration(const control::Vec3& from, double from_yaw,
                                 const control::Vec3& to, double to_yaw) noexcept {
    const double by_speed = kMinJerkPeakFactor * (to - from).norm() / kGotoMaxSpeed;
    const double by_yaw = kMinJerkPeakFactor * std::abs(to_yaw - from_yaw) / kGotoMaxYawRate;
    return std::max({kGotoMinDuration, by_speed, by_yaw});
}

void GotoPlanner::holdAt(const control::Vec3& position, double yaw) noexcept {
    trajectory_ = control::Trajectory(position, yaw);
    move_end_ = 0.0;
}

bool GotoPlanner::request(double now, const control::Vec3& target, double yaw) noexcept {
    if (now < move_end_) return false;
    const control::ReferenceSample here = trajectory_.sample(now);  // at rest
    const double duration = moveDuration(here.position, here.yaw, target, yaw);
    control::Trajectory next(here.position, here.yaw);
    if (now > 0.0) {
        // Hold until now: a setpoint's segment starts at the previous one's time.
        next.add({now, here.position, here.yaw, control::SetpointShape::kStep});
    }
    next.add({now + duration, target, yaw, control::SetpointShape::kMinJerk});
    trajectory_ = next;
    move_end_ = now + duration;
    return true;
}

}  // namespace rigidlift::firmware
