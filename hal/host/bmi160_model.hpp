// A register-level Bosch BMI160 behind hal::SpiDevice, so the real driver
// (drivers/bmi160) runs against it in SIL and in the tests. Facts from
// ../shared/reference/protocols.md section B; what the sources did not settle
// is chosen here and marked "model choice".
//
// What it models:
//   * the interface: I2C mode at power-up and after a soft reset. A transfer
//     in I2C mode is not answered (MISO floats high: every rx byte 0xFF, model
//     choice) and its chip-select rising edge switches the chip to SPI, so the
//     data-sheet's dummy read of 0x7F (TX FF 00) is what makes the next
//     transfer work. In SPI mode byte 0 is `0x80 | addr` for a read (data from
//     rx[1] on) or `addr` for a write (data from tx[1] on); bursts
//     auto-increment the address except at FIFO_DATA (0x24).
//   * the power-up (5 ms, model choice under the data sheet's "< 10 ms") and
//     the soft reset (0xB6: every register back to its reset value, FIFO
//     emptied, sensors suspended, I2C mode, and no answer for 1 ms, the
//     Bosch/Linux figure): transfers in those windows are not answered and do
//     not switch the interface.
//   * CMD (0x7E): accel normal 0x11 (data after 3.8 ms), gyro normal 0x15
//     (after 80 ms), suspend 0x10 / 0x14, FIFO flush 0xB0, soft reset 0xB6. A
//     command written while a power-mode change is still in progress is
//     dropped and sets ERR_REG drop_cmd_err (bit 6) (model choice, of the
//     data sheet's drop_cmd_err meaning); other values are ignored.
//   * PMU_STATUS (0x03): a sensor shows normal (01) once its start-up time has
//     passed, suspend (00) before.
//   * reset values: CHIP_ID 0xD1; ACC_CONF 0x28 (100 Hz, normal), ACC_RANGE
//     0x03 (+-2 g), GYR_CONF 0x28 (100 Hz, normal), GYR_RANGE 0x00
//     (+-2000 deg/s) -- the defaults protocols.md gives as [Q], the exact bytes
//     are [U] there; FIFO_CONFIG_0 0x80 and FIFO_CONFIG_1 0x10 (header mode)
//     are [U] too (model choice); everything else 0.
//   * data: with both sensors normal, a frame every 1/ODR on the model's
//     clock (the gyro's ODR code of GYR_CONF for both sensors; the driver sets
//     them equal, as headerless G+A frames need). Frames are generated lazily
//     at each transfer, all those due since the last one, each from
//     ImuTruthSource::imuTruth() when generated (so the frames of one transfer
//     share the truth of that moment). The truth (body frame) goes into sensor
//     axes with sensor_to_body^T, gets a gyro bias and white noise (sigma per
//     sample = density * sqrt(ODR), the Allan convention of SimImu), and is
//     quantised to int16 with saturation at the range's scale. Scale: accel
//     2^15 / range LSB per g (the data sheet's 16384 LSB/g at 2 g, exact);
//     gyro the data sheet's nominal 16.4 LSB/(deg/s) at 2000 deg/s (16.4 *
//     2000 / range), 0.1 % more than 2^15/range (pitfall 8): a real chip's
//     typical, so a driver's convention shows.
//   * the data registers 0x0C..0x17 hold the newest frame; STATUS (0x1B)
//     drdy_gyr (bit 6) / drdy_acc (bit 7) set with each frame and cleared by
//     reading the gyro / accel data registers.
//   * the FIFO: 1024 bytes; with FIFO_CONFIG_1 = 0xC0 (gyro + accel,
//     headerless) each frame adds 12 bytes (gx gy gz ax ay az, int16 LE); other
//     FIFO configurations are not modelled (no frames are queued). When full,
//     the oldest frame is dropped (stream mode, model choice; counted).
//     FIFO_LENGTH (0x22/0x23) is the byte count; reading FIFO_DATA pops bytes,
//     and an over-read returns 0x80.
//   * SENSORTIME (0x18..0x1A): 39.0625 us ticks since power-up, 24 bits.
//   * not modelled: the 450 us write gap in suspend, interrupts, offsets, FOC,
//     NVM, self-test, the temperature (reads 0 = 23 degC), header-mode FIFO.
//
// Faults to inject (they persist across soft resets): absent (MISO all 0xFF
// or all 0x00, the chip never answers), a wrong chip id, stuck data (frames
// keep coming, frozen at the last values), saturated data (every axis at
// +32767), bit errors on MISO (each rx bit flips with a probability), an
// ERR_REG value (ORed into the register), and transfers that fail outright (as
// an ioctl error would). All randomness comes from one SimRandom seeded at
// construction: runs are deterministic. No heap after construction.
//
// Noise is off by default (the tests' exact values). A SIL must give it the
// SimParams densities: a vehicle at rest has a constant truth, and with no
// noise the frames are identical, which the driver rightly calls stuck after
// 100 of them (a real chip is never that quiet).
#pragma once

#include <cstdint>
#include <span>

#include "control/math.hpp"
#include "hal/clock.hpp"
#include "hal/host/device_truth.hpp"
#include "hal/host/world.hpp"
#include "hal/spi_device.hpp"

namespace rigidlift::hal::host {

struct Bmi160ModelParams {
    // The true mounting: v_body = sensor_to_body * v_sensor (a proper rotation).
    control::Mat3 sensor_to_body = control::Mat3::Identity();
    double gyro_noise_density = 0.0;   // rad/s/sqrt(Hz); 0 = noise off
    double accel_noise_density = 0.0;  // m/s^2/sqrt(Hz)
    double gyro_bias = 0.0;            // rad/s on each sensor axis, sign from the seed
    std::uint64_t seed = 1;
    Nanoseconds power_up_time = 5'000'000;
    Nanoseconds soft_reset_time = 1'000'000;
    Nanoseconds accel_start_time = 3'800'000;
    Nanoseconds gyro_start_time = 80'000'000;
};

class Bmi160Model final : public SpiDevice {
  public:
    enum class Presence : std::uint8_t { kPresent, kAbsentMisoHigh, kAbsentMisoLow };
    static constexpr int kFifoBytes = 1024;
    static constexpr int kFrameBytes = 12;

    struct Counters {
        std::uint64_t transfers = 0;
        std::uint64_t frames_generated = 0;
        std::uint64_t fifo_overflows = 0;  // frames dropped because the FIFO was full
        std::uint64_t bit_flips = 0;
        std::uint64_t soft_resets = 0;
        std::uint64_t dropped_commands = 0;
    };

    // Powered at construction: the power-up time counts from clock.now().
    Bmi160Model(const ImuTruthSource& truth, const Clock& clock, const Bmi160ModelParams& params);

    // The sensor's errors, replaced whole (the live SIL learns them from the
    // world's first frame): the same seed gives the same bias signs and noise
    // as a model constructed with these params.
    void setSensorErrors(double gyro_noise_density, double accel_noise_density, double gyro_bias,
                         std::uint64_t seed) noexcept;
    const Bmi160ModelParams& params() const noexcept { return params_; }

    bool transfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) noexcept override;

    // Fault injection.
    void setPresence(Presence presence) noexcept { presence_ = presence; }
    void setChipId(std::uint8_t id) noexcept { chip_id_ = id; }
    void setStuck(bool stuck) noexcept { stuck_ = stuck; }
    void setSaturated(bool saturated) noexcept { saturated_ = saturated; }
    void setBitErrorProbability(double p) noexcept { bit_error_probability_ = p; }
    void setErrorRegister(std::uint8_t value) noexcept { injected_err_ = value; }
    void setTransferFailure(bool fail) noexcept { fail_transfers_ = fail; }

    // Introspection for tests.
    bool spiMode() const noexcept { return spi_mode_; }
    std::uint8_t reg(std::uint8_t addr) const noexcept { return regs_[addr & 0x7F]; }
    int fifoLength() const noexcept { return fifo_count_; }
    bool accelNormal(Nanoseconds now) const noexcept;
    bool gyroNormal(Nanoseconds now) const noexcept;
    double odrHz() const noexcept;
    const Counters& counters() const noexcept { return counters_; }
    // LSB sizes in SI of the current ranges (see the class comment).
    double accelLsb() const noexcept;  // m/s^2 per LSB
    double gyroLsb() const noexcept;   // rad/s per LSB

  private:
    enum class Power : std::uint8_t { kSuspend, kNormal };
    void reset(Nanoseconds now) noexcept;
    void generateFrames(Nanoseconds now) noexcept;
    void pushFrame(const std::uint8_t* frame) noexcept;
    std::uint8_t readByte(std::uint8_t addr, Nanoseconds now) noexcept;
    void writeByte(std::uint8_t addr, std::uint8_t value, Nanoseconds now) noexcept;
    void command(std::uint8_t value, Nanoseconds now) noexcept;
    bool dataRunning(Nanoseconds now) const noexcept;

    const ImuTruthSource& truth_;
    const Clock& clock_;
    Bmi160ModelParams params_;
    SimRandom rng_;
    Vec3 gyro_bias_ = Vec3::Zero();  // sensor axes, rad/s

    std::uint8_t regs_[128]{};
    bool spi_mode_ = false;
    Nanoseconds powered_at_ = 0;
    Nanoseconds busy_until_ = 0;  // power-up or soft reset in progress: no answer
    Power acc_power_ = Power::kSuspend;
    Power gyr_power_ = Power::kSuspend;
    Nanoseconds acc_ready_at_ = 0;
    Nanoseconds gyr_ready_at_ = 0;
    Nanoseconds next_frame_at_ = 0;
    bool frames_started_ = false;
    std::uint8_t internal_err_ = 0;
    std::uint8_t last_frame_[kFrameBytes]{};

    std::uint8_t fifo_[kFifoBytes]{};
    int fifo_head_ = 0;  // index of the oldest byte
    int fifo_count_ = 0;

    Presence presence_ = Presence::kPresent;
    std::uint8_t chip_id_ = 0xD1;
    bool stuck_ = false;
    bool saturated_ = false;
    double bit_error_probability_ = 0.0;
    std::uint8_t injected_err_ = 0;
    bool fail_transfers_ = false;
    Counters counters_;
};

}  // namespace rigidlift::hal::host
