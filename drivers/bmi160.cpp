#include "drivers/bmi160.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace rigidlift::drivers {

namespace bmi160 {

namespace {
constexpr double kStandardGravity = 9.80665;  // m/s^2 per g
constexpr double kPi = 3.14159265358979323846;
}  // namespace

int accelRangeCode(int range_g) noexcept {
    switch (range_g) {
        case 2:
            return 0x03;
        case 4:
            return 0x05;
        case 8:
            return 0x08;
        case 16:
            return 0x0C;
        default:
            return -1;
    }
}

int gyroRangeCode(int range_dps) noexcept {
    switch (range_dps) {
        case 2000:
            return 0;
        case 1000:
            return 1;
        case 500:
            return 2;
        case 250:
            return 3;
        case 125:
            return 4;
        default:
            return -1;
    }
}

int odrCode(int odr_hz) noexcept {
    // 100 * 2^(code - 8): 25 -> 6, 50 -> 7, 100 -> 8, ..., 1600 -> 12. Both
    // sensors have 25..1600 Hz (the gyro stops at 25 below, the accel at 1600 above).
    int code = 6;
    for (int hz = 25; hz <= 1600; hz *= 2, ++code)
        if (hz == odr_hz) return code;
    return -1;
}

double accelScale(int range_g) noexcept {
    return static_cast<double>(range_g) * kStandardGravity / 32768.0;
}

double gyroScale(int range_dps) noexcept {
    return static_cast<double>(range_dps) / 32768.0 * kPi / 180.0;
}

}  // namespace bmi160

using hal::ImuFault;
using hal::Nanoseconds;

bool isProperAxisMapping(const control::Mat3& m) noexcept {
    if (!m.allFinite()) return false;
    const control::Mat3 gram = m.transpose() * m;
    if ((gram - control::Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-9) return false;
    return std::abs(m.determinant() - 1.0) < 1e-9;
}

const char* checkBmi160Config(const Bmi160Config& c) noexcept {
    if (bmi160::accelRangeCode(c.accel_range_g) < 0) return "accel range must be 2, 4, 8 or 16 g";
    if (bmi160::gyroRangeCode(c.gyro_range_dps) < 0)
        return "gyro range must be 125, 250, 500, 1000 or 2000 deg/s";
    if (bmi160::odrCode(c.odr_hz) < 0)
        return "output data rate must be 25, 50, 100, 200, 400, 800 or 1600 Hz (no 1 kHz rate)";
    if (!isProperAxisMapping(c.sensor_to_body)) return "sensor_to_body is not a proper rotation";
    if (c.stuck_frames < 0 || c.saturation_frames < 1) return "bad stuck or saturation count";
    if (c.retry_period <= 0 || c.health_period <= 0) return "retry and health periods must be > 0";
    if (c.power_up_wait < 0 || c.soft_reset_wait < 0 || c.accel_start_wait < 0 ||
        c.gyro_start_wait < 0 || c.suspended_write_gap < 0)
        return "waits must be >= 0";
    return nullptr;
}

Bmi160::Bmi160(hal::SpiDevice& spi, const hal::Clock& clock, const Bmi160Config& config) noexcept
    : spi_(spi), clock_(clock), config_(config), config_error_(checkBmi160Config(config)) {
    if (config_error_ != nullptr) {
        next_service_ = kNever;
        return;
    }
    accel_scale_ = bmi160::accelScale(config.accel_range_g);
    gyro_scale_ = bmi160::gyroScale(config.gyro_range_dps);
    const auto odr = static_cast<std::uint8_t>(bmi160::odrCode(config.odr_hz));
    // ACC_CONF / GYR_CONF: acc_us = 0, bwp normal, odr (1600 Hz: 0x2C, as ArduPilot).
    config_table_[0] = {bmi160::kAccConf, static_cast<std::uint8_t>(bmi160::kBwpNormal | odr)};
    config_table_[1] = {bmi160::kAccRange,
                        static_cast<std::uint8_t>(bmi160::accelRangeCode(config.accel_range_g))};
    config_table_[2] = {bmi160::kGyrConf, static_cast<std::uint8_t>(bmi160::kBwpNormal | odr)};
    config_table_[3] = {bmi160::kGyrRange,
                        static_cast<std::uint8_t>(bmi160::gyroRangeCode(config.gyro_range_dps))};
    config_table_[4] = {bmi160::kFifoConfig1, bmi160::kFifoGyrAccHeaderless};
}

Bmi160::Counters Bmi160::counters() const noexcept {
    constexpr auto r = std::memory_order_relaxed;
    Counters c;
    c.samples = counters_.samples.load(r);
    c.frames = counters_.frames.load(r);
    c.fifo_flushes = counters_.fifo_flushes.load(r);
    c.fifo_overreads = counters_.fifo_overreads.load(r);
    c.bus_errors = counters_.bus_errors.load(r);
    c.init_attempts = counters_.init_attempts.load(r);
    c.inits_completed = counters_.inits_completed.load(r);
    c.health_checks = counters_.health_checks.load(r);
    return c;
}

// ------------------------------------------------------------ bus helpers

bool Bmi160::transfer(int length) noexcept {
    const auto n = static_cast<std::size_t>(length);
    if (spi_.transfer(std::span<const std::uint8_t>(tx_, n), std::span<std::uint8_t>(rx_, n)))
        return true;
    bump(counters_.bus_errors);
    return false;
}

bool Bmi160::readRegister(std::uint8_t reg, std::uint8_t& value) noexcept {
    tx_[0] = static_cast<std::uint8_t>(bmi160::kReadBit | reg);
    tx_[1] = 0;
    if (!transfer(2)) return false;
    value = rx_[1];
    return true;
}

bool Bmi160::writeRegister(std::uint8_t reg, std::uint8_t value) noexcept {
    tx_[0] = static_cast<std::uint8_t>(reg & 0x7F);
    tx_[1] = value;
    return transfer(2);
}

// ------------------------------------------------------------ read side

void Bmi160::failRead(ImuFault fault, Nanoseconds now) noexcept {
    fault_.store(fault, std::memory_order_release);
    read_fault_time_ = now;
    phase_.store(Phase::kNeedsReinit, std::memory_order_release);
}

bool Bmi160::readTransferFailed(Nanoseconds now) noexcept {
    // One failed ioctl (a transient controller error) costs this tick's
    // sample, not the ~0.2 s of a re-initialisation; kReadFailuresToFault in
    // a row are a bus error (then the bus is service()'s: touch nothing).
    if (++read_transfer_failures_ >= kReadFailuresToFault) {
        read_transfer_failures_ = 0;
        failRead(ImuFault::kBusError, now);
    }
    return false;
}

bool Bmi160::healthCheck(Nanoseconds now) noexcept {
    // One 5-byte burst from CHIP_ID: 0x00 CHIP_ID, 0x01 (reserved), 0x02
    // ERR_REG, 0x03 PMU_STATUS.
    bump(counters_.health_checks);
    next_health_ = now + config_.health_period;
    tx_[0] = bmi160::kReadBit | bmi160::kChipId;
    std::memset(tx_ + 1, 0, 4);
    if (!transfer(5)) return readTransferFailed(now);
    if (rx_[1] != bmi160::kChipIdValue) {  // no answer (0xFF / 0x00) or another chip
        failRead(ImuFault::kNotFound, now);
        return false;
    }
    // The error flags, or sensors no longer normal (the chip reset itself).
    if ((rx_[3] & bmi160::kErrFaultMask) != 0 ||
        (rx_[4] & bmi160::kPmuMask) != bmi160::kPmuBothNormal) {
        failRead(ImuFault::kErrorRegister, now);
        return false;
    }
    return true;
}

bool Bmi160::read(hal::ImuSample& sample) noexcept {
    if (phase_.load(std::memory_order_acquire) != Phase::kRunning) return false;
    const Nanoseconds now = clock_.now();
    if (now >= next_health_ && !healthCheck(now)) return false;

    // FIFO_LENGTH: 11-bit byte count, LSB first.
    tx_[0] = bmi160::kReadBit | bmi160::kFifoLength0;
    tx_[1] = tx_[2] = 0;
    if (!transfer(3)) return readTransferFailed(now);
    const int length = rx_[1] | ((rx_[2] & 0x07) << 8);
    int frames = length / bmi160::kFrameBytes;
    if (frames == 0) {
        read_transfer_failures_ = 0;  // every transfer this read needed went through
        return false;
    }
    if (frames > kMaxFramesPerRead || length > bmi160::kFifoBytes) {
        // Too late (or an impossible length, e.g. a corrupted transfer): the
        // data is stale; flush and start fresh at the next tick. The periodic
        // health check tells a vanished chip from a late tick.
        bump(counters_.fifo_flushes);
        tx_[0] = bmi160::kCmd;
        tx_[1] = bmi160::kCmdFifoFlush;
        if (!transfer(2)) return readTransferFailed(now);
        next_health_ = std::min(next_health_, now);  // check the chip at the next read
        return false;
    }

    const int n = 1 + frames * bmi160::kFrameBytes;
    tx_[0] = bmi160::kReadBit | bmi160::kFifoData;
    std::memset(tx_ + 1, 0, static_cast<std::size_t>(n - 1));
    if (!transfer(n)) return readTransferFailed(now);
    read_transfer_failures_ = 0;

    std::int32_t sum[6] = {0, 0, 0, 0, 0, 0};
    int used = 0;
    for (int f = 0; f < frames; ++f) {
        const std::uint8_t* p = rx_ + 1 + f * bmi160::kFrameBytes;
        bool overread = true;
        for (int b = 0; b < bmi160::kFrameBytes; ++b) overread = overread && p[b] == 0x80;
        if (overread) {  // the FIFO's "nothing here" fill
            bump(counters_.fifo_overreads);
            continue;
        }
        bool railed = false;
        for (int a = 0; a < 6; ++a) {
            const auto raw = static_cast<std::int16_t>(p[2 * a] | (p[2 * a + 1] << 8));
            railed = railed || raw >= 32767 || raw <= -32767;
            sum[a] += raw;
        }
        saturation_run_ = railed ? saturation_run_ + 1 : 0;
        if (have_last_frame_ && std::memcmp(p, last_frame_, bmi160::kFrameBytes) == 0)
            ++stuck_run_;
        else
            stuck_run_ = 1;
        std::memcpy(last_frame_, p, bmi160::kFrameBytes);
        have_last_frame_ = true;
        ++used;
        if (saturation_run_ >= config_.saturation_frames) {
            failRead(ImuFault::kSaturated, now);
            return false;
        }
        if (config_.stuck_frames > 0 && stuck_run_ >= config_.stuck_frames) {
            failRead(ImuFault::kStuck, now);
            return false;
        }
    }
    if (used == 0) return false;
    counters_.frames.store(
        counters_.frames.load(std::memory_order_relaxed) + static_cast<std::uint64_t>(used),
        std::memory_order_relaxed);

    const double inv = 1.0 / used;
    const control::Vec3 gyro(sum[0] * inv, sum[1] * inv, sum[2] * inv);
    const control::Vec3 accel(sum[3] * inv, sum[4] * inv, sum[5] * inv);
    sample.time = now;
    sample.gyro = config_.sensor_to_body * (gyro * gyro_scale_);
    sample.accel = config_.sensor_to_body * (accel * accel_scale_);
    bump(counters_.samples);
    return true;
}

}  // namespace rigidlift::drivers
