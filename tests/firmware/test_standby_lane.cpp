// The leader's standby attitude lane on a follower's simulated IMU stream:
// it turns the follower's own-frame samples into system axes with that
// follower's mounting R_i (eq. 21), converges to the true attitude and gyro
// bias, and says when it is fit to fly on.
#include <cmath>

#include "control/math.hpp"
#include "firmware/standby_lane.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
using control::Mat3;
using control::Vec3;

namespace {

constexpr hal::Nanoseconds kMs = 1'000'000;
constexpr double kG = 9.81;

// The paper's pair (Table 1): the leader rolled -0.102 rad about x, the follower +0.107.
const Mat3 kLeaderMounting = control::rotationFromRollPitchYaw(-0.102, 0, 0);
const Mat3 kFollowerMounting = control::rotationFromRollPitchYaw(0.107, 0, 0);

// The leader's own estimation parameters with the default estimator gains:
// k_acc = 1/s, k_acc_bias = k_acc^2/4 (the tilt and bias errors' double pole
// at -k_acc/2 = -0.5/s), and the same for yaw.
LeaderEstimationParams leaderParams() {
    LeaderEstimationParams p;
    p.mounting = kLeaderMounting;
    p.estimator.leader_mounting = kLeaderMounting;
    p.estimator.gravity = kG;
    p.gravity = kG;
    p.imu_tick_limit = 10;
    return p;
}

double angleBetween(const Mat3& a, const Mat3& b) {
    return Eigen::AngleAxisd(Mat3(a.transpose() * b)).angle();
}

// A follower at rest on a team whose attitude is `system`: its gyro reads
// only its bias, its accelerometer the specific force R_i^T R^T g z_I, both
// in its own body frame.
struct Follower {
    Mat3 mounting = kFollowerMounting;
    Mat3 system = control::rotationFromRollPitchYaw(0.03, -0.02, 0.8);
    Vec3 bias = Vec3(0.01, -0.008, 0.005);  // rad/s, within the estimator's 0.1 clamp
    Vec3 rate = Vec3::Zero();               // Omega, system axes
    std::uint32_t sequence = 0;
    bool healthy = true;

    link::FollowerInertial next() {
        link::FollowerInertial m;
        const Vec3 gyro = mounting.transpose() * rate + bias;
        const Vec3 accel = mounting.transpose() * (system.transpose() * Vec3(0, 0, kG));
        for (int k = 0; k < 3; ++k) {
            m.gyro[k] = gyro(k);
            m.accel[k] = accel(k);
        }
        m.sample_age = 300'000;  // 0.3 ms between the sample and its send
        m.sample_sequence = ++sequence;
        m.imu_healthy = healthy;
        return m;
    }
};

// `ticks` 1 kHz ticks of the stream, with the system's mocap yaw at 100 Hz.
void stream(StandbyLane& lane, Follower& f, int ticks, int& tick, double yaw) {
    for (int k = 0; k < ticks; ++k, ++tick) {
        if (tick % 10 == 0) lane.noteMocap();
        lane.sample(f.next(), tick * kMs, yaw);
        lane.endTick(yaw);
    }
}

}  // namespace

TEST_GROUP(StandbyLane){};

TEST(StandbyLane, ConvergesToTheTrueAttitudeAndBiasOnTheFollowersMounting) {
    Follower f;
    StandbyLane lane(leaderParams(), f.mounting);
    int tick = 0;
    stream(lane, f, 40'000, tick, 0.8);
    // Aligned exactly from the averaged accelerometer and the mocap yaw, the
    // lane's only error is the unknown gyro bias (|b| = 0.014 rad/s): a tilt
    // transient of the order b / k_acc = 0.014 rad, decaying as
    // (1 + t/2) e^{-t/2} (the double pole at -0.5/s), 4e-8 of it after 40 s.
    // 1e-5 rad and 1e-5 rad/s leave room for round-off only.
    CHECK(lane.estimation().aligned());
    DOUBLES_EQUAL(0.0, angleBetween(lane.estimate().rotation, f.system), 1e-5);
    for (int k = 0; k < 3; ++k) DOUBLES_EQUAL(f.bias(k), lane.estimate().gyro_bias(k), 1e-5);
    CHECK(lane.usable());
    CHECK(lane.ready());
    // A rate: Omega = R_i (omega_i - b), in system axes.
    f.rate = Vec3(0.3, -0.2, 0.1);
    lane.sample(f.next(), ++tick * kMs, 0.8);
    lane.endTick(0.8);
    for (int k = 0; k < 3; ++k) DOUBLES_EQUAL(f.rate(k), lane.estimate().angular_velocity(k), 1e-5);
}

TEST(StandbyLane, TheMountingIsTheFollowersNotTheLeaders) {
    // The same stream on a lane that wrongly takes the leader's R_1: the
    // follower's body is then read as the leader's, and the system attitude
    // is off by R_2 R_1^T, a roll of 0.107 + 0.102 = 0.209 rad.
    Follower f;
    StandbyLane wrong(leaderParams(), kLeaderMounting);
    int tick = 0;
    stream(wrong, f, 20'000, tick, 0.8);
    DOUBLES_EQUAL(0.209, angleBetween(wrong.estimate().rotation, f.system), 1e-3);
}

TEST(StandbyLane, NotReadyWithoutMotionCaptureYaw) {
    Follower f;
    StandbyLane lane(leaderParams(), f.mounting);
    for (int k = 0; k < 2000; ++k) {
        lane.sample(f.next(), k * kMs, 0.0);
        lane.endTick(0.0);
    }
    CHECK_FALSE(lane.estimation().aligned());  // yaw needs motion capture
    CHECK_FALSE(lane.usable());
    CHECK_FALSE(lane.ready());
}

TEST(StandbyLane, UnusableWhenTheStreamStopsOrTheFollowerCallsItsImuUnhealthy) {
    Follower f;
    StandbyLane lane(leaderParams(), f.mounting);
    int tick = 0;
    stream(lane, f, 5000, tick, 0.8);
    CHECK(lane.ready());
    // imu_tick_limit = 10 ticks without a sample is still healthy, 11 is not.
    for (int k = 0; k < 10; ++k) lane.endTick(0.8);
    CHECK(lane.usable());
    lane.endTick(0.8);
    CHECK_FALSE(lane.usable());
    CHECK_FALSE(lane.ready());
    stream(lane, f, 1, tick, 0.8);  // one fresh sample: usable again
    CHECK(lane.usable());
    f.healthy = false;  // the follower's own verdict travels with each sample
    stream(lane, f, 1, tick, 0.8);
    CHECK_FALSE(lane.usable());
    f.healthy = true;
    stream(lane, f, 1, tick, 0.8);
    CHECK(lane.usable());
}

TEST(StandbyLane, ASampleNotNewerThanTheLastIsIgnored) {
    Follower f;
    StandbyLane lane(leaderParams(), f.mounting);
    f.sequence = 0xFFFFFFFDu;
    int tick = 0;
    stream(lane, f, 2, tick, 0.8);  // samples 0xFFFFFFFE and 0xFFFFFFFF
    LONGS_EQUAL(2, lane.samples());
    stream(lane, f, 2, tick, 0.8);  // the count wraps: 0 and 1 follow (RFC 1982)
    LONGS_EQUAL(4, lane.samples());
    f.sequence = 0xFFFFFFFEu;  // sample 0xFFFFFFFF again: older than 1
    lane.sample(f.next(), tick * kMs, 0.8);
    LONGS_EQUAL(4, lane.samples());
    f.sequence = 0;  // sample 1 again: a duplicate
    lane.sample(f.next(), tick * kMs, 0.8);
    LONGS_EQUAL(4, lane.samples());
    lane.sample(f.next(), tick * kMs, 0.8);  // 2: newer
    LONGS_EQUAL(5, lane.samples());
}
