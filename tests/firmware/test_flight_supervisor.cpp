// The flight supervisor on its own: command merging, the modes' side effects
// (ground height, descent start, kill latch, take-off), the descent reference
// and landed detection, each against the rule in flight_supervisor.hpp.
#include <cmath>
#include <random>

#include "base/time.hpp"
#include "firmware/climb_rate.hpp"
#include "firmware/flight_supervisor.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
using control::Vec3;

namespace {

constexpr hal::Nanoseconds kSlot = 10'000'000;  // 100 Hz
constexpr hal::Nanoseconds kSecond = 1'000'000'000;
constexpr double kLandSpeed = 0.3;
// The descents accelerate at 0.5 m/s^2 to land_speed (flight_supervisor.cpp):
// 0.6 s and 0.09 m to get up to speed, so the fall after t >= 0.6 s is
// 0.3 t - 0.09 m, and a fall of d takes d / 0.3 + 0.3 s.
constexpr double kDescentAcceleration = 0.5;
constexpr double kRampFall = 0.5 * kLandSpeed * kLandSpeed / kDescentAcceleration;  // 0.09 m
double fallenAfter(double t) {
    return t < kLandSpeed / kDescentAcceleration ? 0.5 * kDescentAcceleration * t * t
                                                 : kLandSpeed * t - kRampFall;
}
double timeToFall(double d) {
    return d / kLandSpeed + 0.5 * kLandSpeed / kDescentAcceleration;
}

ModeConditions healthy() {
    ModeConditions c;
    c.imu_healthy = c.mocap_fresh = c.estimator_converged = c.followers_ok = c.escs_ok = true;
    c.followers_configured = true;
    return c;
}

struct Rig {
    FlightSupervisor sup{SupervisorParams{kLandSpeed}};
    SupervisorInput in;
    Rig() {
        in.health = healthy();
        in.position = Vec3(0.1, -0.2, 0.05);
    }
    // Each slot brings a new motion-capture fix, stamped now.
    void step() {
        in.position_time = in.now;
        sup.step(in);
        in.now += kSlot;
    }
    void command(GroundCommandKind c) {
        sup.request(c);
        step();
    }
    void flyAt(double z) {
        command(GroundCommandKind::kArm);
        command(GroundCommandKind::kTakeoff);
        in.position.z() = z;
        step();
    }
    // A team bouncing on the ground: 0.6 m/s up and down between 1 and 4 cm
    // above a ground at 0.05 m, a triangle wave of period 0.1 s. Low, not
    // slow; and since two periods fill the 0.2 s window, its end points
    // alone read it as still.
    void bounceStep() {
        const double phase = std::fmod(base::toSeconds(in.now), 0.1) / 0.1;
        const double up = phase < 0.5 ? phase : 1.0 - phase;  // 0 .. 0.5
        in.position.z() = 0.06 + 0.06 * up;
        step();
    }
};

}  // namespace

TEST_GROUP(FlightSupervisor){};

TEST(FlightSupervisor, TheMostSafetyRelevantCommandBetweenSlotsWins) {
    Rig r;
    r.sup.request(GroundCommandKind::kArm);
    r.step();
    CHECK(r.sup.mode() == Mode::kArmed);
    // takeoff and disarm in one slot: disarm (3) outranks takeoff (2).
    r.sup.request(GroundCommandKind::kTakeoff);
    r.sup.request(GroundCommandKind::kDisarm);
    r.step();
    CHECK(r.sup.mode() == Mode::kDisarmed);
    // A command is used once: the next slot sees none.
    r.sup.request(GroundCommandKind::kArm);
    r.step();
    r.step();
    CHECK(r.sup.mode() == Mode::kArmed);
}

TEST(FlightSupervisor, ArmingMeasuresTheGroundAndTakeOffIsOneEvent) {
    Rig r;
    r.command(GroundCommandKind::kArm);
    DOUBLES_EQUAL(0.05, r.sup.groundHeight(), 0.0);
    CHECK_FALSE(r.sup.tookOff());
    r.command(GroundCommandKind::kTakeoff);
    CHECK(r.sup.mode() == Mode::kFlying);
    CHECK(r.sup.tookOff());
    r.step();
    CHECK_FALSE(r.sup.tookOff());  // only on the step that entered flying
}

TEST(FlightSupervisor, PreArmFailuresRefuseArmingAndNameTheCause) {
    Rig r;
    r.in.health.estimator_converged = false;
    r.command(GroundCommandKind::kArm);
    CHECK(r.sup.mode() == Mode::kDisarmed);
    LONGS_EQUAL(kFailEstimator, r.sup.failures());
}

// The reference goes on down through the ground at land_speed, its velocity
// never stepped (flight_supervisor.cpp, kLeash): a step from -land_speed to 0
// at touch-down is what made the tuned pair hop.
TEST(FlightSupervisor, DescentReferenceGoesDownAtLandSpeedThroughTheGroundHeight) {
    Rig r;
    r.flyAt(1.0);
    r.in.position = Vec3(0.4, 0.5, 1.0);
    const hal::Nanoseconds start = r.in.now;
    r.command(GroundCommandKind::kLand);
    CHECK(r.sup.mode() == Mode::kLanding);
    const double nan = std::nan("");
    // It starts at rest and accelerates (no velocity step at the start either).
    const control::ReferenceSample at0 = r.sup.descentReference(start, 0.7, 1.0);
    DOUBLES_EQUAL(0.4, at0.position.x(), 0.0);
    DOUBLES_EQUAL(0.5, at0.position.y(), 0.0);
    DOUBLES_EQUAL(1.0, at0.position.z(), 1e-12);
    DOUBLES_EQUAL(0.0, at0.velocity.z(), 0.0);
    DOUBLES_EQUAL(-kDescentAcceleration, at0.acceleration.z(), 0.0);
    DOUBLES_EQUAL(0.7, at0.yaw, 0.0);
    const control::ReferenceSample ramp = r.sup.descentReference(start + kSecond / 5, 0.7, nan);
    DOUBLES_EQUAL(1.0 - 0.5 * kDescentAcceleration * 0.04, ramp.position.z(), 1e-9);
    DOUBLES_EQUAL(-kDescentAcceleration * 0.2, ramp.velocity.z(), 1e-12);
    const control::ReferenceSample at2 = r.sup.descentReference(start + 2 * kSecond, 0.7, nan);
    DOUBLES_EQUAL(1.0 - (2 * kLandSpeed - kRampFall), at2.position.z(), 1e-9);
    DOUBLES_EQUAL(0.0, at2.acceleration.z(), 0.0);
    // It passes the ground height (0.05 m) after 0.95 / 0.3 + 0.3 = 3.47 s
    // and goes on at land_speed (no fix: no leash).
    for (const int seconds : {4, 5, 10}) {
        const control::ReferenceSample at =
            r.sup.descentReference(start + seconds * kSecond, 0.7, nan);
        DOUBLES_EQUAL(1.0 - (seconds * kLandSpeed - kRampFall), at.position.z(), 1e-9);
        DOUBLES_EQUAL(-kLandSpeed, at.velocity.z(), 0.0);
    }
}

// The leash: a team held up (by the ground, or slower than the reference) has
// it at most 0.3 m below its measured height, still at -land_speed; a team
// that keeps up leaves it on the ramp.
TEST(FlightSupervisor, DescentReferenceIsLeashedToTheMeasuredHeight) {
    Rig r;
    r.flyAt(1.0);
    r.in.position = Vec3(0.0, 0.0, 1.0);
    const hal::Nanoseconds start = r.in.now;
    r.command(GroundCommandKind::kLand);
    // On the ground (0.05 m) 5 s in: the ramp is at -0.41 m, the leash holds it at -0.25 m.
    // Held, its velocity is still -land_speed (bringing it to rest there
    // stepped the velocity while the ESO still lagged: flight_supervisor.cpp).
    const control::ReferenceSample held = r.sup.descentReference(start + 5 * kSecond, 0.0, 0.05);
    DOUBLES_EQUAL(0.05 - 0.3, held.position.z(), 1e-12);
    DOUBLES_EQUAL(-kLandSpeed, held.velocity.z(), 0.0);
    // Keeping up, 1 cm behind the ramp at 2 s: the ramp.
    const control::ReferenceSample free =
        r.sup.descentReference(start + 2 * kSecond, 0.0, 1.0 - fallenAfter(2.0) + 0.01);
    DOUBLES_EQUAL(1.0 - fallenAfter(2.0), free.position.z(), 1e-9);
}

// A fall shorter than the ramp's 0.09 m (armed 5 cm up, landing from 8 cm
// above the ground height): the reference is down after sqrt(2 d / a) =
// sqrt(2 x 0.03 / 0.5) = 0.35 s, still accelerating, then the 1 s hold.
TEST(FlightSupervisor, AShortFallIsDownWithinTheRamp) {
    Rig r;
    r.flyAt(0.08);  // ground 0.05: a 0.03 m fall
    r.command(GroundCommandKind::kLand);
    const hal::Nanoseconds start = r.in.now - kSlot;
    r.in.position.z() = 0.06;  // at rest, within 5 cm
    while (r.sup.mode() == Mode::kLanding && r.in.now - start < 10 * kSecond) r.step();
    CHECK(r.sup.mode() == Mode::kDisarmed);
    DOUBLES_EQUAL(std::sqrt(2 * 0.03 / kDescentAcceleration) + 1.0,
                  base::toSeconds(r.in.now - kSlot - start), 0.015);
}

TEST(FlightSupervisor, LandedAfterOneSecondLowAndSlowThenDisarmed) {
    Rig r;
    r.flyAt(1.0);
    r.command(GroundCommandKind::kLand);
    const hal::Nanoseconds start = r.in.now - kSlot;  // the slot that entered landing
    r.in.position.z() = 0.05 + 0.04;                  // within 5 cm, at rest (arrived early)
    while (r.sup.mode() == Mode::kLanding && r.in.now - start < 10 * kSecond) r.step();
    CHECK(r.sup.mode() == Mode::kDisarmed);
    // Low from the reference's arrival, 0.95 m / 0.3 m/s + 0.3 s = 3.47 s,
    // then the 1 s hold; the slot that disarms is at most one slot later.
    DOUBLES_EQUAL(timeToFall(0.95) + 1.0, base::toSeconds(r.in.now - kSlot - start), 0.015);
}

// Landed is judged on measured heights, so the cameras' noise must not reset
// the 1 s hold: 0.5 mm per axis (hal/host/world.hpp) gives a 3.5 mm/s rate
// noise, 1/28 of the threshold. 4x that noise still lands within a slot.
TEST(FlightSupervisor, CameraNoiseAtRestStillLandsOnTime) {
    Rig r;
    r.flyAt(1.0);
    r.command(GroundCommandKind::kLand);
    const hal::Nanoseconds start = r.in.now - kSlot;
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.002);
    while (r.sup.mode() == Mode::kLanding && r.in.now - start < 10 * kSecond) {
        r.in.position.z() = 0.07 + noise(rng);
        r.step();
    }
    CHECK(r.sup.mode() == Mode::kDisarmed);
    DOUBLES_EQUAL(timeToFall(0.95) + 1.0, base::toSeconds(r.in.now - kSlot - start), 0.015);
}

TEST(FlightSupervisor, MovingOrHighIsNotLanded) {
    Rig r;
    r.flyAt(1.0);
    r.command(GroundCommandKind::kLand);
    for (int k = 0; k < 350; ++k) r.step();  // the reference is on the ground (3.47 s)
    r.in.position.z() = 0.05 + 0.06;         // 6 cm above ground: not low
    for (int k = 0; k < 300; ++k) r.step();
    CHECK(r.sup.mode() == Mode::kLanding);
    // Low but bouncing at 0.6 m/s over 3 cm: the window's end points read
    // it as still, its range (3 cm > 0.1 m/s x 0.2 s) does not.
    for (int k = 0; k < 300; ++k) r.bounceStep();
    CHECK(r.sup.mode() == Mode::kLanding);
    // Low and sinking at 0.15 m/s with frames only every 0.1 s: the slot
    // repeats the last fix in between, which must not count as "still".
    r.in.position.z() = 0.099;
    for (int k = 0; k < 30; ++k) {
        if (k % 10 == 0) {
            r.in.position.z() -= 0.015;
            r.in.position_time = r.in.now;
        }
        r.sup.step(r.in);
        r.in.now += kSlot;
        CHECK(r.sup.mode() == Mode::kLanding);
    }
    // Slow: 0.05 m/s down through the band (5 cm over the hold) is landed.
    r.in.position.z() = 0.10;
    int slots = 0;
    while (r.sup.mode() == Mode::kLanding && slots < 300) {
        r.in.position.z() -= 0.05 * 0.01;
        r.step();
        ++slots;
    }
    CHECK(r.sup.mode() == Mode::kDisarmed);
}

TEST(FlightSupervisor, ClimbRateIsTheSlopeOfNewFreshFrames) {
    ClimbRate rate;
    hal::Nanoseconds t = 0;
    const auto height = [](hal::Nanoseconds at) { return 1.0 - 0.3 * base::toSeconds(at); };
    for (int k = 0; k < ClimbRate::kSlots; ++k, t += kSlot) {
        rate.step(t, height(t), true);
        CHECK_FALSE(rate.valid());  // 20 intervals need 21 frames
    }
    rate.step(t, height(t), true);
    CHECK(rate.valid());
    DOUBLES_EQUAL(-0.3, rate.rate(), 1e-9);
    DOUBLES_EQUAL(0.3 * 0.2, rate.range(), 1e-9);
    CHECK_FALSE(rate.slowerThan(0.1));
    rate.step(t, 0.0, true);  // the same frame again (same time): ignored
    DOUBLES_EQUAL(-0.3, rate.rate(), 1e-9);
    rate.step(t + kSlot, 0.0, false);  // a stale slot empties the window
    CHECK_FALSE(rate.valid());
    DOUBLES_EQUAL(0.0, rate.rate(), 0.0);
    CHECK_FALSE(rate.slowerThan(0.1));  // not valid is not slow
    // At rest with 1 mm steps: slow.
    for (int k = 0; k <= ClimbRate::kSlots; ++k)
        rate.step(t += kSlot, 0.05 + 0.001 * (k % 2), true);
    CHECK(rate.slowerThan(0.1));
}

TEST(FlightSupervisor, WithoutMotionCaptureLandedOnceTheFallHadTimePlusThreeSeconds) {
    Rig r;
    r.flyAt(0.65);
    r.in.health.mocap_fresh = false;  // failsafe now
    const hal::Nanoseconds start = r.in.now;
    r.step();
    CHECK(r.sup.mode() == Mode::kFailsafe);
    // fall 0.6 m at 0.3 m/s after the 0.6 s ramp = 2.3 s, plus 3 s, then 1 s
    // "low": 6.3 s from the start.
    while (r.sup.mode() == Mode::kFailsafe && r.in.now - start < 10 * kSecond) r.step();
    CHECK(r.sup.mode() == Mode::kDisarmed);
    const double t = base::toSeconds(r.in.now - start);
    DOUBLES_EQUAL(timeToFall(0.6) + 3.0 + 1.0, t, 0.03);
}

// mocap-loss-3s (issue 15): 3 s without motion capture from the hover; the
// open-loop descent touches down (0.6 m at 0.3 m/s after a 0.6 s ramp: 2.3 s)
// before the frames return. The returning fix must not close the loop on the
// ground (the position loop's state is from before the loss and lifted the
// team 0.35 m in every seed): the descent stays open loop and the landing is
// the timer's, 2.3 s + 3 s + 1 s from the failsafe.
TEST(FlightSupervisor, AFixReturningAfterAnOpenLoopTouchDownDoesNotResumeTheLoop) {
    Rig r;
    r.flyAt(0.65);  // ground 0.05: a 0.6 m fall
    r.in.health.mocap_fresh = false;
    const hal::Nanoseconds start = r.in.now;
    r.step();
    CHECK(r.sup.mode() == Mode::kFailsafe);
    while (r.in.now - start < 29 * kSecond / 10) r.step();
    CHECK(r.sup.openLoopLatched());  // the reference reached the ground at 2.3 s
    r.in.health.mocap_fresh = true;  // back at 2.9 s: on the ground
    r.in.position.z() = 0.05;
    while (r.sup.mode() == Mode::kFailsafe && r.in.now - start < 10 * kSecond) {
        r.step();
        if (r.sup.mode() == Mode::kFailsafe) CHECK(r.sup.openLoopLatched());
    }
    CHECK(r.sup.mode() == Mode::kDisarmed);
    DOUBLES_EQUAL(timeToFall(0.6) + 3.0 + 1.0, base::toSeconds(r.in.now - start), 0.03);
}

// mocap-loss-0.3s: frames back in the air (0.2 s into the descent, still at
// the hover's height): the descent closes the loop again and lands on the
// measured test (reference on the ground at 2.3 s, then 1 s low and slow).
TEST(FlightSupervisor, AFixReturningInTheAirResumesTheClosedLoopDescent) {
    Rig r;
    r.flyAt(0.65);
    r.in.health.mocap_fresh = false;
    const hal::Nanoseconds start = r.in.now;
    r.step();
    while (r.in.now - start < kSecond / 5) r.step();
    r.in.health.mocap_fresh = true;
    r.step();
    CHECK_FALSE(r.sup.openLoopLatched());
    r.in.position.z() = 0.06;  // on the ground, at rest
    while (r.sup.mode() == Mode::kFailsafe && r.in.now - start < 10 * kSecond) {
        r.step();
        CHECK_FALSE(r.sup.openLoopLatched());
    }
    CHECK(r.sup.mode() == Mode::kDisarmed);
    DOUBLES_EQUAL(timeToFall(0.6) + 1.0, base::toSeconds(r.in.now - start), 0.03);
}

// A fix returning early but within 5 cm of the ground (a faster fall than
// planned): on the ground, so open loop to the end as well.
TEST(FlightSupervisor, AFixReturningOnTheGroundBeforeTheFallTimeLatchesOpenLoop) {
    Rig r;
    r.flyAt(0.65);
    r.in.health.mocap_fresh = false;
    const hal::Nanoseconds start = r.in.now;
    r.step();
    while (r.in.now - start < kSecond) r.step();
    CHECK_FALSE(r.sup.openLoopLatched());
    r.in.health.mocap_fresh = true;
    r.in.position.z() = 0.08;  // 3 cm above the ground
    r.step();
    CHECK(r.sup.openLoopLatched());
}

// live-spoof run on a loaded VM: a commanded landing, the reference on the
// ground, the team at 4 cm; the VM stalls 0.1 s and the frames go stale for a
// slot: failsafe. The loop's state is fresh (the team did not descend blind):
// the descent closes the loop again and lands on the measured test, and does
// not sit open loop on the ground on a disturbance estimate taken in contact.
TEST(FlightSupervisor, AGlitchWithTheReferenceOnTheGroundDoesNotLatchOpenLoop) {
    Rig r;
    r.flyAt(0.65);
    r.command(GroundCommandKind::kLand);
    const hal::Nanoseconds start = r.in.now;
    CHECK(r.sup.mode() == Mode::kLanding);
    while (r.in.now - start < 24 * kSecond / 10) r.bounceStep();  // low, not yet at rest
    r.in.health.mocap_fresh = false;
    r.step();
    r.step();
    CHECK(r.sup.mode() == Mode::kFailsafe);
    CHECK_FALSE(r.sup.openLoopLatched());
    r.in.health.mocap_fresh = true;
    r.in.position.z() = 0.07;  // at rest
    const hal::Nanoseconds back = r.in.now;
    while (r.sup.mode() == Mode::kFailsafe && r.in.now - start < 10 * kSecond) {
        r.step();
        CHECK_FALSE(r.sup.openLoopLatched());
    }
    CHECK(r.sup.mode() == Mode::kDisarmed);
    // From the frames' return: 0.2 s of fresh heights for a climb rate, then
    // the 1 s hold.
    DOUBLES_EQUAL(1.2, base::toSeconds(r.in.now - back), 0.03);
}

TEST(FlightSupervisor, OpenLoopDescentAcceleratesUntilLandSpeedThenHolds) {
    Rig r;
    r.flyAt(1.0);
    r.in.health.mocap_fresh = false;
    const hal::Nanoseconds start = r.in.now;
    r.step();
    // 0.5 m/s^2 for land_speed / 0.5 = 0.6 s.
    DOUBLES_EQUAL(0.5, r.sup.openLoopDescentAcceleration(start + kSecond / 2), 0.0);
    DOUBLES_EQUAL(0.0, r.sup.openLoopDescentAcceleration(start + 7 * kSecond / 10), 0.0);
}

TEST(FlightSupervisor, FailsafeIsLatchedUntilTheGround) {
    Rig r;
    r.flyAt(1.0);
    r.in.health.followers_ok = false;
    r.step();
    CHECK(r.sup.mode() == Mode::kFailsafe);
    LONGS_EQUAL(kFailFollowers, r.sup.failures());
    r.in.health.followers_ok = true;  // the fault clears mid-descent
    r.command(GroundCommandKind::kTakeoff);
    CHECK(r.sup.mode() == Mode::kFailsafe);
}

TEST(FlightSupervisor, UnconfirmedFollowerParametersRefuseArmingButNeverFailSafe) {
    Rig r;
    r.in.health.followers_configured = false;
    r.command(GroundCommandKind::kArm);
    CHECK(r.sup.mode() == Mode::kDisarmed);
    LONGS_EQUAL(kFailParams, r.sup.failures());
    r.in.health.followers_configured = true;  // confirmed
    r.command(GroundCommandKind::kArm);
    CHECK(r.sup.mode() == Mode::kArmed);
    r.command(GroundCommandKind::kTakeoff);
    CHECK(r.sup.mode() == Mode::kFlying);
    r.in.health.followers_configured = false;  // e.g. a follower rebooted in the air
    for (int k = 0; k < 10; ++k) r.step();
    CHECK(r.sup.mode() == Mode::kFlying);
    LONGS_EQUAL(0, r.sup.failures());  // in the air only the in-flight checks count
}

TEST(FlightSupervisor, KillLatchesUntilArmedAgain) {
    Rig r;
    r.flyAt(1.0);
    r.command(GroundCommandKind::kKill);
    CHECK(r.sup.mode() == Mode::kDisarmed);
    CHECK(r.sup.killLatched());
    r.step();
    CHECK(r.sup.killLatched());
    r.command(GroundCommandKind::kArm);
    CHECK(r.sup.mode() == Mode::kArmed);
    CHECK_FALSE(r.sup.killLatched());
}

TEST(FlightSupervisor, ALandingThatFailsKeepsItsDescentStart) {
    // landing -> failsafe continues the same descent (no jump in the reference).
    Rig r;
    r.flyAt(1.0);
    r.in.position.z() = 1.0;
    const hal::Nanoseconds start = r.in.now;
    r.command(GroundCommandKind::kLand);
    for (int k = 0; k < 100; ++k) r.step();
    r.in.health.imu_healthy = false;
    r.step();
    CHECK(r.sup.mode() == Mode::kFailsafe);
    const control::ReferenceSample ref =
        r.sup.descentReference(start + 2 * kSecond, 0.0, std::nan(""));
    DOUBLES_EQUAL(1.0 - fallenAfter(2.0), ref.position.z(), 1e-9);
}
