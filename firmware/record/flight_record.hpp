// One row of the flight log, the same columns on the board and in the
// simulators: the board's flight.csv (the leader's estimates, plus timing),
// the lockstep simulator's log.csv (the world's truth in the state columns)
// and the live SIL's log.csv (flight.csv joined with the world's truth).
// Built on the real-time thread by copying (no allocation), written as CSV
// by whoever owns the file.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "control/math.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/follower.hpp"
#include "firmware/leader.hpp"
#include "firmware/modes.hpp"
#include "firmware/record/csv_writer.hpp"
#include "hal/clock.hpp"

namespace rigidlift::firmware {

struct FlightRecord {
    hal::Nanoseconds clock = 0;  // the recording board's clock
    double t = 0.0;              // s, since the firmware (or the simulation) started
    control::Vec3 position = control::Vec3::Zero();  // x y z of C
    control::Vec3 velocity = control::Vec3::Zero();
    control::Vec3 attitude = control::Vec3::Zero();  // roll pitch yaw of R (eq. 21)
    control::Vec3 ref_position = control::Vec3::Zero();
    double ref_yaw = 0.0;
    control::Vec3 force = control::Vec3::Zero();  // f_d
    Mode mode = Mode::kDisarmed;
    int vehicle_count = 0;
    std::array<control::Vec4, control::kMaxVehicles> u{};  // file order
    std::array<bool, control::kMaxVehicles> saturated{};
    control::Vec3 est_attitude = control::Vec3::Zero();
    std::uint8_t failures = 0;
    control::Vec3 disturbance = control::Vec3::Zero();           // q3-hat (eq. 9)
    control::Vec3 integral = control::Vec3::Zero();              // K_i int(e) (eq. 13)
    control::Vec3 attitude_disturbance = control::Vec3::Zero();  // d2-hat (eq. 16)
    control::Vec3 gyro_bias = control::Vec3::Zero();             // of the lane in use
    int lane = 0;  // the attitude lane in use: 0 the leader's IMU, 1 the standby (follower's)
    control::Vec3 tilt_trim = control::Vec3::Zero();  // TeamController::tiltTrim(), rad
    // The board runtime's timing since the previous row.
    hal::Nanoseconds lateness_max = 0;  // worst wake-up lateness
    std::uint64_t deadline_misses = 0;  // since boot
    hal::Nanoseconds tick_max = 0;      // longest tick (wall time)
};

// What the leader knows: its estimates in the state columns, the ground
// station's reference, the allocated u of every vehicle (its own as its mixer
// achieved it) and each vehicle's saturation as reported.
FlightRecord leaderFlightRecord(const LeaderCore& leader, const BoardConfig& config,
                                hal::Nanoseconds now, hal::Nanoseconds boot) noexcept;

// The column names, in order (the simulator's log.csv: timing_columns false).
std::vector<std::string> flightLogColumns(const BoardConfig& config, bool timing_columns);
void writeFlightHeader(CsvWriter& log, const BoardConfig& config, bool timing_columns);
void writeFlightRow(CsvWriter& log, const FlightRecord& r, bool timing_columns) noexcept;

// The leader's 1 kHz attitude log (attitude.csv).
struct AttitudeRecord {
    hal::Nanoseconds clock = 0;
    double t = 0.0;
    Mode mode = Mode::kDisarmed;
    control::Vec3 attitude = control::Vec3::Zero();  // estimated roll pitch yaw
    control::Vec3 desired = control::Vec3::Zero();   // tracked R_d (eq. 15 with the tilt trim)
    control::Vec3 angular_velocity = control::Vec3::Zero();  // Omega
    control::Vec3 rate_error = control::Vec3::Zero();        // E_Omega
    control::Vec3 torque = control::Vec3::Zero();            // tau (eq. 19)
    control::Vec3 disturbance = control::Vec3::Zero();       // d2-hat (eq. 16)
    double error_angle = 0.0;                                // Theta
    bool saturated = false;                                  // any mixer
    int lane = 0;                                            // as FlightRecord::lane
};

AttitudeRecord leaderAttitudeRecord(const LeaderCore& leader, hal::Nanoseconds now,
                                    hal::Nanoseconds boot) noexcept;
void writeAttitudeHeader(CsvWriter& log);
void writeAttitudeRow(CsvWriter& log, const AttitudeRecord& r) noexcept;

// A follower's 100 Hz row (follower.csv).
struct FollowerRecord {
    hal::Nanoseconds clock = 0;
    double t = 0.0;
    FollowerState state = FollowerState::kIdle;
    control::Vec4 u = control::Vec4::Zero();
    bool saturated = false;
    bool imu_healthy = false;
    hal::Nanoseconds command_age = 0;
    hal::Nanoseconds lateness_max = 0;  // the board runtime's, since the previous row
};

FollowerRecord followerRecord(const FollowerCore& follower, hal::Nanoseconds now,
                              hal::Nanoseconds boot) noexcept;
void writeFollowerHeader(CsvWriter& log);
void writeFollowerRow(CsvWriter& log, const FollowerRecord& r) noexcept;

}  // namespace rigidlift::firmware
