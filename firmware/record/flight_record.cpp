#include "firmware/record/flight_record.hpp"

#include <string>

#include "base/time.hpp"
#include "firmware/reference_wire.hpp"

namespace rigidlift::firmware {
namespace {

void vec(CsvWriter& log, const control::Vec3& v) noexcept {
    for (int k = 0; k < 3; ++k) log.number(v(k));
}

}  // namespace

FlightRecord leaderFlightRecord(const LeaderCore& leader, const BoardConfig& config,
                                hal::Nanoseconds now, hal::Nanoseconds boot) noexcept {
    const LeaderStatus& s = leader.status();
    FlightRecord r;
    r.clock = now;
    r.t = hal::toSeconds(now - boot);
    r.position = s.position;
    r.velocity = s.velocity;
    r.attitude = control::rollPitchYawFromRotation(s.rotation);
    const link::GroundToLeader& g = leader.groundData();
    r.ref_position = fromWire(g.ref_position);
    r.ref_yaw = g.ref_yaw;
    r.force = s.force;
    r.mode = s.mode;
    r.vehicle_count = config.vehicle_count;
    for (int i = 0; i < config.vehicle_count; ++i) r.u[i] = s.u.segment<4>(4 * i);
    if (motorsEnabled(s.mode)) r.u[config.leader_index] = leader.ownMixer().achieved;
    r.saturated[config.leader_index] = s.own_saturated;
    for (int k = 0; k < leader.followerCount(); ++k) {
        const FollowerLink& f = leader.follower(k);
        r.saturated[f.team_index] = f.heard && f.health.mixer_saturated;
    }
    r.est_attitude = r.attitude;
    r.failures = s.failures;
    r.disturbance = leader.positionLoop().disturbance_estimate;
    r.integral = leader.positionLoop().integral_term;
    r.attitude_disturbance = leader.attitudeLoop().disturbance_estimate;
    r.gyro_bias = leader.estimate().gyro_bias;
    r.lane = static_cast<int>(s.lane);
    r.tilt_trim = leader.tiltTrim();
    return r;
}

std::vector<std::string> flightLogColumns(const BoardConfig& config, bool timing_columns) {
    std::vector<std::string> columns;
    for (const char* c : {"t", "x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw", "xd", "yd",
                          "zd", "yawd", "fdx", "fdy", "fdz", "mode"}) {
        columns.emplace_back(c);
    }
    for (int i = 0; i < config.vehicle_count; ++i) {
        const std::string k = std::to_string(config.vehicles[i].id);
        for (const char* c : {"f_", "tx_", "ty_", "tz_", "sat_"}) columns.push_back(c + k);
    }
    for (const char* c :
         {"est_roll", "est_pitch", "est_yaw", "failures", "q3x", "q3y", "q3z", "ix", "iy", "iz",
          "d2x", "d2y", "d2z", "biasx", "biasy", "biasz", "lane", "trimx", "trimy"}) {
        columns.emplace_back(c);
    }
    if (timing_columns) {
        for (const char* c : {"clock_ns", "lateness_max_us", "deadline_misses", "tick_max_us"})
            columns.emplace_back(c);
    }
    return columns;
}

void writeFlightHeader(CsvWriter& log, const BoardConfig& config, bool timing_columns) {
    for (const std::string& c : flightLogColumns(config, timing_columns)) log.text(c.c_str());
    log.endRow();
}

void writeFlightRow(CsvWriter& log, const FlightRecord& r, bool timing_columns) noexcept {
    log.number(r.t);
    vec(log, r.position);
    vec(log, r.velocity);
    vec(log, r.attitude);
    vec(log, r.ref_position);
    log.number(r.ref_yaw);
    vec(log, r.force);
    log.text(modeName(r.mode));
    for (int i = 0; i < r.vehicle_count; ++i) {
        for (int k = 0; k < 4; ++k) log.number(r.u[i](k));
        log.integer(r.saturated[i] ? 1 : 0);
    }
    vec(log, r.est_attitude);
    log.integer(r.failures);
    // Controller internals: the ESO's disturbance estimate q3 (eq. 9), the
    // integral term of eq. 13, the attitude observer's d2-hat (eq. 16) and
    // the estimator's gyro bias.
    vec(log, r.disturbance);
    vec(log, r.integral);
    vec(log, r.attitude_disturbance);
    vec(log, r.gyro_bias);
    log.integer(r.lane);
    // The tilt trim about R_d's x and y (docs/robustness.md cause 7).
    log.number(r.tilt_trim.x());
    log.number(r.tilt_trim.y());
    if (timing_columns) {
        log.integer(r.clock);
        log.number(base::toMicroseconds(r.lateness_max));
        log.integer(static_cast<long long>(r.deadline_misses));
        log.number(base::toMicroseconds(r.tick_max));
    }
    log.endRow();
}

AttitudeRecord leaderAttitudeRecord(const LeaderCore& leader, hal::Nanoseconds now,
                                    hal::Nanoseconds boot) noexcept {
    const LeaderStatus& s = leader.status();
    const control::AttitudeLoopOutput& a = leader.attitudeLoop();
    AttitudeRecord r;
    r.clock = now;
    r.t = hal::toSeconds(now - boot);
    r.mode = s.mode;
    r.attitude = control::rollPitchYawFromRotation(s.rotation);
    // What the loop tracks (eq. 15's R_d with the tilt trim), so that theta
    // is the angle between these and the attitude.
    r.desired = control::rollPitchYawFromRotation(leader.trackedAttitude());
    r.angular_velocity = leader.estimate().angular_velocity;
    r.rate_error = a.rate_error;
    r.torque = s.wrench.tail<3>();
    r.disturbance = a.disturbance_estimate;
    r.error_angle = a.attitude_error_angle;
    r.saturated = s.any_saturated;
    r.lane = static_cast<int>(s.lane);
    return r;
}

void writeAttitudeHeader(CsvWriter& log) {
    for (const char* c :
         {"t",     "clock_ns", "mode", "roll", "pitch", "yaw",   "roll_d", "pitch_d",
          "yaw_d", "wx",       "wy",   "wz",   "ewx",   "ewy",   "ewz",    "tx",
          "ty",    "tz",       "d2x",  "d2y",  "d2z",   "theta", "sat",    "lane"}) {
        log.text(c);
    }
    log.endRow();
}

void writeAttitudeRow(CsvWriter& log, const AttitudeRecord& r) noexcept {
    log.number(r.t);
    log.integer(r.clock);
    log.text(modeName(r.mode));
    vec(log, r.attitude);
    vec(log, r.desired);
    vec(log, r.angular_velocity);
    vec(log, r.rate_error);
    vec(log, r.torque);
    vec(log, r.disturbance);
    log.number(r.error_angle);
    log.integer(r.saturated ? 1 : 0);
    log.integer(r.lane);
    log.endRow();
}

FollowerRecord followerRecord(const FollowerCore& follower, hal::Nanoseconds now,
                              hal::Nanoseconds boot) noexcept {
    const FollowerStatus& s = follower.status();
    FollowerRecord r;
    r.clock = now;
    r.t = base::toSeconds(now - boot);
    r.state = s.state;
    r.u = s.u;
    r.saturated = s.saturated;
    r.imu_healthy = s.imu_healthy;
    r.command_age = s.command_age;
    return r;
}

void writeFollowerHeader(CsvWriter& log) {
    for (const char* c : {"t", "clock_ns", "state", "f", "tx", "ty", "tz", "sat", "imu_ok",
                          "command_age_ms", "lateness_max_us"})
        log.text(c);
    log.endRow();
}

void writeFollowerRow(CsvWriter& log, const FollowerRecord& r) noexcept {
    log.number(r.t);
    log.integer(r.clock);
    log.text(followerStateName(r.state));
    for (int k = 0; k < 4; ++k) log.number(r.u(k));
    log.integer(r.saturated ? 1 : 0);
    log.integer(r.imu_healthy ? 1 : 0);
    log.number(r.command_age < 0 ? -1.0 : base::toMilliseconds(r.command_age));
    log.number(base::toMicroseconds(r.lateness_max));
    log.endRow();
}

}  // namespace rigidlift::firmware
