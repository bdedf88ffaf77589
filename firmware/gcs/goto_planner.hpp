// The prompt's `goto X Y Z YAW`: a minimum-jerk move (control/trajectory.hpp)
// from where the reference rests now to the target, starting now. Its
// duration keeps the min-jerk peak speed, 1.875 d / T (the peak of
// ds/dtau = 30 tau^2 - 60 tau^3 + 30 tau^4 at tau = 1/2), under
// kGotoMaxSpeed and the peak yaw rate under kGotoMaxYawRate, and is at least
// kGotoMinDuration. A goto during a move is refused (the reference would
// otherwise restart from rest mid-flight). No heap: it runs in the 1 kHz loop.
#pragma once

#include "control/trajectory.hpp"

namespace rigidlift::firmware {

inline constexpr double kGotoMaxSpeed = 0.5;     // m/s
inline constexpr double kGotoMaxYawRate = 0.5;   // rad/s
inline constexpr double kGotoMinDuration = 1.0;  // s
inline constexpr double kMinJerkPeakFactor = 1.875;

class GotoPlanner {
  public:
    GotoPlanner(const control::Vec3& start, double start_yaw) noexcept
        : trajectory_(start, start_yaw) {}

    // The reference the ground station streams (it keeps a reference to it).
    const control::Trajectory& trajectory() const noexcept { return trajectory_; }

    // Rest at `position` from now on (before any goto: where the team stands).
    void holdAt(const control::Vec3& position, double yaw) noexcept;

    // A move to the target starting at `now` (s on the trajectory's clock);
    // false when the previous move runs until moveEnd().
    bool request(double now, const control::Vec3& target, double yaw) noexcept;
    double moveEnd() const noexcept { return move_end_; }

    static double moveDuration(const control::Vec3& from, double from_yaw, const control::Vec3& to,
                               double to_yaw) noexcept;

  private:
    control::Trajectory trajectory_;
    double move_end_ = 0.0;
};

}  // namespace rigidlift::firmware
