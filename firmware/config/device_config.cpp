#include "firmware/config/device_config.hpp"

#include <algorithm>

#include "base/time.hpp"

#include "firmware/config/board_config.hpp"

namespace rigidlift::firmware {

namespace {

int oneOf(TomlFields& t, const std::string& key, int fallback, std::initializer_list<int> allowed,
          const char* unit) {
    if (!t.has(key)) return fallback;
    const std::int64_t v = t.integer(key, 0, 1'000'000'000);
    if (std::find(allowed.begin(), allowed.end(), v) != allowed.end()) return static_cast<int>(v);
    std::string list;
    for (int a : allowed) list += (list.empty() ? "" : ", ") + std::to_string(a);
    t.fail(key, "must be one of " + list + " " + unit + " (got " + std::to_string(v) + ")");
}

void readImu(TomlFields& t, ImuDeviceConfig& imu) {
    if (t.has("device")) imu.device = t.string("device");
    if (imu.device.empty() || imu.device[0] != '/')
        t.fail("device", "must be an absolute device path such as /dev/spidev3.0");
    if (t.has("spi_speed"))
        imu.spi_speed = static_cast<int>(t.integer("spi_speed", 100'000, 10'000'000));
    imu.accel_range = oneOf(t, "accel_range", imu.accel_range, {2, 4, 8, 16}, "g");
    imu.gyro_range = oneOf(t, "gyro_range", imu.gyro_range, {125, 250, 500, 1000, 2000}, "deg/s");
    // The accelerometer's fastest rate is 1600 Hz; the gyro's 3200 Hz would
    // only fill the FIFO with frames the 1 kHz loop averages away.
    imu.rate = oneOf(t, "rate", imu.rate, {800, 1600}, "Hz");
    if (t.has("axes")) {
        const std::vector<std::string> axes = t.strings("axes", 3);
        std::copy(axes.begin(), axes.end(), imu.axes.begin());
    }
    std::string why;
    if (!axisMapping(imu.axes, imu.sensor_to_body, why)) t.fail("axes", why);
}

void readEsc(TomlFields& t, EscDeviceConfig& esc) {
    if (t.has("interface")) esc.interface = t.string("interface");
    // IFNAMSIZ is 16 with the terminating zero.
    if (esc.interface.empty() || esc.interface.size() > 15)
        t.fail("interface", "must be a network interface name of 1 to 15 characters");
    esc.bitrate = oneOf(t, "bitrate", esc.bitrate, {125000, 250000, 500000, 1000000}, "bit/s");
    if (t.has("restart_ms")) esc.restart_ms = static_cast<int>(t.integer("restart_ms", 0, 60'000));
    if (t.has("node_id")) esc.node_id = static_cast<int>(t.integer("node_id", 1, 127));
    if (t.has("index")) {
        const control::Vec4 v = t.vector<4>("index", Range::closed(0, 3));
        for (int k = 0; k < 4; ++k) {
            if (v(k) != static_cast<int>(v(k))) t.fail("index", "must hold integers");
            esc.index[k] = static_cast<int>(v(k));
        }
    }
    // Rotor k of the mixer (its azimuth and spin in [airframe]) drives the ESC
    // with index index[k]: each ESC must get exactly one rotor, or a rotor's
    // thrust would go to two motors and another motor would get none.
    for (int a = 0; a < 4; ++a) {
        for (int b = a + 1; b < 4; ++b) {
            if (esc.index[a] == esc.index[b]) {
                t.fail("index", "rotors " + std::to_string(a) + " and " + std::to_string(b) +
                                    " both drive ESC index " + std::to_string(esc.index[a]) +
                                    ": must be a permutation of 0, 1, 2, 3");
            }
        }
    }
    esc.status_rate = t.number("status_rate", esc.status_rate, Range::closed(1.0, 1000.0));
    esc.status_timeout = t.number("status_timeout", esc.status_timeout, Range::closed(0.002, 3.0));
    if (esc.status_timeout * esc.status_rate < 2.0) {
        t.fail("status_timeout",
               "must cover at least two Status periods (1 / status_rate): a "
               "single late frame would call an ESC missing");
    }
    esc.command_timeout =
        t.number("command_timeout", esc.command_timeout, Range::closed(0.002, 5.0));
    esc.full_rpm = t.number("full_rpm", esc.full_rpm, Range::closed(0.0, 200000.0));
    esc.rpm_tolerance = t.number("rpm_tolerance", esc.rpm_tolerance, Range::closed(0.05, 1.0));
    // The bus must carry what the driver and the ESCs send: RawCommand every
    // 1 kHz tick (8 data bytes) and each ESC's esc.Status (3 frames: 8, 8, 3
    // bytes). An extended frame of n bytes is 67 + 8 n bits, 20 % more with
    // bit stuffing at worst. Above 70 % load a low-priority Status waits
    // behind RawCommand and the ESCs look missing.
    const auto bits = [](int bytes) { return 1.2 * (67.0 + 8.0 * bytes); };
    const double load =
        (1000.0 * bits(8) + 4.0 * esc.status_rate * (2.0 * bits(8) + bits(3))) / esc.bitrate;
    if (load > 0.7) {
        t.fail(t.has("bitrate") ? "bitrate" : "status_rate",
               "the ESC traffic (1 kHz RawCommand, four ESCs' Status at " +
                   std::to_string(static_cast<int>(esc.status_rate)) + " Hz) would load a " +
                   std::to_string(esc.bitrate) + " bit/s bus to " +
                   std::to_string(static_cast<int>(load * 100.0 + 0.5)) + " %; keep it under 70 %");
    }
}

}  // namespace

bool axisMapping(const std::array<std::string, 3>& axes, control::Mat3& sensor_to_body,
                 std::string& why) {
    control::Mat3 m = control::Mat3::Zero();
    std::array<bool, 3> used{};
    for (int k = 0; k < 3; ++k) {
        std::string a = axes[k];
        double sign = 1.0;
        if (!a.empty() && (a[0] == '-' || a[0] == '+')) {
            sign = a[0] == '-' ? -1.0 : 1.0;
            a = a.substr(1);
        }
        if (a.size() != 1 || a[0] < 'x' || a[0] > 'z') {
            why = "axes[" + std::to_string(k) + "] = \"" + axes[k] +
                  "\" is not a sensor axis (x, y or z with an optional sign)";
            return false;
        }
        const int s = a[0] - 'x';
        if (used[s]) {
            why = "sensor axis " + a + " is used twice";
            return false;
        }
        used[s] = true;
        m(k, s) = sign;  // body_k = sign * sensor_s
    }
    if (m.determinant() < 0.0) {
        why =
            "the mapping is a reflection (determinant -1), not a rotation: flip the sign of "
            "one axis";
        return false;
    }
    sensor_to_body = m;
    return true;
}

drivers::Bmi160Config bmi160Config(const ImuDeviceConfig& imu) {
    drivers::Bmi160Config c;
    c.accel_range_g = imu.accel_range;
    c.gyro_range_dps = imu.gyro_range;
    c.odr_hz = imu.rate;
    c.sensor_to_body = imu.sensor_to_body;
    return c;
}

drivers::DroneCanEscConfig droneCanEscConfig(const EscDeviceConfig& esc) {
    drivers::DroneCanEscConfig c;
    c.node_id = esc.node_id;
    c.esc_index = esc.index;
    c.status_timeout = base::toNanoseconds(esc.status_timeout);
    c.rpm_per_command = esc.full_rpm;
    c.rpm_tolerance = esc.rpm_tolerance;
    return c;
}

void readDevices(TomlFields& root, BoardConfig& config) {
    if (auto imu = root.optionalTable("imu")) {
        readImu(*imu, config.devices.imu);
        imu->finish();
    }
    if (auto esc = root.optionalTable("esc")) {
        readEsc(*esc, config.devices.esc);
        esc->finish();
    }
}

}  // namespace rigidlift::firmware
