// The live SIL's world (`rigidlift-sim --serve`): the host world of the
// lockstep simulator (World, the true team, SimMocap) served in REAL
// time over UDP on loopback to separate processes: every `rigidlift-fw --hal
// host` gets its vehicle's IMU truth and sensor errors (its BMI160 model and
// the driver run in that process) and sends the rotor commands its ESC models
// drive; the
// ground station (`rigidlift-gcs --mocap world`) gets the motion-capture
// frames. The wire is hal/host/world_wire.hpp, the ports the loopback map of
// firmware/config/network_config.hpp (slot 0 ground station, 1 + team index each
// vehicle).
//
// Nothing moves until the ground station's StartFrame: world time 0 is the
// moment it arrives. From then on each 1 ms wake-up steps the world until its
// time equals the real time elapsed since the start (a late wake-up catches
// up, at most kMaxCatchUp steps; beyond that the world slips behind real time
// and the slip is counted). Each world step, in order:
//   1. scenario disturbances and faults due now (imu_fault: the frames say
//      so, and the process's BMI160 model stops answering on its bus)
//   2. every vehicle's latest rotor commands into the world (ESC timeout below)
//   3. the world integrates 1 ms, the world clock advances 1 ms
//   4. every vehicle gets its IMU truth; the ground station any mocap frame
//   5. a world.csv row
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "base/rates.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/record/csv_writer.hpp"
#include "firmware/sil/scenario.hpp"
#include "hal/host/bmi160_model.hpp"
#include "hal/host/lockstep_clock.hpp"
#include "hal/host/sim_devices.hpp"
#include "hal/host/world.hpp"
#include "hal/linux/udp_link.hpp"

namespace rigidlift::firmware::sil {

struct WorldServerStats {
    std::int64_t steps = 0;
    std::int64_t late_steps = 0;  // stepped on a later wake-up than their own millisecond
    std::int64_t slipped_ms = 0;  // dropped by the catch-up cap: world time behind real time
    // Per slot (0 ground station, 1 + i vehicle i).
    std::array<std::int64_t, control::kMaxVehicles + 1> rejected{};  // bad decode or wrong slot
    std::array<std::int64_t, control::kMaxVehicles + 1> accepted{};
    std::array<std::int64_t, control::kMaxVehicles + 1> esc_timeouts{};  // vehicle slots
    // Wake-ups whose drain of the slot stopped at hal::kMaxDatagramsPerTick
    // reads (the rest waited), and the most reads one drain made.
    std::array<std::int64_t, control::kMaxVehicles + 1> drains_at_bound{};
    std::array<int, control::kMaxVehicles + 1> most_reads_per_drain{};
    // World time (s) of the last ESC timeout of each vehicle slot and of the
    // last motor frame before it (-1: none).
    std::array<double, control::kMaxVehicles + 1> esc_timeout_t{};
    std::array<double, control::kMaxVehicles + 1> last_motor_t_before_timeout{};
};

class WorldServer {
  public:
    static constexpr hal::Nanoseconds kStep = base::kTickPeriod;  // the firmware's fast group
    static constexpr int kMaxCatchUp = 50;                        // steps per wake-up
    // A DroneCAN ESC stops its motor when commands stop arriving for this long
    // (its command timeout); the world's ESCs do the same, so a vehicle whose
    // process died or hangs spins down instead of holding its last thrust.
    static constexpr hal::Nanoseconds kEscTimeout = 100'000'000;  // 0.1 s

    // Throws ConfigError for scenario events that real sockets cannot model
    // (follower_link_loss, ground_link_loss) and when a socket cannot be opened.
    WorldServer(const BoardConfig& board, const Scenario& scenario, std::uint64_t seed,
                int world_port);
    ~WorldServer();

    // Runs until world time reaches `end_time_s`, `stop` becomes true or the
    // world crashes; one world.csv row per step when `log` is set (flushed
    // once a second of world time).
    void run(double end_time_s, const std::atomic<bool>& stop, CsvWriter* log);

    static void writeHeader(CsvWriter& log);

    bool started() const noexcept { return started_; }
    double time() const noexcept { return hal::toSeconds(clock_.now()); }
    const hal::host::World& world() const noexcept { return *world_; }
    const WorldServerStats& stats() const noexcept { return stats_; }
    // "N steps (t = X s), L late ..., rejected datagrams per slot ...".
    std::string summaryLine() const;

  private:
    struct Slot {
        std::optional<hal::linux_board::UdpLink> link;
        // Vehicle slots: the latest rotor commands and when they came.
        hal::RotorCommands commands{};
        bool armed = false;
        bool heard = false;
        hal::Nanoseconds last_rx = 0;  // CLOCK_MONOTONIC
        double last_rx_world_t = -1.0;
        bool timed_out = false;
    };

    void drain(hal::Nanoseconds now) noexcept;
    void step(hal::Nanoseconds now) noexcept;
    void applyEvents(double t) noexcept;
    void applyMotors(hal::Nanoseconds now) noexcept;
    void send(int slot, std::span<const std::uint8_t> datagram) noexcept;

    const BoardConfig& board_;
    const Scenario& scenario_;
    int n_ = 0;
    hal::host::LockstepClock clock_;
    std::unique_ptr<hal::host::World> world_;
    std::unique_ptr<hal::host::SimMocap> mocap_;
    // Per vehicle: the IMU's errors as busDeviceSetup draws them for this
    // seed (sent in every ImuFrame), and the scenario's imu_fault now.
    std::vector<hal::host::Bmi160ModelParams> imu_errors_;
    std::vector<bool> imu_failed_;
    std::vector<Slot> slots_;
    bool started_ = false;
    hal::Nanoseconds start_ns_ = 0;  // CLOCK_MONOTONIC of world time 0 (moved on by slips)
    WorldServerStats stats_;
};

}  // namespace rigidlift::firmware::sil
