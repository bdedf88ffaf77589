// The team file's [mocap] table and the mapping from a tracked rigid body to
// C's position and yaw in the world frame (firmware/gcs/mocap_mapping.hpp).
// Expected values are derived by hand from the documented conventions.
#include <cmath>
#include <string>

#include "board_text.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/gcs/mocap_mapping.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;

namespace {

constexpr double kTight = 1e-12;  // double rounding of a few products

std::string withMocap(const std::string& table) {
    return std::string(test::kValidBoard) + "[mocap]\n" + table;
}

// 1-based line of `needle` in `text`.
int lineIn(const std::string& text, const std::string& needle) {
    int line = 1;
    const auto at = text.find(needle);
    for (std::size_t k = 0; k < at && k < text.size(); ++k) line += text[k] == '\n';
    return line;
}

void expectRejected(const std::string& text, const std::string& needle, const std::string& key,
                    const std::string& reason) {
    std::string message;
    try {
        parseBoardConfig(text, "unit.toml");
    } catch (const ConfigError& e) {
        message = e.what();
    }
    const std::string context = "message was: '" + message + "'";
    const std::string where = "unit.toml:" + std::to_string(lineIn(text, needle)) + ":";
    CHECK_TEXT(message.rfind(where, 0) == 0, context.c_str());
    CHECK_TEXT(message.find(" " + key + ": ") != std::string::npos, context.c_str());
    CHECK_TEXT(message.find(reason) != std::string::npos, context.c_str());
}

Eigen::Quaterniond about(const control::Vec3& axis, double angle) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
}

}  // namespace

TEST_GROUP(MocapConfig){};

TEST(MocapConfig, AbsentTableIsTheIdentity) {
    const BoardConfig c = parseBoardConfig(test::kValidBoard, "unit.toml");
    CHECK_FALSE(c.mocap.present);
    CHECK(c.mocap.axes == MocapAxes::kZUp);
    DOUBLES_EQUAL(0.0, c.mocap.marker_offset.norm(), 0.0);
    DOUBLES_EQUAL(0.0, c.mocap.yaw_offset, 0.0);
}

TEST(MocapConfig, EveryKeyLoads) {
    const BoardConfig c = parseBoardConfig(
        withMocap("axes = \"y-up\"\nmarker_offset = [0.01, -0.02, 0.15]\nyaw_offset = 1.5\n"),
        "unit.toml");
    CHECK(c.mocap.present);
    CHECK(c.mocap.axes == MocapAxes::kYUp);
    DOUBLES_EQUAL(-0.02, c.mocap.marker_offset.y(), 0.0);
    DOUBLES_EQUAL(0.15, c.mocap.marker_offset.z(), 0.0);
    DOUBLES_EQUAL(1.5, c.mocap.yaw_offset, 0.0);
}

TEST(MocapConfig, OffsetsDefaultToZeroWhenTheAxesAreGiven) {
    const BoardConfig c = parseBoardConfig(withMocap("axes = \"z-up\"\n"), "unit.toml");
    CHECK(c.mocap.present);
    DOUBLES_EQUAL(0.0, c.mocap.marker_offset.norm(), 0.0);
    DOUBLES_EQUAL(0.0, c.mocap.yaw_offset, 0.0);
}

TEST(MocapConfig, BadKeysAreRejectedWithFileLineKeyAndReason) {
    std::string t = withMocap("axes = \"x-up\"\n");
    expectRejected(t, "axes =", "mocap.axes", "must be one of \"z-up\", \"y-up\" (got \"x-up\")");
    t = withMocap("marker_offset = [0.0, 0.0, 0.1]\n");
    expectRejected(t, "[mocap]", "mocap.axes", "missing required key");
    t = withMocap("axes = \"y-up\"\nmarker_offset = [0.0, 0.1]\n");
    expectRejected(t, "marker_offset", "mocap.marker_offset", "expected an array of 3 numbers");
    t = withMocap("axes = \"y-up\"\nmarker_offset = [0.0, 6.0, 0.0]\n");
    expectRejected(t, "marker_offset", "mocap.marker_offset[1]", "must be in [-5, 5] (got 6)");
    t = withMocap("axes = \"y-up\"\nyaw_offset = 3.5\n");
    expectRejected(t, "yaw_offset", "mocap.yaw_offset", "(got 3.5)");
    t = withMocap("axes = \"y-up\"\nyaw_offset = nan\n");
    expectRejected(t, "yaw_offset", "mocap.yaw_offset", "must be finite");
    t = withMocap("axes = \"y-up\"\nyaw_ofset = 0.1\n");
    expectRejected(t, "yaw_ofset", "mocap.yaw_ofset", "unknown key");
    t = withMocap("axes = 1\n");
    expectRejected(t, "axes =", "mocap.axes", "expected a string");
}

TEST_GROUP(MocapMapping){};

TEST(MocapMapping, IdentityPassesThePoseThrough) {
    const MocapConfig identity;
    RigidBodyPose raw;
    raw.position = control::Vec3(1.0, -2.0, 0.5);
    raw.orientation = about(control::Vec3::UnitZ(), 0.7);
    const TeamPose p = mapRigidBody(identity, raw);
    DOUBLES_EQUAL(1.0, p.position.x(), kTight);
    DOUBLES_EQUAL(-2.0, p.position.y(), kTight);
    DOUBLES_EQUAL(0.5, p.position.z(), kTight);
    DOUBLES_EQUAL(0.7, p.yaw, kTight);
}

TEST(MocapMapping, YUpPositionAndYaw) {
    MocapConfig c;
    c.axes = MocapAxes::kYUp;
    RigidBodyPose raw;
    // Stream (X, Y up, Z) = (1, 2, 3): world (X, -Z, Y) = (1, -3, 2), 2 m up.
    raw.position = control::Vec3(1.0, 2.0, 3.0);
    // Turned 0.4 rad about the stream's up axis Y: q = (cos 0.2, 0, sin 0.2, 0)
    // becomes 0.4 rad about the world's z, i.e. yaw 0.4.
    raw.orientation = Eigen::Quaterniond(std::cos(0.2), 0.0, std::sin(0.2), 0.0);
    const TeamPose p = mapRigidBody(c, raw);
    DOUBLES_EQUAL(1.0, p.position.x(), kTight);
    DOUBLES_EQUAL(-3.0, p.position.y(), kTight);
    DOUBLES_EQUAL(2.0, p.position.z(), kTight);
    DOUBLES_EQUAL(0.4, p.yaw, kTight);
}

TEST(MocapMapping, YUpRotationAboutTheStreamZIsAboutTheWorldMinusY) {
    MocapConfig c;
    c.axes = MocapAxes::kYUp;
    RigidBodyPose raw;
    // 0.3 rad about stream Z = world -y: a pitch of -0.3 rad, no yaw. Checked
    // through the marker offset: a point 1 m along the body x ends at
    // (cos 0.3, 0, sin 0.3) (Ry(-0.3) e_x).
    raw.orientation = about(control::Vec3::UnitZ(), 0.3);
    c.marker_offset = control::Vec3(1.0, 0.0, 0.0);
    const TeamPose p = mapRigidBody(c, raw);
    DOUBLES_EQUAL(std::cos(0.3), p.position.x(), kTight);
    DOUBLES_EQUAL(0.0, p.position.y(), kTight);
    DOUBLES_EQUAL(std::sin(0.3), p.position.z(), kTight);
    DOUBLES_EQUAL(0.0, p.yaw, kTight);
}

TEST(MocapMapping, MarkerOffsetTurnsWithTheBody) {
    MocapConfig c;
    c.marker_offset = control::Vec3(0.1, 0.0, -0.05);  // C is 10 cm ahead, 5 cm below
    RigidBodyPose raw;
    raw.position = control::Vec3(2.0, 1.0, 1.0);
    raw.orientation = about(control::Vec3::UnitZ(), M_PI_2);  // body x = world y
    const TeamPose p = mapRigidBody(c, raw);
    DOUBLES_EQUAL(2.0, p.position.x(), kTight);
    DOUBLES_EQUAL(1.1, p.position.y(), kTight);
    DOUBLES_EQUAL(0.95, p.position.z(), kTight);
    DOUBLES_EQUAL(M_PI_2, p.yaw, kTight);
}

TEST(MocapMapping, YawOffsetTurnsTheSystemFrameAndWraps) {
    MocapConfig c;
    c.yaw_offset = 0.5;
    c.marker_offset = control::Vec3(1.0, 0.0, 0.0);  // along the system's x
    RigidBodyPose raw;
    raw.orientation = about(control::Vec3::UnitZ(), 3.0);
    const TeamPose p = mapRigidBody(c, raw);
    // Yaw 3.0 + 0.5 = 3.5 rad, i.e. 3.5 - 2 pi in (-pi, pi].
    DOUBLES_EQUAL(3.5 - 2 * M_PI, p.yaw, kTight);
    DOUBLES_EQUAL(std::cos(3.5), p.position.x(), kTight);
    DOUBLES_EQUAL(std::sin(3.5), p.position.y(), kTight);
}

TEST(MocapMapping, UnnormalisedQuaternionIsNormalised) {
    MocapConfig c;
    RigidBodyPose raw;
    raw.orientation = Eigen::Quaterniond(2.0 * std::cos(0.1), 0.0, 0.0, 2.0 * std::sin(0.1));
    DOUBLES_EQUAL(0.2, mapRigidBody(c, raw).yaw, kTight);
}
