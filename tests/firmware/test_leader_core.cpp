// The leader's shell on its own (no world): what comes in on the links
// reaches the parts, what they decide goes out on the links and the motors,
// in the task table's slots, and tunables change only at a tick boundary.
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "firmware/config/board_config.hpp"
#include "firmware/config/role_params.hpp"
#include "firmware/leader.hpp"
#include "role_doubles.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
using rigidlift::test::sendMessage;

namespace {

constexpr hal::Nanoseconds kMs = 1'000'000;

struct LeaderRig {
    BoardConfig board = test::pairBoard();
    LeaderParams params = test::withTestCredentials(makeLeaderParams(board), 0x1EAD0001);
    hal::host::LockstepClock clock{5'000 * kMs};
    test::StillImu imu{clock, params.estimation.mounting};
    test::RecordingMotors motors;
    hal::host::SimLinkPair ground{clock, test::instantLink(), 1};
    hal::host::SimLinkPair follower{clock, test::instantLink(), 2};
    test::DroppingLink ground_end{ground.b()};  // the leader's ends
    test::DroppingLink follower_end{follower.a()};
    test::FakePeer ground_stamp{params.team, link::kGroundStationId, leaderId(), 0x6D0001};
    test::FakePeer follower_stamp{params.team, static_cast<std::uint16_t>(params.team.ids[1]),
                                  leaderId(), 0xF0110001};
    std::unique_ptr<LeaderCore> leader;
    link::FollowerCommand last_command{};
    int commands = 0;
    int telemetry = 0;
    std::uint32_t command_sequence = 100;
    link::Telemetry last_telemetry{};
    hal::EscFault follower_esc = hal::EscFault::kNone;  // what the follower reports
    std::uint8_t follower_esc_rotor = 0;                // ... and its esc_rotor (1..4, 0 none)
    // The follower's IMU stream (FollowerInertial, every tick while set): a
    // follower at rest on a team whose attitude is `follower_sees`, through
    // its own mounting R_2. Distinct from the leader's level StillImu, so
    // which lane the loop flies on shows in the estimate.
    bool stream_inertial = false;
    bool follower_imu_healthy = true;
    control::Mat3 follower_sees = control::rotationFromRollPitchYaw(0.02, 0.0, 0.0);
    std::uint32_t inertial_sequence = 0;
    // The follower played here: it reports the revision of the last
    // FollowerParams it received (as a disarmed follower takes it), unless
    // told not to confirm; `reported_revision` overrides both when >= 0.
    bool follower_confirms = true;
    long reported_revision = -1;
    std::uint32_t follower_revision = 0;
    int params_pushes = 0;
    std::vector<std::uint64_t> push_ticks;
    link::FollowerParams last_params{};
    std::vector<link::ParamChanged> param_changes;
    std::vector<std::uint64_t> param_change_ticks;

    std::uint16_t leaderId() const {
        return static_cast<std::uint16_t>(params.team.ids[params.team.leader_index]);
    }
    LeaderRig() { build(); }
    // The leader (again) on `params` as they are now.
    void build() {
        VehicleIo io;
        io.clock = &clock;
        io.imu = &imu;
        io.motors = &motors;
        io.ground = &ground_end;
        io.peers[0] = &follower_end;
        leader = std::make_unique<LeaderCore>(params, io);
    }
    // One 1 kHz tick with the ground station and the follower played here.
    void tick(bool mocap = true) {
        if (leader->status().ticks % 10 == 9) {
            link::GroundToLeader g;
            g.mocap_valid = mocap;
            g.mocap_position = {0.0, 0.0, 0.05};
            g.ref_position = {0.0, 0.0, 0.05};
            sendMessage(ground.a(), ground_stamp, link::MessageType::kGroundToLeader, g,
                        clock.now());
            link::FollowerHealth h;
            h.imu_healthy = true;
            h.esc_fault = follower_esc;
            h.esc_rotor = follower_esc_rotor;
            h.params_revision = reported_revision >= 0
                                    ? static_cast<std::uint32_t>(reported_revision)
                                    : (follower_confirms ? follower_revision : 0u);
            sendMessage(follower.b(), follower_stamp, link::MessageType::kFollowerHealth, h,
                        clock.now());
        }
        if (stream_inertial) {
            const control::Mat3& r2 = params.control.model.rotations[1];
            const control::Vec3 accel = r2.transpose() * (follower_sees.transpose() *
                                                          control::Vec3(0, 0, board.team.gravity));
            link::FollowerInertial m;
            for (int k = 0; k < 3; ++k) m.accel[k] = accel(k);
            m.sample_sequence = ++inertial_sequence;
            m.imu_healthy = follower_imu_healthy;
            sendMessage(follower.b(), follower_stamp, link::MessageType::kFollowerInertial, m,
                        clock.now());
        }
        const std::uint64_t this_tick = leader->status().ticks;
        leader->tick();
        test::drainAll(follower.b(), follower_stamp, clock.now(), [&](const link::DecodeResult& d) {
            if (const auto* c = d.get<link::FollowerCommand>()) {
                last_command = *c;
                ++commands;
            } else if (const auto* p = d.get<link::FollowerParams>()) {
                last_params = *p;
                follower_revision = p->revision;
                ++params_pushes;
                push_ticks.push_back(this_tick);
            }
        });
        test::drainAll(ground.a(), ground_stamp, clock.now(), [&](const link::DecodeResult& d) {
            if (const auto* t = d.get<link::Telemetry>()) {
                last_telemetry = *t;
                ++telemetry;
            } else if (const auto* p = d.get<link::ParamChanged>()) {
                param_changes.push_back(*p);
                param_change_ticks.push_back(this_tick);
            }
        });
        clock.advance(kMs);
    }
    void command(link::Command c) {
        link::GroundCommand g;
        g.command_sequence = ++command_sequence;  // each command a new one
        g.command = c;
        sendMessage(ground.a(), ground_stamp, link::MessageType::kGroundCommand, g, clock.now());
    }
};

}  // namespace

// A follower's confirmation reaches the leader within one push period (the
// unconfirmed follower's 10 Hz: 100 ticks, slot 2 of the 100 Hz cycle), one
// health period (100 Hz: 10 ticks) and a tick for the datagram each way.
constexpr int kPushPeriodTicks = 100;
constexpr int kHealthPeriodTicks = 10;
constexpr int kConfirmWithinTicks = kPushPeriodTicks + kHealthPeriodTicks + 2;

ParamChange change(const char* name, int width, std::array<double, 4> before,
                   std::array<double, 4> after) {
    ParamChange c;
    std::strncpy(c.name.data(), name, c.name.size() - 1);
    c.width = width;
    c.old_value = before;
    c.new_value = after;
    return c;
}

TEST_GROUP(LeaderCore){};

TEST(LeaderCore, CommandsEachFollowerEveryTickAndReportsAt100Hz) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick();
    LONGS_EQUAL(1000, r.commands);  // one FollowerCommand a tick
    LONGS_EQUAL(100, r.telemetry);  // slot 5 of every ten
    LONGS_EQUAL(r.params.team.ids[1], r.last_command.target_id);
    CHECK(r.last_command.leader_mode == link::Mode::kDisarmed);
    CHECK_FALSE(r.last_command.motors_enabled);
    CHECK(r.leader->status().estimator_converged);
    CHECK(r.leader->status().followers_ok);
}

TEST(LeaderCore, ArmedOnTheGroundEveryVehicleIdlesAndTheFollowerIsTold) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick();
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kArmed);
    CHECK(r.last_command.leader_mode == link::Mode::kArmed);
    CHECK(r.last_command.motors_enabled);
    // u_i = [4 T(idle), 0, 0, 0] for the follower; the own motors at idle too.
    DOUBLES_EQUAL(r.params.tunables.idle_input(0), r.last_command.u[0], 1e-6);
    DOUBLES_EQUAL(0.0, r.last_command.u[1], 0.0);
    CHECK(r.motors.armed);
    DOUBLES_EQUAL(r.board.rotors.idle_command, r.motors.last[0], 1e-9);
}

TEST(LeaderCore, WithoutMotionCaptureItRefusesToArm) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick(false);
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick(false);
    CHECK(r.leader->status().mode == Mode::kDisarmed);
    CHECK((r.leader->status().failures & kFailMocap) != 0);
}

TEST(LeaderCore, AFollowersEscFaultRefusesArmingAndNamesTheVehicle) {
    LeaderRig r;
    r.follower_esc = hal::EscFault::kMissing;
    for (int k = 0; k < 1000; ++k) r.tick();
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kDisarmed);
    CHECK((r.leader->status().failures & kFailEsc) != 0);
    LONGS_EQUAL(r.params.team.ids[1], r.leader->status().esc_fault_vehicle);
    CHECK(r.leader->status().followers_ok);  // alive and healthy otherwise
}

TEST(LeaderCore, AnOwnImuDriverFaultIsAnImuFaultAtOnce) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick();
    CHECK(r.leader->status().imu_healthy);
    r.imu.reported_fault = hal::ImuFault::kStuck;  // samples still come: the driver says no
    r.tick();
    CHECK_FALSE(r.leader->status().imu_healthy);
    CHECK(r.leader->status().imu_fault == hal::ImuFault::kStuck);
}

// Arms and takes off after `settle` ticks on the ground.
void takeOff(LeaderRig& r, int settle = 1000) {
    for (int k = 0; k < settle; ++k) r.tick();
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick();
    r.command(link::Command::kTakeoff);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kFlying);
}

double rollOf(const control::Mat3& r) {
    return control::rollPitchYawFromRotation(r).x();
}

// Level take-off (control.ground_tilt_limit, 0.05 rad on qdrone-pair.toml):
// the leader's IMU sits 10 mrad off its board-file mounting in roll, so on
// level ground the estimate reads a 10 mrad tilt, and the take-off starts the
// ESO with it: |q3-hat| = g tan(0.01) = 0.098 m/s^2 horizontally. With the
// key at 0 (the paper) it starts at 0.
TEST(LeaderCore, TheTakeOffStartsTheEsoAtTheTiltTheGroundEstimateReads) {
    for (double limit : {0.05, 0.0}) {
        LeaderRig r;
        CHECK(r.board.gains.ground_tilt_limit == 0.05);  // the board's
        r.board.gains.ground_tilt_limit = limit;
        r.params = test::withTestCredentials(makeLeaderParams(r.board), 0x1EAD0001);
        r.build();
        r.imu.mount(r.params.estimation.mounting * control::rotationFromRollPitchYaw(0.01, 0, 0));
        takeOff(r);
        const control::Vec3 q3 = r.leader->positionLoop().disturbance_estimate;
        const double expected = limit > 0.0 ? 9.81 * std::tan(0.01) : 0.0;
        // 2 %: the estimator's residual after 1 s on the ground and two ESO
        // steps since the command (their innovation is the mocap noise-free 0).
        DOUBLES_EQUAL(expected, std::hypot(q3.x(), q3.y()), 0.02 * 9.81 * 0.01);
        // The pair's body-lateral channel is body y (bit 1): the roll offset is its.
        const control::Vec3 start = control::groundTiltDisturbance(
            control::levelTakeoffAttitude(r.leader->estimate().rotation, 0b010u), 9.81,
            r.params.control.position.ground_tilt_limit);
        CHECK((q3 - start).norm() < 0.02 * 9.81 * 0.01);
    }
}

TEST(LeaderCore, FliesOnItsOwnImuWhileItIsHealthyWithTheStandbyLaneReady) {
    LeaderRig r;
    r.stream_inertial = true;
    takeOff(r);
    for (int k = 0; k < 500; ++k) r.tick();
    CHECK(r.leader->status().standby_ready);
    CHECK(r.leader->status().lane == AttitudeLane::kOwn);
    // The standby lane sees the follower's roll 0.02 through R_2; the loop
    // flies on the leader's level IMU (StillImu). 2 mrad: the estimators'
    // converged_tilt is 35 mrad, their errors here are round-off.
    DOUBLES_EQUAL(0.02, rollOf(r.leader->standbyLane().estimate().rotation), 2e-3);
    DOUBLES_EQUAL(0.0, rollOf(r.leader->estimate().rotation), 2e-3);
    DOUBLES_EQUAL(0.0, rollOf(r.leader->status().rotation), 2e-3);
    CHECK_FALSE(r.last_telemetry.standby_lane);
    CHECK(r.last_telemetry.standby_ready);
}

TEST(LeaderCore, AnOwnImuFaultInTheAirSwitchesToTheStandbyLaneAndStillFailsSafe) {
    LeaderRig r;
    r.stream_inertial = true;
    takeOff(r);
    r.imu.reported_fault = hal::ImuFault::kStuck;
    r.tick();
    // The same tick: the own IMU is unhealthy, the loop flies on the follower's.
    CHECK_FALSE(r.leader->status().imu_healthy);
    CHECK(r.leader->status().lane == AttitudeLane::kStandby);
    DOUBLES_EQUAL(0.02, rollOf(r.leader->estimate().rotation), 2e-3);
    DOUBLES_EQUAL(0.02, rollOf(r.leader->status().rotation), 2e-3);
    // The IMU fault is a failure bit as before: failsafe at the next slot.
    for (int k = 0; k < 10; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kFailsafe);
    CHECK((r.leader->status().failures & kFailImu) != 0);
    CHECK(r.leader->status().lane == AttitudeLane::kStandby);
    // The ground station is told (Telemetry's lane flags, slot 5 of 10).
    for (int k = 0; k < 10; ++k) r.tick();
    CHECK(r.last_telemetry.standby_lane);
    CHECK(r.last_telemetry.standby_ready);
    // The own IMU back: the lane stays the follower's for the rest of the flight.
    r.imu.reported_fault = hal::ImuFault::kNone;
    for (int k = 0; k < 100; ++k) r.tick();
    CHECK(r.leader->status().lane == AttitudeLane::kStandby);
}

TEST(LeaderCore, TheStandbyLaneIsLeftWhenItsStreamStops) {
    LeaderRig r;
    r.stream_inertial = true;
    takeOff(r);
    r.imu.reported_fault = hal::ImuFault::kStuck;
    r.tick();
    CHECK(r.leader->status().lane == AttitudeLane::kStandby);
    // Both lanes bad: back to the own lane, as without a standby (timeouts.imu
    // of the pair board without a sample, plus the tick that counts past it).
    r.stream_inertial = false;
    const int limit = static_cast<int>(r.params.estimation.imu_tick_limit);
    for (int k = 0; k < limit; ++k) r.tick();
    CHECK(r.leader->status().lane == AttitudeLane::kStandby);
    r.tick();
    CHECK(r.leader->status().lane == AttitudeLane::kOwn);
}

TEST(LeaderCore, NoSwitchWithoutAReadyStandbyLane) {
    {
        LeaderRig r;  // no stream at all
        takeOff(r);
        r.imu.reported_fault = hal::ImuFault::kStuck;
        r.tick();
        CHECK_FALSE(r.leader->status().standby_ready);
        CHECK(r.leader->status().lane == AttitudeLane::kOwn);
    }
    {
        LeaderRig r;  // a stream whose follower calls its own IMU unhealthy
        r.stream_inertial = true;
        r.follower_imu_healthy = false;
        takeOff(r);
        CHECK_FALSE(r.leader->status().standby_ready);
        r.imu.reported_fault = hal::ImuFault::kStuck;
        r.tick();
        CHECK(r.leader->status().lane == AttitudeLane::kOwn);
    }
}

TEST(LeaderCore, OnTheGroundAnOwnImuFaultDoesNotSwitch) {
    LeaderRig r;
    r.stream_inertial = true;
    for (int k = 0; k < 1000; ++k) r.tick();
    CHECK(r.leader->status().standby_ready);
    r.imu.reported_fault = hal::ImuFault::kStuck;
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kDisarmed);
    CHECK(r.leader->status().lane == AttitudeLane::kOwn);
}

TEST(LeaderCore, AnOwnEscFaultInTheAirFailsSafe) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick();
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick();
    r.command(link::Command::kTakeoff);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kFlying);
    r.motors.reported_health = {hal::EscFault::kRpmMismatch, 2};
    for (int k = 0; k < 10; ++k) r.tick();  // one 100 Hz slot
    CHECK(r.leader->status().mode == Mode::kFailsafe);
    CHECK((r.leader->status().failures & kFailEsc) != 0);
    LONGS_EQUAL(r.params.team.ids[0], r.leader->status().esc_fault_vehicle);
}

namespace {

// The rotor thrusts a vehicle's mixer makes of u_i, whose exact inverse it
// uses when within bounds (exact_when_feasible, the bounded allocator's boards).
control::Vec4 rotorThrusts(const LeaderRig& r, const control::Vec4& u) {
    return control::Mixer(r.params.mixer).effectiveness().inverse() * u;
}

}  // namespace

// esc-silent-flight: the follower's ESC of rotor 4 went silent. From the
// report on, the leader allocates around it (control/bounded_allocation.hpp,
// rotors out): the follower is sent a u_2 whose rotor 4 thrust is 0 and the
// other three carry it; latched while in the air, even if the ESC answers
// again, and cleared on disarming.
TEST(LeaderCore, AFollowersSilentRotorIsAllocatedAroundUntilDisarmed) {
    LeaderRig r;
    takeOff(r);
    CHECK(r.leader->status().rotors_out[1] == 0);
    CHECK(rotorThrusts(r, control::Vec4(r.last_command.u.data()))(3) > 0.5);  // hover: ~3 N
    r.follower_esc = hal::EscFault::kMissing;
    r.follower_esc_rotor = 4;
    for (int k = 0; k < 20; ++k) r.tick();  // a health report, then a 100 Hz slot
    CHECK(r.leader->status().mode == Mode::kFailsafe);
    LONGS_EQUAL(1 << 3, r.leader->status().rotors_out[1]);
    LONGS_EQUAL(0, r.leader->status().rotors_out[0]);
    for (int k = 0; k < 10; ++k) r.tick();
    const control::Vec4 t = rotorThrusts(r, control::Vec4(r.last_command.u.data()));
    // u travels as float32 (PROTOCOL.md): 6e-8 relative of ~13 N and ~1 N m
    // through M^-1 is a few 1e-6 N.
    DOUBLES_EQUAL(0.0, t(3), 1e-5);
    for (int k = 0; k < 3; ++k) CHECK(t(k) > 0.0);
    // The ESC answers again: still out for this flight.
    r.follower_esc = hal::EscFault::kNone;
    r.follower_esc_rotor = 0;
    for (int k = 0; k < 20; ++k) r.tick();
    LONGS_EQUAL(1 << 3, r.leader->status().rotors_out[1]);
    r.command(link::Command::kKill);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kDisarmed);
    LONGS_EQUAL(0, r.leader->status().rotors_out[1]);
}

// The leader's own rotor 3 (mixer index 2) not following its command: its
// motor is commanded 0, the others carry the team.
TEST(LeaderCore, AnOwnDeadRotorIsCommandedNothing) {
    LeaderRig r;
    takeOff(r);
    r.motors.reported_health = {hal::EscFault::kRpmMismatch, 2};
    for (int k = 0; k < 20; ++k) r.tick();
    LONGS_EQUAL(1 << 2, r.leader->status().rotors_out[0]);
    DOUBLES_EQUAL(0.0, r.motors.last[2], 1e-9);
    for (int k : {0, 1, 3}) CHECK(r.motors.last[k] > 0.0);
}

// An ESC whose error count rises still turns its rotor; a bus off says
// nothing about one rotor: neither takes a rotor out.
TEST(LeaderCore, ErrorCountsAndBusOffTakeNoRotorOut) {
    LeaderRig r;
    takeOff(r);
    r.follower_esc = hal::EscFault::kErrorCount;
    r.follower_esc_rotor = 2;
    r.motors.reported_health = {hal::EscFault::kBusOff, -1};
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kFailsafe);
    LONGS_EQUAL(0, r.leader->status().rotors_out[0]);
    LONGS_EQUAL(0, r.leader->status().rotors_out[1]);
}

TEST(LeaderCore, KillIsSentToTheFollowersOnceDisarmed) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick();
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick();
    r.command(link::Command::kKill);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kDisarmed);
    CHECK(r.last_command.kill);
    CHECK_FALSE(r.motors.armed);
}

TEST(LeaderCore, TunablesTakeEffectAtTheNextTickBoundary) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick();
    CHECK(r.leader->status().followers_ok);
    LeaderTunables t = r.leader->tunables();
    t.follower_timeout = 0;  // any age is too old
    CHECK(r.leader->proposeTunables(t));
    CHECK(r.leader->tunables().follower_timeout != 0);  // not before the boundary
    r.tick();
    CHECK(r.leader->tunables().follower_timeout == 0);
    for (int k = 0; k < 5; ++k) r.tick();
    CHECK_FALSE(r.leader->status().followers_ok);
}

TEST(LeaderCore, TelemetryCountsTicksAtTheReceiveBoundAndTheKernelsDrops) {
    // PROTOCOL.md, receive loops: at most kMaxDatagramsPerTick datagrams per
    // link per tick; a tick counts once however many of its links hit it.
    LeaderRig r;
    for (int k = 0; k < 100; ++k) r.tick();
    LONGS_EQUAL(0, r.last_telemetry.links.drain_bound_ticks);
    LONGS_EQUAL(0, r.last_telemetry.links.kernel_drops);
    const int bound = hal::kMaxDatagramsPerTick;
    const std::array<std::uint8_t, 3> junk{1, 2, 3};  // malformed: read, counted, dropped
    for (int k = 0; k < 2 * bound + 2; ++k) {
        r.ground.a().send(junk);
        r.follower.b().send(junk);
    }
    r.ground_end.kernel_drops = 5;
    r.follower_end.kernel_drops = 7;
    for (int k = 0; k < 20; ++k) r.tick();  // two ticks at the bound, then the rest
    LONGS_EQUAL(2, r.last_telemetry.links.drain_bound_ticks);
    LONGS_EQUAL(5 + 7, r.last_telemetry.links.kernel_drops);  // summed over the leader's links
    LONGS_EQUAL(2 * bound + 2, r.leader->groundReceiver().counters().malformed);
    LONGS_EQUAL(2, r.leader->groundReceiver().counters().drains_at_bound);
    LONGS_EQUAL(2, r.leader->followerReceiver(0).counters().drains_at_bound);
}

TEST(LeaderCore, AFollowerThatHasNotConfirmedKeepsTheTeamFromArmingAndIsNamed) {
    LeaderRig r;
    r.follower_confirms = false;  // it reports 0: its own boot values
    for (int k = 0; k < 1000; ++k) r.tick();
    CHECK(r.leader->status().followers_ok);  // alive and healthy otherwise
    CHECK_FALSE(r.leader->status().params_confirmed);
    LONGS_EQUAL(r.params.team.ids[1], r.leader->status().unconfirmed_follower);
    CHECK_FALSE(r.last_telemetry.followers[0].params_confirmed);
    CHECK(r.last_telemetry.followers[0].alive);
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kDisarmed);
    CHECK((r.leader->status().failures & kFailParams) != 0);
    CHECK((r.last_telemetry.failures & kFailParams) != 0);
    // It confirms (the revision it was pushed); the team then arms.
    r.follower_confirms = true;
    for (int k = 0; k < kHealthPeriodTicks + 1; ++k) r.tick();
    CHECK(r.leader->status().params_confirmed);
    LONGS_EQUAL(0, r.leader->status().unconfirmed_follower);
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kArmed);
    CHECK(r.last_telemetry.followers[0].params_confirmed);
    LONGS_EQUAL(0, r.leader->status().failures);
}

TEST(LeaderCore, ARevisionOfAnEarlierBootIsNotTakenAsConfirmed) {
    // This boot's session 0xBEEF salts the pushed revision: a follower still
    // reporting revision 1 from an earlier boot of the leader is unconfirmed.
    LeaderRig r;
    r.params.session = 0xBEEF;
    r.build();
    r.reported_revision = 1;
    for (int k = 0; k < 1000; ++k) r.tick();
    CHECK(r.leader->pushedFollowerTunables().revision == ((0xBEEFu << 16) | 1u));
    CHECK(r.last_params.revision == ((0xBEEFu << 16) | 1u));
    CHECK_FALSE(r.leader->status().params_confirmed);
    // Reporting what it was pushed confirms it.
    r.reported_revision = -1;
    for (int k = 0; k < 200; ++k) r.tick();
    CHECK(r.leader->status().params_confirmed);
}

TEST(LeaderCore, PushesAt10HzUntilConfirmedThenAt1Hz) {
    LeaderRig r;
    r.follower_confirms = false;
    for (int k = 0; k < 1000; ++k) r.tick();
    LONGS_EQUAL(10, r.params_pushes);                                                 // 10 Hz
    for (const std::uint64_t t : r.push_ticks) LONGS_EQUAL(2, t % kPushPeriodTicks);  // slot 2
    // What it pushes: the boot set's follower values, revision 1.
    const FollowerTunables& boot = r.params.tunables.followers;
    LONGS_EQUAL(r.params.team.ids[1], r.last_params.target_id);
    LONGS_EQUAL(1, r.last_params.revision);
    LONGS_EQUAL(boot.machine.command_timeout, r.last_params.command_timeout);
    DOUBLES_EQUAL(boot.machine.command_hold, r.last_params.command_hold, 0.0);
    DOUBLES_EQUAL(boot.idle_command, r.last_params.idle_command, 0.0);
    r.follower_confirms = true;
    for (int k = 0; k < 1000; ++k) r.tick();  // confirmed after the first health
    r.params_pushes = 0;
    for (int k = 0; k < 3000; ++k) r.tick();
    LONGS_EQUAL(3, r.params_pushes);  // 1 Hz to a confirmed follower
    // A follower that rebooted reports 0 and is pushed at 10 Hz again.
    r.reported_revision = 0;
    for (int k = 0; k < kHealthPeriodTicks + 1; ++k) r.tick();
    CHECK_FALSE(r.leader->status().params_confirmed);
    r.params_pushes = 0;
    for (int k = 0; k < 1000; ++k) r.tick();
    LONGS_EQUAL(10, r.params_pushes);
}

TEST(LeaderCore, AChangedFollowerValueIsPushedAndConfirmedBeforeTheTeamArms) {
    LeaderRig r;
    // Applied at tick 1010: the next 10 Hz push is at tick 1102, the worst case.
    for (int k = 0; k < 1010; ++k) r.tick();
    CHECK(r.leader->status().params_confirmed);
    LeaderTunables t = r.leader->tunables();
    t.revision = 2;
    t.followers.revision = 2;
    t.followers.machine.command_hold = 3.5;
    t.requires_disarmed = true;
    CHECK(r.leader->proposeTunables(t));
    r.tick();
    LONGS_EQUAL(2, r.leader->pushedFollowerTunables().revision);
    CHECK_FALSE(r.leader->status().params_confirmed);  // the follower still reports 1
    r.command(link::Command::kArm);                    // refused until the follower confirms
    int ticks = 1;
    while (!r.leader->status().params_confirmed && ticks < 10 * kConfirmWithinTicks) {
        CHECK(r.leader->status().mode == Mode::kDisarmed);
        r.tick();
        ++ticks;
    }
    CHECK(ticks <= kConfirmWithinTicks);
    LONGS_EQUAL(2, r.last_params.revision);
    DOUBLES_EQUAL(3.5, r.last_params.command_hold, 0.0);
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kArmed);
}

TEST(LeaderCore, AChangeOfTheLeadersOwnGainsNeedsNoPush) {
    LeaderRig r;
    for (int k = 0; k < 1000; ++k) r.tick();
    r.command(link::Command::kArm);
    for (int k = 0; k < 20; ++k) r.tick();
    CHECK(r.leader->status().mode == Mode::kArmed);
    LeaderTunables t = r.leader->tunables();
    t.revision = 2;
    t.followers.revision = 2;  // as the parameter store numbers it: every change
    // (the gains themselves are the parameter store's business: unchanged here)
    CHECK(r.leader->proposeTunables(t));
    for (int k = 0; k < 200; ++k) r.tick();
    LONGS_EQUAL(2, r.leader->tunables().revision);
    LONGS_EQUAL(1, r.leader->pushedFollowerTunables().revision);  // the values confirmed
    CHECK(r.leader->status().params_confirmed);
    CHECK(r.leader->status().mode == Mode::kArmed);  // never disarmed for it
    LONGS_EQUAL(2, r.last_telemetry.param_revision);
}

TEST(LeaderCore, ParamChangedCarriesTheChangeListWithTheAppliedTick) {
    LeaderRig r;
    for (int k = 0; k < 100; ++k) r.tick();
    CHECK(r.param_changes.empty());  // the boot set changed nothing
    LeaderTunables t = r.leader->tunables();
    t.revision = 2;
    t.followers.revision = 2;
    t.changes.count = 2;
    t.changes.changes[0] = change("control.kp", 3, {6.9, 5.56, 35, 0}, {7, 5.56, 35, 0});
    t.changes.changes[1] = change("control.k_r", 1, {3.9, 0, 0, 0}, {4.2, 0, 0, 0});
    CHECK(r.leader->proposeTunables(t));
    r.tick();
    const std::uint64_t applied = r.leader->tunablesTick();
    LONGS_EQUAL(100, applied);  // the tick whose task table first ran on it
    for (int k = 0; k < 200; ++k) r.tick();
    // Three rounds over the two changes, one per telemetry slot, then nothing.
    LONGS_EQUAL(6, r.param_changes.size());
    for (std::size_t k = 0; k < r.param_changes.size(); ++k) {
        const link::ParamChanged& p = r.param_changes[k];
        LONGS_EQUAL(5, r.param_change_ticks[k] % 10);  // after the telemetry, slot 5
        LONGS_EQUAL(2, p.revision);
        CHECK_EQUAL(applied, p.tick);
        const ParamChange& want = t.changes.changes[k % 2];
        STRCMP_EQUAL(want.name.data(), std::string(p.name.data(), want.name.size()).c_str());
        LONGS_EQUAL(want.width, p.width);
        for (int j = 0; j < 4; ++j) {
            DOUBLES_EQUAL(want.old_value[j], p.old_value[j], 0.0);
            DOUBLES_EQUAL(want.new_value[j], p.new_value[j], 0.0);
        }
    }
    CHECK(r.param_change_ticks[1] - r.param_change_ticks[0] == 10);
}
