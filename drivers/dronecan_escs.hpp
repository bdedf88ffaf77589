// The quadrotor's four ESCs on DroneCAN, through any hal::CanBus (SocketCAN on
// the board, the simulated bus of ESC models in SIL).
//
// Every write() (once per 1 kHz tick) sends, in this order:
//  - esc.RawCommand (1030) with the four commands in ESC index order:
//    cmd[esc_index[k]] = round(8191 * c_k), c_k clamped to [0, 1]; zeros when
//    disarmed;
//  - safety.ArmingStatus (1100), 255 armed / 0 disarmed, at once on every
//    change and otherwise every arming_status_period (10 Hz by default): the
//    change makes a disarm take effect in the same tick; the steady repeat
//    lets an ESC that rebooted or joined late (and ignores throttle until it
//    has seen 255, as AM32 does) learn the state, and re-asserts 0 after a
//    lost frame, at 10 frames/s, 1 % of the RawCommand traffic;
//  - protocol.NodeStatus (341) every node_status_period (1 s) with uptime,
//    health (OK, or ERROR while health() reports a fault), mode OPERATIONAL;
//  then it drains up to hal::CanBus::kMaxFramesPerTick received frames, whose
//  esc.Status transfers (reassembled and checked by dronecan::Receiver) fill
//  the telemetry of the rotor whose ESC index they carry.
//
// health(), in this order of precedence:
//  - kBusOff (rotor -1) while the bus reports bus-off;
//  - kMissing: no esc.Status from that ESC within status_timeout, including
//    before its first Status (so on the ground the core refuses to arm until
//    every ESC has reported);
//  - kErrorCount: the ESC's error_count rose on at least error_rises of its
//    Statuses within error_window (debounce: one isolated rise, a single
//    glitch, is not a fault; a count that keeps rising is); it clears once
//    error_window passes with fewer rises;
//  - kRpmMismatch: only while armed, the rotor's command >= rpm_check_min_command
//    and rpm_per_command > 0: |rpm| differs from rpm_per_command * c by more
//    than rpm_tolerance of it (a fraction: a duty-command ESC's speed follows
//    the battery, whose sag from 16.8 to 14 V on 4S is 17 %) continuously for
//    longer than rpm_grace (the spin-up after a command step is not a fault).
// The first rotor (0..3) with a fault is reported.
//
// No heap, locks, exceptions or blocking calls after construction.
#pragma once

#include <array>
#include <cstdint>

#include "drivers/dronecan/transport.hpp"
#include "hal/can_bus.hpp"
#include "hal/clock.hpp"
#include "hal/motors.hpp"

namespace rigidlift::drivers {

struct DroneCanEscConfig {
    int node_id = 1;                             // the firmware's own node id, 1..127
    std::array<int, 4> esc_index{0, 1, 2, 3};    // mixer rotor k is ESC index esc_index[k]
    int priority = dronecan::kPriorityHigh - 1;  // RawCommand and ArmingStatus (ArduPilot's 7)
    int node_status_priority = dronecan::kPriorityLow;
    hal::Nanoseconds status_timeout = 200 * base::kNanosecondsPerMillisecond;
    double rpm_per_command = 0.0;  // rpm at command 1.0; 0 disables the rpm check
    double rpm_tolerance = 0.3;    // fraction of the expected rpm
    double rpm_check_min_command = 0.15;
    hal::Nanoseconds rpm_grace = 500 * base::kNanosecondsPerMillisecond;
    int error_rises = 2;  // 1..kMaxErrorRises
    hal::Nanoseconds error_window = base::kNanosecondsPerSecond;
    hal::Nanoseconds node_status_period = base::kNanosecondsPerSecond;
    hal::Nanoseconds arming_status_period = 100 * base::kNanosecondsPerMillisecond;
};

// False and `why` set when the config cannot work (node id, a non-permutation
// of the ESC indices, priorities, periods).
bool checkDroneCanEscConfig(const DroneCanEscConfig& config, const char*& why) noexcept;

struct EscTelemetry {
    bool seen = false;  // any esc.Status received
    std::uint32_t error_count = 0;
    float voltage = 0.0f;      // V
    float current = 0.0f;      // A
    float temperature = 0.0f;  // K
    std::int32_t rpm = 0;
    std::uint8_t power_rating_pct = 0;
    int node_id = 0;            // who sent it
    hal::Nanoseconds age = -1;  // since the last Status, -1 before the first
};

struct DroneCanEscCounters {
    std::uint64_t raw_commands = 0;
    std::uint64_t arming_statuses = 0;
    std::uint64_t node_statuses = 0;
    std::uint64_t send_failures = 0;
    std::uint64_t frames_received = 0;
    std::uint64_t esc_statuses = 0;
    std::uint64_t bad_status = 0;        // wrong length, or an ESC index not in the table
    std::uint64_t other_transfers = 0;   // NodeStatus from the ESCs, ...
    std::uint64_t drain_limit_hits = 0;  // ticks that read kMaxFramesPerTick frames
};

class DroneCanEscs final : public hal::Motors {
  public:
    static constexpr int kMaxErrorRises = 8;

    // The config must pass checkDroneCanEscConfig (a bad one is clamped).
    DroneCanEscs(hal::CanBus& bus, const hal::Clock& clock, const DroneCanEscConfig& config);

    void write(const hal::RotorCommands& commands, bool armed) noexcept override;
    hal::EscHealth health() const noexcept override { return health_; }

    // Zero commands, then ArmingStatus 0, at once (whatever the periods say).
    // True when both went onto the bus (false: a full transmit queue or bus
    // off; call it again: the board runtime does, on its way out).
    bool stop() noexcept;

    EscTelemetry telemetry(int rotor) const noexcept;
    const DroneCanEscCounters& counters() const noexcept { return counters_; }
    const dronecan::ReceiverCounters& receiverCounters() const noexcept {
        return receiver_.counters();
    }
    const std::array<int, 4>& lastRawCommand() const noexcept { return last_raw_; }

  private:
    struct EscState {
        EscTelemetry telemetry;
        hal::Nanoseconds last_status = 0;
        std::array<hal::Nanoseconds, kMaxErrorRises> rises{};  // ring of rise times
        int rise_count = 0;                                    // total rises
        hal::Nanoseconds mismatch_since = -1;
    };

    bool sendTransfer(int data_type_id, std::uint64_t signature, int priority,
                      const std::uint8_t* payload, std::size_t size, int& transfer_id) noexcept;
    bool sendRawCommand(const hal::RotorCommands& commands, bool armed) noexcept;
    bool sendArming(bool armed, hal::Nanoseconds now) noexcept;
    void sendNodeStatus(hal::Nanoseconds now) noexcept;
    void drain(hal::Nanoseconds now) noexcept;
    void onStatus(const dronecan::Transfer& transfer, hal::Nanoseconds now) noexcept;
    void evaluate(const hal::RotorCommands& commands, bool armed, hal::Nanoseconds now) noexcept;

    hal::CanBus& bus_;
    const hal::Clock& clock_;
    DroneCanEscConfig config_;
    dronecan::Receiver receiver_;
    std::array<int, 32> rotor_of_index_{};  // ESC index -> rotor, -1 when none
    std::array<EscState, 4> escs_{};
    std::array<int, 4> last_raw_{};
    hal::EscHealth health_{};
    DroneCanEscCounters counters_{};
    hal::Nanoseconds start_;
    hal::Nanoseconds last_arming_ = 0;
    hal::Nanoseconds last_node_status_ = 0;
    bool arming_sent_ = false;  // any ArmingStatus sent yet
    bool node_status_sent_ = false;
    bool armed_sent_ = false;  // the last ArmingStatus said armed
    int tid_raw_ = 0;
    int tid_arming_ = 0;
    int tid_node_ = 0;
};

}  // namespace rigidlift::drivers
