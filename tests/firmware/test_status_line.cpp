// The ground station's telemetry lines (firmware/gcs/status_line.hpp) and the
// mapped motion-capture source a rig client will plug into.
#include <algorithm>
#include <string>

#include "firmware/gcs/mocap_mapping.hpp"
#include "firmware/gcs/status_line.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

bool contains(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
}

}  // namespace

TEST_GROUP(StatusLine){};

TEST(StatusLine, ShowsModeErrorsFollowersLinksAndTiming) {
    GcsSnapshot s;
    s.started = true;
    s.telemetry_seen = true;
    s.t = 12.3;
    s.telemetry_age = 7'400'000;  // 7.4 ms -> "7 ms"
    link::Telemetry& m = s.telemetry;
    m.mode = Mode::kFlying;
    m.position_error = {0.012, -0.003, 0.02};
    m.follower_count = 2;
    m.followers[0] = {2, true, 3};
    m.followers[0].params_confirmed = true;
    m.followers[1] = {5, false, link::kNeverHeardMs};
    m.links.accepted = 1234;
    m.param_revision = 3;
    m.links.lost = 2;
    m.timing.tick_count = 98765;
    m.timing.deadline_misses = 1;
    m.timing.max_lateness = 85'000;  // 85 us
    const std::string text = formatStatus(s);
    const std::string context = "'" + text + "'";
    CHECK_TEXT(contains(text, "t   12.30 s"), context.c_str());
    CHECK_TEXT(contains(text, "flying"), context.c_str());
    CHECK_TEXT(contains(text, "err +0.012 -0.003 +0.020 m"), context.c_str());
    CHECK_TEXT(contains(text, "age 7 ms"), context.c_str());
    CHECK_TEXT(contains(text, "followers 2:alive/3ms 5:DEAD/never"), context.c_str());
    CHECK_TEXT(contains(text, "accepted 1234 "), context.c_str());
    CHECK_TEXT(contains(text, "lost 2 "), context.c_str());
    CHECK_TEXT(contains(text, "loop: 98765 ticks, 1 misses, max late 85 us"), context.c_str());
    CHECK_TEXT(contains(text, "params: revision 3"), context.c_str());
    CHECK_TEXT(contains(text, "\n"), context.c_str());  // two lines
}

TEST(StatusLine, NamesWhyArmingIsRefusedAndWhichFollowersEscFailed) {
    GcsSnapshot s;
    s.started = true;
    s.telemetry_seen = true;
    link::Telemetry& m = s.telemetry;
    m.mode = Mode::kDisarmed;
    m.follower_count = 1;
    m.followers[0] = {2, true, 3};
    m.followers[0].esc_fault = hal::EscFault::kMissing;
    m.followers[0].params_confirmed = true;
    m.failures = kFailMocap | kFailEsc;
    const std::string text = formatStatus(s);
    const std::string context = "'" + text + "'";
    CHECK_TEXT(contains(text, "2:alive/3ms/ESC missing"), context.c_str());
    CHECK_TEXT(contains(text, "failing: mocap esc"), context.c_str());
    CHECK_TEXT(contains(text, "failing: mocap esc\n"), context.c_str());  // no "params"
    CHECK_FALSE(contains(text, "unconfirmed"));
    // A follower that has not confirmed the pushed parameters: named, and why arming fails.
    m.followers[0].esc_fault = hal::EscFault::kNone;
    m.followers[0].params_confirmed = false;
    m.failures = kFailParams;
    const std::string unconfirmed = formatStatus(s);
    CHECK_TEXT(contains(unconfirmed, "2:alive/3ms/params unconfirmed"), unconfirmed.c_str());
    CHECK_TEXT(contains(unconfirmed, "failing: params"), unconfirmed.c_str());
    m.failures = 0;
    CHECK_FALSE(contains(formatStatus(s), "failing"));
}

TEST(StatusLine, AParameterChangeReadsAsTheIssueShowsIt) {
    link::ParamChanged p;
    p.revision = 2;
    p.tick = 10001;
    p.width = 3;
    const std::string name = "control.kp";
    std::copy(name.begin(), name.end(), p.name.begin());
    p.old_value = {6.9, 5.56, 35.0, 0.0};
    p.new_value = {7.0, 5.56, 35.0, 0.0};
    STRCMP_EQUAL("param control.kp 6.9 5.56 35 -> 7 5.56 35 at tick 10001 (revision 2)",
                 formatParamChanged(p).c_str());
    p.width = 1;
    p.name.fill('k');  // 32 characters, no terminator
    STRCMP_EQUAL(("param " + std::string(32, 'k') + " 6.9 -> 7 at tick 10001 (revision 2)").c_str(),
                 formatParamChanged(p).c_str());
}

// The attitude lanes (leader.hpp): flying on the first follower's IMU after
// the leader's own failed, and whether that standby is fit to take over.
TEST(StatusLine, ShowsWhichAttitudeLaneTheLoopFliesOn) {
    GcsSnapshot s;
    s.started = true;
    s.telemetry_seen = true;
    link::Telemetry& m = s.telemetry;
    m.mode = Mode::kFailsafe;
    m.follower_count = 1;
    m.followers[0] = {2, true, 3};
    m.failures = kFailImu;
    m.standby_lane = true;
    m.standby_ready = true;
    const std::string standby = formatStatus(s);
    CHECK_TEXT(contains(standby, "attitude: STANDBY lane  failing: imu"), standby.c_str());
    m.standby_lane = false;
    m.failures = 0;
    CHECK_TEXT(contains(formatStatus(s), "attitude: own lane, standby ready"), "ready");
    m.standby_ready = false;
    CHECK_TEXT(contains(formatStatus(s), "attitude: own lane, standby not ready"), "not ready");
    m.follower_count = 0;  // a team of one has no standby lane
    CHECK_FALSE(contains(formatStatus(s), "attitude:"));
}

TEST(StatusLine, BeforeTheStartAndBeforeTelemetry) {
    GcsSnapshot s;
    CHECK(contains(formatStatus(s), "waiting for the world"));
    s.started = true;
    s.t = 1.5;
    CHECK(contains(formatStatus(s), "no telemetry from the leader yet"));
}

namespace {

class OnePose final : public RigidBodySource {
  public:
    bool poll(RigidBodyPose& pose, hal::Nanoseconds& time) noexcept override {
        if (given) return false;
        given = true;
        pose.position = control::Vec3(1.0, 2.0, 3.0);  // y-up stream
        time = 42;
        return true;
    }
    bool given = false;
};

}  // namespace

TEST_GROUP(MappedMocapSource){};

TEST(MappedMocapSource, AppliesTheTeamFilesMapping) {
    MocapConfig c;
    c.axes = MocapAxes::kYUp;
    c.yaw_offset = 0.25;
    OnePose raw;
    MappedMocapSource source(c, raw);
    MocapFix fix;
    CHECK(source.poll(fix));
    CHECK(fix.valid);
    CHECK_EQUAL(42, fix.time);
    DOUBLES_EQUAL(-3.0, fix.position.y(), 1e-12);  // world y = -Z
    DOUBLES_EQUAL(2.0, fix.position.z(), 1e-12);   // world z = Y
    DOUBLES_EQUAL(0.25, fix.yaw, 1e-12);
    CHECK_FALSE(source.poll(fix));
}
