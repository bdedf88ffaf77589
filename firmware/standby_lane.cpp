#include "firmware/standby_lane.hpp"

namespace rigidlift::firmware {

LeaderEstimationParams laneParams(LeaderEstimationParams p,
                                  const control::Mat3& mounting) noexcept {
    p.mounting = mounting;
    p.estimator.leader_mounting = mounting;
    return p;
}

LeaderEstimationGains laneGains(const LeaderEstimationGains& g,
                                const control::Mat3& mounting) noexcept {
    LeaderEstimationGains out = g;
    out.params = laneParams(g.params, mounting);
    return out;
}

StandbyLane::StandbyLane(const LeaderEstimationParams& leader, const control::Mat3& mounting)
    : mounting_(mounting), lane_(laneParams(leader, mounting)) {}

void StandbyLane::setGains(const LeaderEstimationGains& leader) noexcept {
    lane_.setGains(laneGains(leader, mounting_));
}

void StandbyLane::sample(const link::FollowerInertial& m, hal::Nanoseconds sender_timestamp,
                         double mocap_yaw) noexcept {
    // The receiver has already refused replays and older datagrams of this
    // type; the sample's own count also guards against a sample sent twice.
    // RFC 1982 comparison, as the receiver's window: the count wraps.
    if (sequence_seen_ && static_cast<std::int32_t>(m.sample_sequence - last_sequence_) <= 0)
        return;
    sequence_seen_ = true;
    last_sequence_ = m.sample_sequence;
    follower_imu_healthy_ = m.imu_healthy;
    hal::ImuSample s;
    s.time = sender_timestamp - m.sample_age;  // the follower's clock
    s.gyro = control::Vec3(m.gyro[0], m.gyro[1], m.gyro[2]);
    s.accel = control::Vec3(m.accel[0], m.accel[1], m.accel[2]);
    lane_.imuTick(&s, mocap_yaw);
    sampled_this_tick_ = true;
    ++samples_;
}

void StandbyLane::endTick(double mocap_yaw) noexcept {
    if (!sampled_this_tick_) lane_.imuTick(nullptr, mocap_yaw);
    sampled_this_tick_ = false;
}

}  // namespace rigidlift::firmware
