// Bosch BMI160 six-axis IMU over SPI (issue 12). Facts and their sources:
// ../shared/reference/protocols.md section B (register map, start-up, scale
// factors) and C (pitfalls 8 and 9).
//
// Data path: the on-chip FIFO, headerless, gyro + accel frames of 12 bytes
// (FIFO_CONFIG_1 = 0xC0), as ArduPilot does. The chip has no 1 kHz output rate
// (accel: ... 800, 1600 Hz; gyro: ... 1600, 3200 Hz), so it runs at 1600 Hz and
// each 1 kHz read() finds 1 or 2 new frames (1.6 on average). With the FIFO,
// read() uses every one of them and returns their mean (a boxcar decimator:
// each output is the average of the frames since the last tick, so nothing
// is dropped and the 1.6:1 ratio does not alias as taking the newest one would).
// A late tick loses nothing either: the frames wait in the FIFO. Data-ready
// polling would see only the newest sample at each tick and drop 0.6 of them.
//
// Threads. Two callers share one Bmi160, without locks:
//   * service(now), from a background thread on the board (between ticks in
//     the lockstep simulator), does the start-up and its retries: at most one
//     register access or one wait check per call, never blocking;
//   * read(), from the 1 kHz thread, reads the FIFO and watches health.
// The handoff is `phase_`, an atomic written with release and read with
// acquire. service() touches the bus and the driver's state only while the
// phase is not kRunning; it publishes kRunning last, after every register and
// the read side's state are set up. read() touches the bus only in kRunning;
// a fault it finds is written (fault time, diagnosis) before it stores
// kNeedsReinit, which hands the bus back to service(). So the SPI device is
// never used by both at once. fault() and counters() may be called from any
// thread (atomics).
#pragma once

#include <atomic>
#include <cstdint>
#include <limits>

#include "control/math.hpp"
#include "hal/clock.hpp"
#include "hal/imu.hpp"
#include "hal/spi_device.hpp"

namespace rigidlift::drivers {

namespace bmi160 {
// Registers (protocols.md B1).
inline constexpr std::uint8_t kChipId = 0x00;
inline constexpr std::uint8_t kErrReg = 0x02;
inline constexpr std::uint8_t kPmuStatus = 0x03;
inline constexpr std::uint8_t kGyrXL = 0x0C;
inline constexpr std::uint8_t kStatus = 0x1B;
inline constexpr std::uint8_t kFifoLength0 = 0x22;
inline constexpr std::uint8_t kFifoData = 0x24;
inline constexpr std::uint8_t kAccConf = 0x40;
inline constexpr std::uint8_t kAccRange = 0x41;
inline constexpr std::uint8_t kGyrConf = 0x42;
inline constexpr std::uint8_t kGyrRange = 0x43;
inline constexpr std::uint8_t kFifoConfig0 = 0x46;
inline constexpr std::uint8_t kFifoConfig1 = 0x47;
inline constexpr std::uint8_t kCmd = 0x7E;
inline constexpr std::uint8_t kSpiDummy = 0x7F;  // not a register: a read switches to SPI
inline constexpr std::uint8_t kReadBit = 0x80;
inline constexpr std::uint8_t kChipIdValue = 0xD1;
// CMD values (B1).
inline constexpr std::uint8_t kCmdAccNormal = 0x11;
inline constexpr std::uint8_t kCmdAccSuspend = 0x10;
inline constexpr std::uint8_t kCmdGyrNormal = 0x15;
inline constexpr std::uint8_t kCmdGyrSuspend = 0x14;
inline constexpr std::uint8_t kCmdFifoFlush = 0xB0;
inline constexpr std::uint8_t kCmdSoftReset = 0xB6;
// FIFO_CONFIG_1: gyr_en | acc_en, header_en = 0: headerless G+A frames.
inline constexpr std::uint8_t kFifoGyrAccHeaderless = 0xC0;
inline constexpr int kFrameBytes = 12;  // gx gy gz ax ay az, int16 little-endian
inline constexpr int kFifoBytes = 1024;
// PMU_STATUS & 0x3C with accel and gyro normal (B3, Betaflight's check).
inline constexpr std::uint8_t kPmuMask = 0x3C;
inline constexpr std::uint8_t kPmuBothNormal = 0x14;
// ERR_REG flags that fault the driver: fatal_err (bit 0), err_code (bits 4:1)
// and drop_cmd_err (bit 6, a command of ours was dropped). i2c_fail_err
// (bit 5, the I2C master for an aux magnetometer) and mag_drdy_err (bit 7)
// concern a magnetometer this board does not have.
inline constexpr std::uint8_t kErrFaultMask = 0x5F;
// Bandwidth field "normal" (bwp = 0b010 accel, 0b10 gyro): 0x20 in the register.
inline constexpr std::uint8_t kBwpNormal = 0x20;

// Codes, or -1 when the value is not one the chip has (B1, B3).
int accelRangeCode(int range_g) noexcept;   // 2 -> 0x03, 4 -> 0x05, 8 -> 0x08, 16 -> 0x0C
int gyroRangeCode(int range_dps) noexcept;  // 2000 -> 0 ... 125 -> 4
int odrCode(int odr_hz) noexcept;           // 25 ... 1600 Hz: 100 * 2^(code - 8)
// SI per LSB, 2^15 / range convention (ArduPilot, Linux; B3 and pitfall 8):
// accel (range_g * 9.80665) / 32768 m/s^2; gyro (range_dps / 32768) deg/s in
// rad/s. The datasheet's nominal gyro 16.4 LSB/(deg/s) at +-2000 is 0.1 %
// more sensitive than 2^15/2000 = 16.384; the chip's own sensitivity
// tolerance is larger than that, so the exact power of two is kept.
double accelScale(int range_g) noexcept;
double gyroScale(int range_dps) noexcept;
}  // namespace bmi160

// A proper rotation: orthonormal (R^T R = I within 1e-9) with det(R) = +1.
// A mirror (det -1) would turn a right-handed sensor into a left-handed body.
bool isProperAxisMapping(const control::Mat3& m) noexcept;

struct Bmi160Config {
    // +-16 g (2048 LSB/g, 4.788e-3 m/s^2 per LSB) and +-2000 deg/s
    // (16.384 LSB/(deg/s), 1.065e-3 rad/s per LSB), as ArduPilot and PX4 run
    // it: the headroom keeps motor vibration (which can exceed 8 g peak on a
    // stiff frame) from clipping, and the resolution stays far below the
    // noise floor. Allowed: 2/4/8/16 g; 125/250/500/1000/2000 deg/s.
    int accel_range_g = 16;
    int gyro_range_dps = 2000;
    // Both sensors at one rate (headerless G+A FIFO frames need equal rates).
    // 1600 Hz: the highest rate the accelerometer has, and the chip has no
    // 1 kHz rate (800 and 1600 straddle it). Allowed: 25 * 2^k up to 1600.
    int odr_hz = 1600;
    // v_body = sensor_to_body * v_sensor; whoever builds the config checks it
    // with isProperAxisMapping() (the driver refuses an improper one).
    control::Mat3 sensor_to_body = control::Mat3::Identity();
    // Identical fresh frames (all six axes) in a row that mean "stuck": PX4's
    // DataValidator figure, 100 (62.5 ms at 1600 Hz). 0 disables the check.
    int stuck_frames = 100;
    // Consecutive frames with any axis at the rail (raw >= 32767 or <= -32767)
    // that mean "saturated". Several, not one: a single vibration spike that
    // clips is not worth a re-initialisation (the IMU is gone for ~200 ms);
    // 8 frames is 5 ms of continuous clipping at 1600 Hz.
    int saturation_frames = 8;
    // The least time between the starts of two start-up attempts: a chip that
    // keeps failing costs a bounded bus load and log rate.
    hal::Nanoseconds retry_period = 500'000'000;
    // How often read() also checks CHIP_ID, ERR_REG and PMU_STATUS (one extra
    // 5-byte transfer): 100 ms.
    hal::Nanoseconds health_period = 100'000'000;
    // The data-sheet's waits, with the margins mature drivers use (B1):
    hal::Nanoseconds power_up_wait = 10'000'000;  // <= 10 ms, ArduPilot 10 ms
    // Soft reset: Bosch and Linux wait 1 ms; ArduPilot 100 ms, having seen
    // ~1 % failed starts with less. Start-up is not time-critical, so 100 ms.
    hal::Nanoseconds soft_reset_wait = 100'000'000;
    hal::Nanoseconds accel_start_wait = 4'000'000;  // >= 3.8 ms (ArduPilot 4 ms)
    hal::Nanoseconds gyro_start_wait = 81'000'000;  // >= 80 ms (ArduPilot, Bosch 81 ms)
    // Between register writes while the sensors are suspended: 450 us (Linux,
    // "datasheet page 93"); 500 us with margin.
    hal::Nanoseconds suspended_write_gap = 500'000;
};

// nullptr when the config is usable, else why not.
const char* checkBmi160Config(const Bmi160Config& config) noexcept;

class Bmi160 final : public hal::Imu {
  public:
    // Frames per read(): one FIFO_DATA burst of 1 + 12 k bytes within
    // SpiDevice::kMaxTransfer (128): k = 10, 6.25 ms of data at 1600 Hz. More
    // pending than that (a tick that came very late, or a FIFO overflow) is
    // flushed and counted: data that old is of no use to a 1 kHz loop.
    static constexpr int kMaxFramesPerRead =
        static_cast<int>((hal::SpiDevice::kMaxTransfer - 1) / bmi160::kFrameBytes);
    // Reads in a row with a failed transfer that make a bus error (3 ms at
    // 1 kHz, inside timeouts.imu's 10 ms): one transient failure costs a
    // sample, not a re-initialisation.
    static constexpr int kReadFailuresToFault = 3;
    static constexpr hal::Nanoseconds kNever = std::numeric_limits<hal::Nanoseconds>::max();
    // While running, how often service() wants a call to notice a read fault.
    static constexpr hal::Nanoseconds kRunningPoll = 10'000'000;

    enum class Phase : std::uint8_t {
        kStarting = 0,     // service() owns the bus: start-up steps, waits, retries
        kRunning = 1,      // read() owns the bus
        kNeedsReinit = 2,  // read() found a fault and handed the bus back
    };

    struct Counters {
        std::uint64_t samples = 0;          // read() returned true
        std::uint64_t frames = 0;           // FIFO frames read and used
        std::uint64_t fifo_flushes = 0;     // too many frames pending: flushed
        std::uint64_t fifo_overreads = 0;   // frames of 0x80 (FIFO over-read) skipped
        std::uint64_t bus_errors = 0;       // transfers that failed
        std::uint64_t init_attempts = 0;    // start-up attempts begun
        std::uint64_t inits_completed = 0;  // reached kRunning
        std::uint64_t health_checks = 0;    // periodic CHIP_ID/ERR_REG/PMU reads
    };

    // The config must pass checkBmi160Config() (and so isProperAxisMapping):
    // with a bad one the driver never starts (fault() stays kStarting) and
    // configError() says why.
    Bmi160(hal::SpiDevice& spi, const hal::Clock& clock, const Bmi160Config& config) noexcept;

    // Background caller. Advances the start-up by at most one register access
    // or wait check when now >= nextServiceTime(); otherwise returns at once.
    // In kRunning it only looks at the phase.
    void service(hal::Nanoseconds now) noexcept;
    // When service() next has work (kNever with a bad config). Service thread only.
    hal::Nanoseconds nextServiceTime() const noexcept { return next_service_; }

    // 1 kHz caller: false (and no bus access) unless kRunning; else the mean
    // of the new FIFO frames, in the body frame, stamped with clock.now()
    // (the mean of frames 1/1600 s apart lags the newest by up to ~0.3 ms).
    bool read(hal::ImuSample& sample) noexcept override;
    hal::ImuFault fault() const noexcept override { return fault_.load(std::memory_order_acquire); }

    Phase phase() const noexcept { return phase_.load(std::memory_order_acquire); }
    Counters counters() const noexcept;
    const char* configError() const noexcept { return config_error_; }

  private:
    enum class Step : std::uint8_t {
        kPowerUp,
        kDummyRead,
        kSoftReset,
        kDummyReadAfterReset,
        kChipId,
        kWriteConfig,   // one register of the table
        kVerifyConfig,  // read it back
        kFlushFifo,
        kAccNormal,
        kGyrNormal,
        kPmuCheck,
        kErrCheck,
        kFinalFlush,
    };

    // Service side.
    void step(hal::Nanoseconds now) noexcept;
    void failInit(hal::ImuFault fault, hal::Nanoseconds now) noexcept;
    void beginAttempt(hal::Nanoseconds now) noexcept;
    bool readRegister(std::uint8_t reg, std::uint8_t& value) noexcept;
    bool writeRegister(std::uint8_t reg, std::uint8_t value) noexcept;
    bool transfer(int length) noexcept;
    // Read side.
    void failRead(hal::ImuFault fault, hal::Nanoseconds now) noexcept;
    bool readTransferFailed(hal::Nanoseconds now) noexcept;
    bool healthCheck(hal::Nanoseconds now) noexcept;
    static void bump(std::atomic<std::uint64_t>& counter) noexcept {
        counter.store(counter.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    }

    struct RegisterValue {
        std::uint8_t reg;
        std::uint8_t value;
    };
    static constexpr int kConfigRegisters = 5;

    hal::SpiDevice& spi_;
    const hal::Clock& clock_;
    Bmi160Config config_;
    const char* config_error_ = nullptr;
    double accel_scale_ = 0.0;
    double gyro_scale_ = 0.0;
    RegisterValue config_table_[kConfigRegisters]{};

    std::atomic<Phase> phase_{Phase::kStarting};
    std::atomic<hal::ImuFault> fault_{hal::ImuFault::kStarting};

    // Owned by service() (phase != kRunning).
    Step step_ = Step::kPowerUp;
    int config_index_ = 0;
    hal::Nanoseconds next_service_ = 0;
    hal::Nanoseconds attempt_start_ = 0;
    bool attempted_ = false;
    bool first_call_ = true;

    // Written by read() before it stores kNeedsReinit, read by service() after.
    hal::Nanoseconds read_fault_time_ = 0;

    // Owned by read() (phase == kRunning); set up by service() before kRunning.
    hal::Nanoseconds next_health_ = 0;
    int stuck_run_ = 0;
    int saturation_run_ = 0;
    int read_transfer_failures_ = 0;  // reads in a row with a failed transfer
    bool have_last_frame_ = false;
    std::uint8_t last_frame_[bmi160::kFrameBytes]{};

    // Shared transfer buffers: used by whichever side owns the bus.
    std::uint8_t tx_[hal::SpiDevice::kMaxTransfer]{};
    std::uint8_t rx_[hal::SpiDevice::kMaxTransfer]{};

    struct AtomicCounters {
        std::atomic<std::uint64_t> samples{0}, frames{0}, fifo_flushes{0}, fifo_overreads{0},
            bus_errors{0}, init_attempts{0}, inits_completed{0}, health_checks{0};
    };
    AtomicCounters counters_;
};

}  // namespace rigidlift::drivers
