// The lockstep simulator: every vehicle's real firmware (Vehicle) flies in the
// host world on one simulated clock, deterministically for a seed and as fast
// as the machine allows. Each 1 ms step, in this order:
//   1. scenario events and disturbances due now
//   2. the world integrates 1 ms, the clock advances 1 ms
//   3. motion capture samples the world; the ground station streams
//   4. every vehicle's firmware runs one 1 kHz tick (its IMU read, links, motors)
//      through the real drivers, then its devices' after-tick work: the
//      BMI160 start-up step when due, the CAN bus to the ESC models
//      (firmware/sil/bus_devices.hpp), which set the world's rotors
//   5. every 10 ms a log row
// Each vehicle and the ground station sees its own clock (the simulated time
// plus an offset), because boards' clocks are never synchronised.
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "control/trajectory.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/ground/ground_station.hpp"
#include "firmware/record/csv_writer.hpp"
#include "firmware/record/flight_record.hpp"
#include "firmware/scenario/scenario_operator.hpp"
#include "firmware/shutdown.hpp"
#include "firmware/sil/flight_score.hpp"
#include "firmware/sil/scenario.hpp"
#include "firmware/sil/sim_console.hpp"
#include "firmware/sil/sim_world.hpp"
#include "firmware/vehicle.hpp"
#include "hal/host/lockstep_clock.hpp"
#include "hal/host/offset_clock.hpp"
#include "hal/host/sim_devices.hpp"
#include "hal/host/world.hpp"

namespace rigidlift::firmware::sil {

// The columns of log.csv, in order (the live SIL's merge writes the same).
std::vector<std::string> logColumns(const BoardConfig& board);

class LockstepSim {
  public:
    // `follower_board`, when set, is the team file the followers boot from
    // (tests: a follower flashed with another team file must keep the team on
    // the ground); it must describe the same vehicles.
    LockstepSim(const BoardConfig& board, const Scenario& scenario, std::uint64_t seed,
                const BoardConfig* follower_board = nullptr);
    ~LockstepSim();

    // Runs to the scenario's end or a crash; writes log rows when `log` is set.
    SimSummary run(CsvWriter* log);

    // Step-wise access, for tests.
    void step() noexcept;
    // A stop request to vehicle `index`, as its process would get a SIGTERM:
    // the board runtime's shutdown sequence (firmware/shutdown.hpp) runs in
    // its tick; once it says done, the vehicle stops ticking, motors off.
    void requestStop(int index) noexcept { ++stop_requests_[index]; }
    bool exited(int index) const noexcept { return exited_[index]; }
    // Vehicle `index`'s firmware hangs (a stuck process, a kernel panic): it
    // stops ticking and writes nothing more, while its ESCs run on and do
    // whatever their command timeout says ([sim] esc_hold_on_timeout).
    void hang(int index) noexcept { hung_[index] = true; }
    // The shutdown events of vehicle `index` so far, in order (at most 16).
    const std::vector<ShutdownEvent>& shutdownEvents(int index) const noexcept {
        return shutdown_events_[index];
    }
    double time() const noexcept;
    const hal::host::World& world() const noexcept { return *world_; }
    VehicleBusDevices& devices(int index) noexcept { return *devices_.devices[index]; }
    // Every frame on vehicle i's CAN bus to DIR/can-ID.log (candump -l, as
    // can-utils and python-can read it; times are log.csv's t); false and
    // `error` when a file cannot be opened. Call before run(); closeBusLogs()
    // flushes and closes them.
    bool logBuses(const std::string& dir, std::string& error);
    bool closeBusLogs();
    // The scenario's [[console]] answers to DIR/console.log and the parameter
    // changes to DIR/params.csv (when it has any); call before run().
    bool logConsole(const std::string& dir, std::string& error);
    // The console fed by the scenario's [[console]] lines; null without any.
    const SimConsole* console() const noexcept { return console_.get(); }
    const Vehicle& vehicle(int index) const noexcept { return *vehicles_[index]; }
    const LeaderCore& leader() const noexcept;
    const GroundStation& groundStation() const noexcept { return *ground_; }
    static void writeHeader(CsvWriter& log, const BoardConfig& board);
    void writeRow(CsvWriter& log) const noexcept;

  private:
    // The world's side of the events (faults, disturbances); the operator's
    // commands come from operator_.
    void applyEvents(double t) noexcept;
    void accumulate() noexcept;

    const BoardConfig& board_;
    const Scenario& scenario_;
    control::Trajectory trajectory_;
    scenario::ScenarioOperator operator_;
    hal::host::LockstepClock clock_;
    std::unique_ptr<hal::host::World> world_;
    std::unique_ptr<hal::host::SimMocap> mocap_;
    std::unique_ptr<SimMocapSource> mocap_source_;
    std::unique_ptr<hal::host::SimLinkPair> ground_link_;
    std::vector<std::unique_ptr<hal::host::SimLinkPair>> follower_links_;  // by follower slot
    std::vector<std::unique_ptr<hal::host::OffsetClock>> clocks_;  // per vehicle, then ground
    SimTeamDevices devices_;
    std::vector<std::unique_ptr<Vehicle>> vehicles_;
    std::unique_ptr<GroundStation> ground_;
    int leader_index_ = 0;
    std::vector<int>
        follower_slot_of_vehicle_;  // team index -> follower link slot, -1 for the leader

    std::vector<ShutdownSequencer> shutdown_;
    std::vector<int> stop_requests_;
    std::vector<bool> exited_;
    std::vector<bool> hung_;
    std::vector<std::vector<ShutdownEvent>> shutdown_events_;  // reserved: no heap in step()
    std::vector<std::FILE*> bus_logs_;
    std::unique_ptr<SimConsole> console_;

    std::int64_t ticks_ = 0;

    FlightScore score_;
};

}  // namespace rigidlift::firmware::sil
