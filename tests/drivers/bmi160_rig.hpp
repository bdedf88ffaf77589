// A BMI160 driver on its register model on a manual clock, with a recording
// SPI wrapper between them (the bytes on the bus, as a logic analyser sees
// them). Shared by the BMI160 tests.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>

#include "drivers/bmi160.hpp"
#include "hal/host/bmi160_model.hpp"
#include "hal/host/device_truth.hpp"
#include "hal/host/lockstep_clock.hpp"

namespace rigidlift::test {

inline constexpr hal::Nanoseconds kUs = 1'000;
inline constexpr hal::Nanoseconds kMs = 1'000'000;

// A small board IMU's noise (only used where identical frames would
// otherwise look stuck): gyro 1e-4 rad/s/sqrt(Hz), sigma 4e-3 rad/s at
// 1600 Hz, ~4 LSB; accel 2e-3 m/s^2/sqrt(Hz), sigma 0.08 m/s^2, ~17 LSB at 16 g.
inline hal::host::Bmi160ModelParams noisyModel(std::uint64_t seed) {
    hal::host::Bmi160ModelParams p;
    p.gyro_noise_density = 1e-4;
    p.accel_noise_density = 2e-3;
    p.seed = seed;
    return p;
}

class FixedTruth final : public hal::host::ImuTruthSource {
  public:
    hal::host::ImuTruth truth;
    hal::host::ImuTruth imuTruth() const noexcept override { return truth; }
};

// Passes every transfer on and keeps the first kKeep of them (length and up to
// 4 bytes each way), plus a count of all.
class RecordingSpi final : public hal::SpiDevice {
  public:
    struct Record {
        std::size_t length = 0;
        std::uint8_t tx[4]{};
        std::uint8_t rx[4]{};
        bool ok = false;
    };
    static constexpr int kKeep = 64;

    explicit RecordingSpi(hal::SpiDevice& inner) : inner_(inner) {}
    bool transfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) noexcept override {
        const bool ok = inner_.transfer(tx, rx);
        if (recording && kept < kKeep) {
            Record& r = records[kept++];
            r.length = tx.size();
            const std::size_t n = std::min<std::size_t>(4, tx.size());
            std::memcpy(r.tx, tx.data(), n);
            std::memcpy(r.rx, rx.data(), n);
            r.ok = ok;
        }
        ++count;
        return ok;
    }

    Record records[kKeep];
    int kept = 0;
    long count = 0;
    bool recording = true;

  private:
    hal::SpiDevice& inner_;
};

struct Rig {
    FixedTruth truth;
    hal::host::LockstepClock clock{0};
    hal::host::Bmi160Model model;
    RecordingSpi spi{model};
    drivers::Bmi160 imu;

    explicit Rig(const drivers::Bmi160Config& config = {},
                 const hal::host::Bmi160ModelParams& params = {})
        : model(truth, clock, params), imu(spi, clock, config) {}

    // The background caller at its best: advance the clock to the driver's
    // next service time (no further than `until`) and call service() once.
    // Returns false when `until` is reached first.
    bool serviceStep(hal::Nanoseconds until) {
        const hal::Nanoseconds next = std::max(clock.now(), imu.nextServiceTime());
        if (next > until) {
            clock.advance(until - clock.now());
            return false;
        }
        clock.advance(next - clock.now());
        imu.service(clock.now());
        return true;
    }
    // Service until the driver runs; the time it started running, or -1.
    hal::Nanoseconds startUp(hal::Nanoseconds limit = 2'000 * kMs) {
        while (imu.phase() != drivers::Bmi160::Phase::kRunning)
            if (!serviceStep(limit)) return -1;
        return clock.now();
    }
    // A flight's worth of ticks: every 1 ms, service() once, then read().
    // Returns how many reads gave a sample.
    int ticks(int n, hal::ImuSample* last = nullptr) {
        int samples = 0;
        for (int k = 0; k < n; ++k) {
            clock.advance(kMs);
            imu.service(clock.now());
            hal::ImuSample s;
            if (imu.read(s)) {
                ++samples;
                if (last != nullptr) *last = s;
            }
        }
        return samples;
    }
};

}  // namespace rigidlift::test
