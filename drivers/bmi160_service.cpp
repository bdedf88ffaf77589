// The BMI160 driver's service side (drivers/bmi160.hpp): the start-up
// sequence (soft reset, chip id, power modes, range and rate registers, FIFO
// set-up, with the datasheet's waits) and its retries, run by the device
// thread at normal priority, never by the 1 kHz thread. The read side, which
// the 1 kHz thread calls, is bmi160.cpp.
#include "drivers/bmi160.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace rigidlift::drivers {

using hal::ImuFault;
using hal::Nanoseconds;

// ------------------------------------------------------------ service side

void Bmi160::service(Nanoseconds now) noexcept {
    if (config_error_ != nullptr) return;
    const Phase phase = phase_.load(std::memory_order_acquire);
    if (phase == Phase::kRunning) {
        next_service_ = now + kRunningPoll;
        return;
    }
    if (phase == Phase::kNeedsReinit) {
        // read() has handed the bus back: start again from the dummy read,
        // no sooner than retry_period after the previous attempt began.
        phase_.store(Phase::kStarting, std::memory_order_relaxed);
        step_ = Step::kDummyRead;
        next_service_ = std::max(read_fault_time_, attempt_start_ + config_.retry_period);
    }
    if (first_call_) {
        first_call_ = false;
        next_service_ = now + config_.power_up_wait;
        step_ = Step::kPowerUp;
        return;
    }
    if (now < next_service_) return;
    step(now);
}

void Bmi160::beginAttempt(Nanoseconds now) noexcept {
    attempt_start_ = now;
    attempted_ = true;
    bump(counters_.init_attempts);
}

void Bmi160::failInit(ImuFault fault, Nanoseconds now) noexcept {
    fault_.store(fault, std::memory_order_release);
    step_ = Step::kDummyRead;
    next_service_ = std::max(now, attempt_start_ + config_.retry_period);
}

void Bmi160::step(Nanoseconds now) noexcept {
    std::uint8_t value = 0;
    switch (step_) {
        case Step::kPowerUp:  // the wait is over
            step_ = Step::kDummyRead;
            next_service_ = now;
            return;
        case Step::kDummyRead:
            // The rising edge of CSB after this read switches the chip to SPI
            // (it starts in I2C mode); the value read is meaningless.
            beginAttempt(now);
            if (!readRegister(bmi160::kSpiDummy, value)) return failInit(ImuFault::kBusError, now);
            step_ = Step::kSoftReset;
            next_service_ = now;
            return;
        case Step::kSoftReset:
            if (!writeRegister(bmi160::kCmd, bmi160::kCmdSoftReset))
                return failInit(ImuFault::kBusError, now);
            step_ = Step::kDummyReadAfterReset;
            next_service_ = now + config_.soft_reset_wait;
            return;
        case Step::kDummyReadAfterReset:
            // The reset returned the interface to I2C (pitfall 9): switch again.
            if (!readRegister(bmi160::kSpiDummy, value)) return failInit(ImuFault::kBusError, now);
            step_ = Step::kChipId;
            next_service_ = now;
            return;
        case Step::kChipId:
            if (!readRegister(bmi160::kChipId, value)) return failInit(ImuFault::kBusError, now);
            if (value != bmi160::kChipIdValue) return failInit(ImuFault::kNotFound, now);
            config_index_ = 0;
            step_ = Step::kWriteConfig;
            next_service_ = now;
            return;
        case Step::kWriteConfig: {
            const RegisterValue& rv = config_table_[config_index_];
            if (!writeRegister(rv.reg, rv.value)) return failInit(ImuFault::kBusError, now);
            step_ = Step::kVerifyConfig;
            next_service_ = now + config_.suspended_write_gap;
            return;
        }
        case Step::kVerifyConfig: {
            const RegisterValue& rv = config_table_[config_index_];
            if (!readRegister(rv.reg, value)) return failInit(ImuFault::kBusError, now);
            // A write that did not land: the bus corrupted it (or no chip).
            if (value != rv.value) return failInit(ImuFault::kBusError, now);
            ++config_index_;
            step_ = config_index_ < kConfigRegisters ? Step::kWriteConfig : Step::kFlushFifo;
            next_service_ = now;
            return;
        }
        case Step::kFlushFifo:
            if (!writeRegister(bmi160::kCmd, bmi160::kCmdFifoFlush))
                return failInit(ImuFault::kBusError, now);
            step_ = Step::kAccNormal;
            next_service_ = now + config_.suspended_write_gap;
            return;
        case Step::kAccNormal:
            if (!writeRegister(bmi160::kCmd, bmi160::kCmdAccNormal))
                return failInit(ImuFault::kBusError, now);
            step_ = Step::kGyrNormal;
            next_service_ = now + config_.accel_start_wait;
            return;
        case Step::kGyrNormal:
            if (!writeRegister(bmi160::kCmd, bmi160::kCmdGyrNormal))
                return failInit(ImuFault::kBusError, now);
            step_ = Step::kPmuCheck;
            next_service_ = now + config_.gyro_start_wait;
            return;
        case Step::kPmuCheck:
            if (!readRegister(bmi160::kPmuStatus, value)) return failInit(ImuFault::kBusError, now);
            // Not both normal: the chip did not take our power commands.
            if ((value & bmi160::kPmuMask) != bmi160::kPmuBothNormal)
                return failInit(ImuFault::kErrorRegister, now);
            step_ = Step::kErrCheck;
            next_service_ = now;
            return;
        case Step::kErrCheck:
            if (!readRegister(bmi160::kErrReg, value)) return failInit(ImuFault::kBusError, now);
            if ((value & bmi160::kErrFaultMask) != 0)
                return failInit(ImuFault::kErrorRegister, now);
            step_ = Step::kFinalFlush;
            next_service_ = now;
            return;
        case Step::kFinalFlush:
            // Drop the frames of the gyro's start-up: the first frame read is
            // one taken with both sensors settled.
            if (!writeRegister(bmi160::kCmd, bmi160::kCmdFifoFlush))
                return failInit(ImuFault::kBusError, now);
            // Set up the read side, then hand the bus over (release).
            next_health_ = now + config_.health_period;
            stuck_run_ = 0;
            saturation_run_ = 0;
            have_last_frame_ = false;
            bump(counters_.inits_completed);
            fault_.store(ImuFault::kNone, std::memory_order_release);
            phase_.store(Phase::kRunning, std::memory_order_release);
            next_service_ = now + kRunningPoll;
            return;
    }
}

}  // namespace rigidlift::drivers
