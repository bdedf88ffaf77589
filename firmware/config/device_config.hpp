// The board's devices (the team file's [imu] and [esc] tables): which device
// files the drivers open, how the chips are set up, how the ESCs are wired.
// One table each for the whole team: every vehicle is the same airframe with
// the same wiring. Loaded and checked here; drivers/ gets plain structs
// (firmware/config/role_params.hpp builds them).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "control/math.hpp"
#include "drivers/bmi160.hpp"
#include "drivers/dronecan_escs.hpp"
#include "firmware/config/toml_fields.hpp"

namespace rigidlift::firmware {

struct BoardConfig;

struct ImuDeviceConfig {
    std::string device = "/dev/spidev3.0";  // spidev node of the BMI160
    int spi_speed = 10'000'000;             // Hz, the BMI160's maximum SPI clock
    int accel_range = 16;                   // g: 2, 4, 8 or 16
    int gyro_range = 2000;                  // deg/s: 125, 250, 500, 1000 or 2000
    int rate = 1600;                        // Hz, output data rate of both sensors: 800 or 1600
    // Body axis k is axes_sign[k] times sensor axis axes_index[k]; the loader
    // checks that this is a proper rotation (det +1).
    std::array<std::string, 3> axes{"x", "y", "z"};
    control::Mat3 sensor_to_body = control::Mat3::Identity();  // from `axes`
};

struct EscDeviceConfig {
    std::string interface = "can0";        // SocketCAN interface of the ESC bus
    int bitrate = 1'000'000;               // bit/s: 125000, 250000, 500000 or 1000000
    int restart_ms = 100;                  // bus-off automatic restart, ms (0: manual)
    int node_id = 100;                     // the firmware's own DroneCAN node id, 1..127
    std::array<int, 4> index{0, 1, 2, 3};  // rotor k of the mixer is ESC index index[k]
    double status_rate = 50.0;             // Hz, each ESC's esc.Status rate (set on the ESCs)
    double status_timeout = 0.1;           // s, an ESC without a Status for this long is missing
    double command_timeout = 0.2;          // s, the ESCs' own RawCommand timeout (AP_Periph, Sapog)
    // The rpm check: an ESC running at command c should report about
    // full_rpm * c; off by more than rpm_tolerance of that for longer than the
    // driver's grace time is an ESC fault. full_rpm = 0 turns the check off.
    double full_rpm = 20000.0;   // rpm at command 1 (a 5-inch propeller on 4S, loaded)
    double rpm_tolerance = 0.3;  // fraction of full_rpm * c (battery sag on 4S: 17 %)
};

struct DeviceConfig {
    ImuDeviceConfig imu;
    EscDeviceConfig esc;
};

// Reads [imu] and [esc] (both optional: absent keys keep the defaults above,
// which the README's board reference lists with their reasons).
void readDevices(TomlFields& root, BoardConfig& config);

// The drivers' own configs (drivers/ sees no team file).
drivers::Bmi160Config bmi160Config(const ImuDeviceConfig& imu);
drivers::DroneCanEscConfig droneCanEscConfig(const EscDeviceConfig& esc);

// Body axis k = sign * sensor axis: "x", "-y", ...; false when a name is not
// one of x, y, z with an optional sign, an axis repeats, or the result is a
// reflection (det -1). `why` says which.
bool axisMapping(const std::array<std::string, 3>& axes, control::Mat3& sensor_to_body,
                 std::string& why);

}  // namespace rigidlift::firmware
