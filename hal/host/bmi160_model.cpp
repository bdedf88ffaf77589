#include "hal/host/bmi160_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace rigidlift::hal::host {

namespace {

// Registers (protocols.md B1).
constexpr std::uint8_t kChipId = 0x00;
constexpr std::uint8_t kErrReg = 0x02;
constexpr std::uint8_t kPmuStatus = 0x03;
constexpr std::uint8_t kGyrXL = 0x0C;
constexpr std::uint8_t kAccXL = 0x12;
constexpr std::uint8_t kAccZH = 0x17;
constexpr std::uint8_t kSensorTime0 = 0x18;
constexpr std::uint8_t kStatus = 0x1B;
constexpr std::uint8_t kFifoLength0 = 0x22;
constexpr std::uint8_t kFifoLength1 = 0x23;
constexpr std::uint8_t kFifoData = 0x24;
constexpr std::uint8_t kAccConf = 0x40;
constexpr std::uint8_t kAccRange = 0x41;
constexpr std::uint8_t kGyrConf = 0x42;
constexpr std::uint8_t kGyrRange = 0x43;
constexpr std::uint8_t kFifoConfig0 = 0x46;
constexpr std::uint8_t kFifoConfig1 = 0x47;
constexpr std::uint8_t kCmd = 0x7E;
constexpr std::uint8_t kFirstWritable = 0x40;

constexpr std::uint8_t kStatusDrdyAcc = 0x80;
constexpr std::uint8_t kStatusDrdyGyr = 0x40;
constexpr std::uint8_t kErrDropCmd = 0x40;

constexpr double kStandardGravity = 9.80665;
constexpr double kPi = 3.14159265358979323846;

std::int16_t quantise(double value, double lsb) noexcept {
    const double counts = std::nearbyint(value / lsb);
    if (!(counts < 32767.0)) return 32767;  // also NaN
    if (counts < -32768.0) return -32768;
    return static_cast<std::int16_t>(counts);
}

}  // namespace

Bmi160Model::Bmi160Model(const ImuTruthSource& truth, const Clock& clock,
                         const Bmi160ModelParams& params)
    : truth_(truth), clock_(clock), params_(params), rng_(params.seed) {
    setSensorErrors(params.gyro_noise_density, params.accel_noise_density, params.gyro_bias,
                    params.seed);
    powered_at_ = clock.now();
    reset(powered_at_);
    busy_until_ = powered_at_ + params_.power_up_time;
}

void Bmi160Model::setSensorErrors(double gyro_noise_density, double accel_noise_density,
                                  double gyro_bias, std::uint64_t seed) noexcept {
    params_.gyro_noise_density = gyro_noise_density;
    params_.accel_noise_density = accel_noise_density;
    params_.gyro_bias = gyro_bias;
    params_.seed = seed;
    rng_ = SimRandom(seed);
    for (int k = 0; k < 3; ++k) gyro_bias_[k] = (rng_.uniform() < 0.5 ? -1.0 : 1.0) * gyro_bias;
}

void Bmi160Model::reset(Nanoseconds now) noexcept {
    std::memset(regs_, 0, sizeof regs_);
    regs_[kAccConf] = 0x28;
    regs_[kAccRange] = 0x03;
    regs_[kGyrConf] = 0x28;
    regs_[kGyrRange] = 0x00;
    regs_[kFifoConfig0] = 0x80;
    regs_[kFifoConfig1] = 0x10;
    spi_mode_ = false;
    acc_power_ = Power::kSuspend;
    gyr_power_ = Power::kSuspend;
    acc_ready_at_ = gyr_ready_at_ = now;
    frames_started_ = false;
    internal_err_ = 0;
    fifo_head_ = fifo_count_ = 0;
    std::memset(last_frame_, 0, sizeof last_frame_);
}

bool Bmi160Model::accelNormal(Nanoseconds now) const noexcept {
    return acc_power_ == Power::kNormal && now >= acc_ready_at_;
}
bool Bmi160Model::gyroNormal(Nanoseconds now) const noexcept {
    return gyr_power_ == Power::kNormal && now >= gyr_ready_at_;
}
bool Bmi160Model::dataRunning(Nanoseconds now) const noexcept {
    return accelNormal(now) && gyroNormal(now);
}

double Bmi160Model::odrHz() const noexcept {
    // 100 * 2^(code - 8) (ArduPilot's rule, protocols.md B3); reserved codes clamp.
    const int code = std::clamp(regs_[kGyrConf] & 0x0F, 1, 13);
    return 100.0 * std::ldexp(1.0, code - 8);
}

double Bmi160Model::accelLsb() const noexcept {
    int range_g = 2;
    switch (regs_[kAccRange] & 0x0F) {
        case 0x05:
            range_g = 4;
            break;
        case 0x08:
            range_g = 8;
            break;
        case 0x0C:
            range_g = 16;
            break;
        default:
            range_g = 2;
            break;  // 0x03 and the reserved codes
    }
    return range_g * kStandardGravity / 32768.0;
}

double Bmi160Model::gyroLsb() const noexcept {
    const int code = std::min(regs_[kGyrRange] & 0x07, 4);
    const double lsb_per_dps = 16.4 * static_cast<double>(1 << code);  // 16.4 at +-2000
    return (kPi / 180.0) / lsb_per_dps;
}

void Bmi160Model::pushFrame(const std::uint8_t* frame) noexcept {
    if (fifo_count_ + kFrameBytes > kFifoBytes) {  // full: drop the oldest frame
        const int drop = std::min(kFrameBytes, fifo_count_);
        fifo_head_ = (fifo_head_ + drop) % kFifoBytes;
        fifo_count_ -= drop;
        ++counters_.fifo_overflows;
    }
    for (int b = 0; b < kFrameBytes; ++b)
        fifo_[(fifo_head_ + fifo_count_ + b) % kFifoBytes] = frame[b];
    fifo_count_ += kFrameBytes;
}

void Bmi160Model::generateFrames(Nanoseconds now) noexcept {
    if (!dataRunning(now)) {
        frames_started_ = false;
        return;
    }
    const double odr = odrHz();
    const auto period = static_cast<Nanoseconds>(std::llround(1e9 / odr));
    if (!frames_started_) {
        frames_started_ = true;
        next_frame_at_ = std::max(acc_ready_at_, gyr_ready_at_) + period;
    }
    if (now < next_frame_at_) return;
    // All frames due since the last transfer, from the truth of now.
    const ImuTruth truth = truth_.imuTruth();
    const Mat3 body_to_sensor = params_.sensor_to_body.transpose();
    const Vec3 gyro_sensor = body_to_sensor * truth.gyro;
    const Vec3 accel_sensor = body_to_sensor * truth.accel;
    const double gyro_sigma = params_.gyro_noise_density * std::sqrt(odr);
    const double accel_sigma = params_.accel_noise_density * std::sqrt(odr);
    const double glsb = gyroLsb();
    const double alsb = accelLsb();
    const bool to_fifo = regs_[kFifoConfig1] == 0xC0;
    while (next_frame_at_ <= now) {
        next_frame_at_ += period;
        std::uint8_t frame[kFrameBytes];
        if (stuck_) {
            std::memcpy(frame, last_frame_, kFrameBytes);
        } else {
            for (int a = 0; a < 6; ++a) {
                std::int16_t raw = 32767;
                if (!saturated_) {
                    const double v =
                        a < 3 ? gyro_sensor[a] + gyro_bias_[a] + gyro_sigma * rng_.normal()
                              : accel_sensor[a - 3] + accel_sigma * rng_.normal();
                    raw = quantise(v, a < 3 ? glsb : alsb);
                }
                const auto u = static_cast<std::uint16_t>(raw);
                frame[2 * a] = static_cast<std::uint8_t>(u & 0xFF);
                frame[2 * a + 1] = static_cast<std::uint8_t>(u >> 8);
            }
        }
        std::memcpy(last_frame_, frame, kFrameBytes);
        std::memcpy(regs_ + kGyrXL, frame, kFrameBytes);
        regs_[kStatus] |= kStatusDrdyAcc | kStatusDrdyGyr;
        if (to_fifo) pushFrame(frame);
        ++counters_.frames_generated;
    }
}

std::uint8_t Bmi160Model::readByte(std::uint8_t addr, Nanoseconds now) noexcept {
    switch (addr) {
        case kChipId:
            return chip_id_;
        case kErrReg: {
            const std::uint8_t value = regs_[kErrReg] | internal_err_ | injected_err_;
            internal_err_ = 0;  // clear on read (model choice)
            return value;
        }
        case kPmuStatus:
            return static_cast<std::uint8_t>((accelNormal(now) ? 0x10 : 0) |
                                             (gyroNormal(now) ? 0x04 : 0));
        case kFifoLength0:
            return static_cast<std::uint8_t>(fifo_count_ & 0xFF);
        case kFifoLength1:
            return static_cast<std::uint8_t>((fifo_count_ >> 8) & 0x07);
        case kFifoData: {
            if (fifo_count_ == 0) return 0x80;  // over-read
            const std::uint8_t value = fifo_[fifo_head_];
            fifo_head_ = (fifo_head_ + 1) % kFifoBytes;
            --fifo_count_;
            return value;
        }
        case kSensorTime0:
        case kSensorTime0 + 1:
        case kSensorTime0 + 2: {
            // 39.0625 us = 625/16 us per tick: ticks = ns * 16 / 625000.
            const auto ticks = static_cast<std::uint64_t>((now - powered_at_) * 16 / 625'000);
            return static_cast<std::uint8_t>((ticks >> (8 * (addr - kSensorTime0))) & 0xFF);
        }
        default:
            break;
    }
    const std::uint8_t value = regs_[addr & 0x7F];
    if (addr >= kGyrXL && addr < kAccXL) regs_[kStatus] &= ~kStatusDrdyGyr;
    if (addr >= kAccXL && addr <= kAccZH) regs_[kStatus] &= ~kStatusDrdyAcc;
    return value;
}

void Bmi160Model::command(std::uint8_t value, Nanoseconds now) noexcept {
    if (value == 0xB6) {  // soft reset
        ++counters_.soft_resets;
        reset(now);
        busy_until_ = now + params_.soft_reset_time;
        return;
    }
    const bool changing = (acc_power_ == Power::kNormal && now < acc_ready_at_) ||
                          (gyr_power_ == Power::kNormal && now < gyr_ready_at_);
    if (changing) {
        internal_err_ |= kErrDropCmd;
        ++counters_.dropped_commands;
        return;
    }
    switch (value) {
        case 0x10:
            acc_power_ = Power::kSuspend;
            break;
        case 0x11:
            if (acc_power_ != Power::kNormal) {
                acc_power_ = Power::kNormal;
                acc_ready_at_ = now + params_.accel_start_time;
            }
            break;
        case 0x14:
            gyr_power_ = Power::kSuspend;
            break;
        case 0x15:
            if (gyr_power_ != Power::kNormal) {
                gyr_power_ = Power::kNormal;
                gyr_ready_at_ = now + params_.gyro_start_time;
            }
            break;
        case 0xB0:
            fifo_head_ = fifo_count_ = 0;
            break;
        default:
            break;  // other commands are not modelled
    }
}

void Bmi160Model::writeByte(std::uint8_t addr, std::uint8_t value, Nanoseconds now) noexcept {
    if (addr == kCmd) return command(value, now);
    if (addr < kFirstWritable || addr == 0x7F) return;  // read-only: ignored
    regs_[addr] = value;
    if (addr == kFifoConfig1) fifo_head_ = fifo_count_ = 0;  // a new layout: start empty
}

bool Bmi160Model::transfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) noexcept {
    if (tx.size() != rx.size() || tx.size() > kMaxTransfer) return false;
    if (fail_transfers_) return false;
    ++counters_.transfers;
    const Nanoseconds now = clock_.now();
    if (presence_ != Presence::kPresent) {
        std::fill(rx.begin(), rx.end(), presence_ == Presence::kAbsentMisoHigh ? 0xFF : 0x00);
        return true;
    }
    std::fill(rx.begin(), rx.end(), 0xFF);  // MISO not driven: pulled high
    if (now < busy_until_) return true;     // powering up or resetting: no answer
    if (!spi_mode_) {
        spi_mode_ = true;  // the rising edge of CSB at the end of this transfer
        return true;
    }
    if (tx.empty()) return true;
    generateFrames(now);
    const bool is_read = (tx[0] & 0x80) != 0;
    auto addr = static_cast<std::uint8_t>(tx[0] & 0x7F);
    rx[0] = 0xFF;
    for (std::size_t k = 1; k < tx.size(); ++k) {
        if (is_read) {
            rx[k] = readByte(addr, now);
        } else {
            rx[k] = 0xFF;
            writeByte(addr, tx[k], now);
            if (!spi_mode_) break;  // a soft reset in a burst ends it
        }
        if (addr != kFifoData && addr < 0x7F) ++addr;
    }
    if (bit_error_probability_ > 0.0) {
        for (std::size_t k = 0; k < rx.size(); ++k)
            for (int b = 0; b < 8; ++b)
                if (rng_.uniform() < bit_error_probability_) {
                    rx[k] = static_cast<std::uint8_t>(rx[k] ^ (1u << b));
                    ++counters_.bit_flips;
                }
    }
    return true;
}

}  // namespace rigidlift::hal::host
