// A DroneCAN ESC on the simulated bus (hal/host/sim_can_bus): what the driver
// (drivers/dronecan_escs) talks to in SIL. Four per vehicle.
//
// It decodes esc.RawCommand (takes cmd[esc_index]; negative values give 0; a
// command too short for its index is ignored, as AM32 and VESC do) and
// safety.ArmingStatus. With requires_arming (AM32's REQUIRE_ARMING, its
// default), throttle is 0 until ArmingStatus 255 and again after any other
// value. It drives its rotor with RotorSink::setRotor(rotor, cmd / 8191,
// running) on every poll. Command timeout: when no RawCommand came for longer
// than command_timeout, it stops the rotor (AP_Periph, Sapog, VESC), or with
// hold_on_timeout keeps the last throttle (what AM32's code does, on a reading
// of it; protocols.md A6).
//
// It answers with esc.Status every status_period (three frames, CRC seeded
// with the Status signature) and NodeStatus every second. Its rpm follows a
// first-order lag towards rpm_per_command * throttle with time constant
// rpm_time_constant (a motor's spin-up), integrated per poll; the current is
// current_per_command * throttle^1.5 (propeller power ~ speed^3 at constant
// voltage); voltage and temperature are constants of the config.
//
// The DroneCAN wire format here is this file's own (not drivers/'s codec), so
// the driver's tests meet a second implementation of the specification.
#pragma once

#include <cstdint>

#include "hal/clock.hpp"
#include "hal/host/device_truth.hpp"
#include "hal/host/sim_can_bus.hpp"

namespace rigidlift::hal::host {

struct EscModelConfig {
    int node_id = 10;   // 1..127
    int esc_index = 0;  // position in RawCommand.cmd[]
    int rotor = 0;      // the world's rotor it drives
    Nanoseconds status_period = 20 * base::kNanosecondsPerMillisecond;  // 50 Hz
    Nanoseconds node_status_period = base::kNanosecondsPerSecond;
    Nanoseconds command_timeout = 200 * base::kNanosecondsPerMillisecond;
    bool hold_on_timeout = false;
    bool requires_arming = true;
    double rpm_per_command = 20000.0;   // rpm at throttle 1
    double rpm_time_constant = 0.05;    // s
    double voltage = 16.0;              // V
    double current_per_command = 20.0;  // A at throttle 1
    double temperature = 310.0;         // K
    int status_priority = 24;           // LOW, as AM32 sends it
};

enum class EscModelFault : std::uint8_t {
    kNone = 0,
    kSilent,      // sends nothing (and, like a dead ESC, stops its rotor)
    kStuckRpm,    // reports the rpm it had when the fault began
    kErrorCount,  // error_count rises by one every Status
    kCorruptCrc,  // Status frames carry a wrong transfer CRC
};

class EscModel final : public CanNode {
  public:
    // Attaches itself to `bus`.
    EscModel(SimCanBus& bus, RotorSink& rotors, const EscModelConfig& config);

    void onFrame(const CanFrame& frame, Nanoseconds now) noexcept override;
    void poll(Nanoseconds now) noexcept override;

    void setFault(EscModelFault fault) noexcept;
    EscModelFault fault() const noexcept { return fault_; }

    double throttle() const noexcept { return throttle_; }  // what it drives, 0..1
    bool running() const noexcept { return running_; }
    bool armed() const noexcept { return armed_; }
    int lastRawValue() const noexcept { return last_value_; }
    double rpm() const noexcept { return rpm_; }
    std::uint32_t errorCount() const noexcept { return error_count_; }
    std::uint64_t commandsReceived() const noexcept { return commands_; }
    std::uint64_t statusesSent() const noexcept { return statuses_; }
    const EscModelConfig& config() const noexcept { return config_; }

  private:
    void sendStatus() noexcept;
    void sendNodeStatus(Nanoseconds now) noexcept;

    SimCanBus& bus_;
    RotorSink& rotors_;
    EscModelConfig config_;
    EscModelFault fault_ = EscModelFault::kNone;
    bool have_command_ = false;
    Nanoseconds last_command_ = 0;
    int last_value_ = 0;
    bool armed_ = false;
    double throttle_ = 0.0;
    bool running_ = false;
    double rpm_ = 0.0;
    double stuck_rpm_ = 0.0;
    std::uint32_t error_count_ = 0;
    Nanoseconds last_poll_ = -1;
    Nanoseconds next_status_ = 0;
    Nanoseconds next_node_status_ = 0;
    Nanoseconds start_ = -1;
    int tid_status_ = 0;
    int tid_node_ = 0;
    std::uint64_t commands_ = 0;
    std::uint64_t statuses_ = 0;
};

}  // namespace rigidlift::hal::host
