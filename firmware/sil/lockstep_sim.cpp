#include "firmware/sil/lockstep_sim.hpp"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>

#include "base/rates.hpp"
#include "firmware/config/role_params.hpp"
#include "firmware/link_layout.hpp"
#include "firmware/sil/sim_credentials.hpp"

namespace rigidlift::firmware::sil {
namespace {

using control::Vec3;
using hal::Nanoseconds;

constexpr std::size_t kMaxShutdownEvents = 16;

// The simulated channels carry every link message; one that did not fit would
// be refused at send (SimLinkPair::send), silently losing that message type.
static_assert(link::layout::kLargestMessage <= hal::host::SimLinkPair::kDatagramSize);

}  // namespace

LockstepSim::LockstepSim(const BoardConfig& board, const Scenario& scenario, std::uint64_t seed,
                         const BoardConfig* follower_board)
    : board_(board),
      scenario_(scenario),
      trajectory_(scenario::scenarioTrajectory(scenario, board.reference.corner_blend)),
      operator_(scenario),
      score_(scenario) {
    const hal::host::SimParams& p = scenario.sim;
    const int n = board.vehicle_count;
    leader_index_ = board.leader_index;

    world_ = makeWorld(board, scenario, seed);
    mocap_ = makeMocap(*world_, clock_, board, scenario, seed);
    mocap_source_ = std::make_unique<SimMocapSource>(*mocap_, kGroundClockOffset);

    ground_link_ =
        std::make_unique<hal::host::SimLinkPair>(clock_, hal::host::groundLinkParams(p), seed + 13);
    devices_ = makeTeamDevices(*world_, clock_, board, p, seed);
    clocks_ = std::move(devices_.clocks);

    follower_slot_of_vehicle_.assign(n, -1);
    for (int i = 0; i < n; ++i) {
        if (i == leader_index_) continue;
        follower_slot_of_vehicle_[i] = static_cast<int>(follower_links_.size());
        follower_links_.push_back(std::make_unique<hal::host::SimLinkPair>(
            clock_, hal::host::followerLinkParams(p), seed + 200 + i));
    }
    // One throw-away key for the run, every role and the ground station its
    // own session (sim_credentials.hpp: from the seed, for determinism).
    const SimCredentials credentials = seededCredentials(seed);
    for (int i = 0; i < n; ++i) {
        VehicleIo io;
        io.clock = clocks_[i].get();
        io.imu = &devices_.devices[i]->imu();
        io.motors = &devices_.devices[i]->motors();
        if (i == leader_index_) {
            io.ground = &ground_link_->b();
            for (std::size_t k = 0; k < follower_links_.size(); ++k)
                io.peers[k] = &follower_links_[k]->a();
        } else {
            io.peers[0] = &follower_links_[follower_slot_of_vehicle_[i]]->b();
        }
        const BoardConfig& own =
            (i != leader_index_ && follower_board != nullptr) ? *follower_board : board;
        VehicleParams params = makeVehicleParams(own, board.vehicles[i].id);
        params.leader.team.credentials = credentials.vehicle(i);
        params.follower.team.credentials = credentials.vehicle(i);
        vehicles_.push_back(std::make_unique<Vehicle>(params, io));
    }
    const hal::host::OffsetClock& ground_clock = *clocks_.back();
    ground_ =
        std::make_unique<GroundStation>(board, trajectory_, ground_link_->a(), ground_clock,
                                        *mocap_source_, ground_clock.now(), credentials.ground());
    const hal::Nanoseconds landing_timeout = hal::toNanoseconds(board.timeouts.shutdown_landing);
    for (int i = 0; i < board.vehicle_count; ++i) {
        shutdown_.emplace_back(landing_timeout);
        shutdown_events_.emplace_back();
        shutdown_events_.back().reserve(kMaxShutdownEvents);
    }
    stop_requests_.assign(board.vehicle_count, 0);
    exited_.assign(board.vehicle_count, false);
    hung_.assign(board.vehicle_count, false);
    if (!scenario.console.empty())
        console_ = std::make_unique<SimConsole>(board, scenario.console,
                                                *vehicles_[leader_index_]->leaderMutable());
    // Section 4: the ground station starts streaming at t = 0 and asks to arm
    // (the operator's first update, in the first step).
}

bool LockstepSim::logConsole(const std::string& dir, std::string& error) {
    return console_ == nullptr || console_->logTo(dir, error);
}

LockstepSim::~LockstepSim() {
    closeBusLogs();
}

bool LockstepSim::logBuses(const std::string& dir, std::string& error) {
    for (int i = 0; i < board_.vehicle_count; ++i) {
        const std::string path = dir + "/can-" + std::to_string(board_.vehicles[i].id) + ".log";
        std::FILE* f = std::fopen(path.c_str(), "w");
        if (f == nullptr) {
            error = path + ": " + std::strerror(errno);
            return false;
        }
        bus_logs_.push_back(f);
        // Each vehicle's bus is its own can0 (the file name says whose),
        // stamped in simulated time: log.csv's t, not the vehicle's own clock.
        devices_.devices[i]->logBusTo(f, "can0", -kVehicleClockOffset * (i + 1));
    }
    return true;
}

bool LockstepSim::closeBusLogs() {
    bool ok = true;
    for (std::size_t i = 0; i < bus_logs_.size(); ++i) {
        ok = devices_.devices[i]->stopLog() && ok;
        ok = std::fclose(bus_logs_[i]) == 0 && ok;
    }
    bus_logs_.clear();
    return ok;
}

double LockstepSim::time() const noexcept {
    return hal::toSeconds(clock_.now());
}

const LeaderCore& LockstepSim::leader() const noexcept {
    return *vehicles_[leader_index_]->leader();
}

void LockstepSim::applyEvents(double t) noexcept {
    // The operator's commands are ScenarioOperator's (in step()), mocap
    // dropouts are scheduled in the mocap model; here the faults with a duration.
    const ActiveFaults f = activeFaults(scenario_, board_, t);
    ground_link_->setDown(f.ground_link_down);
    for (int i = 0; i < board_.vehicle_count; ++i) {
        VehicleBusDevices& d = *devices_.devices[i];
        d.setImuFailed(f.imu_failed[i]);
        d.setImuStuck(f.imu_stuck[i]);
        for (int k = 0; k < hal::kRotorsPerVehicle; ++k) d.setEscSilent(k, f.esc_silent[i][k]);
        if (follower_slot_of_vehicle_[i] >= 0)
            follower_links_[follower_slot_of_vehicle_[i]]->setDown(f.follower_link_down[i]);
    }
    applyRotorFaults(*world_, f);
    applyDisturbances(*world_, scenario_, t);
}

void LockstepSim::step() noexcept {
    const hal::Nanoseconds now = clock_.now();
    applyEvents(hal::toSeconds(now));
    world_->step();
    clock_.advance(base::kTickPeriod);
    mocap_->tick();
    // The simulated operator (the same one rigidlift-gcs --scenario plays)
    // reads the leader's mode directly: the lockstep run has no telemetry lag.
    operator_.update(now, leader().status().mode, [this](link::Command c) { ground_->command(c); });
    ground_->tick();
    if (console_) console_->feed(hal::toSeconds(now));
    for (int i = 0; i < board_.vehicle_count; ++i) {
        VehicleBusDevices& devices = *devices_.devices[i];
        if (exited_[i] || hung_[i]) {
            devices.stepBus();  // the ESCs outlive the firmware's process
            continue;
        }
        ShutdownEvents events;
        const hal::Nanoseconds own_now = clocks_[i]->now();
        exited_[i] = tickVehicle(*vehicles_[i], shutdown_[i], stop_requests_[i], own_now, events);
        std::vector<ShutdownEvent>& log = shutdown_events_[i];
        for (int k = 0; k < events.count && log.size() < kMaxShutdownEvents; ++k)
            log.push_back(events.events[k]);
        // Its process has ended: as the board runtime does on its way out,
        // the last write stops the motors (zeros, then ArmingStatus 0).
        if (exited_[i]) devices.motors().write(hal::RotorCommands{}, false);
        devices.afterTick(own_now);
    }
    if (console_) console_->afterTick();
    ++ticks_;
}

std::vector<std::string> logColumns(const BoardConfig& board) {
    return flightLogColumns(board, false);
}

void LockstepSim::writeHeader(CsvWriter& log, const BoardConfig& board) {
    writeFlightHeader(log, board, false);
}

void LockstepSim::writeRow(CsvWriter& log) const noexcept {
    // The leader's record with the world's truth in the state columns, the
    // planned reference (the setpoints themselves, not the corner blend the
    // ground station streams: what the flight is scored against), and each
    // vehicle's input as its own mixer achieved it.
    const hal::host::World& w = *world_;
    FlightRecord r = leaderFlightRecord(leader(), board_, 0, 0);
    const control::ReferenceSample ref = ground_->plannedReference();
    r.t = time();
    r.position = w.position();
    r.velocity = w.velocity();
    r.attitude = control::rollPitchYawFromRotation(w.rotation());
    r.ref_position = ref.position;
    r.ref_yaw = ref.yaw;
    for (int i = 0; i < board_.vehicle_count; ++i) {
        const Vehicle& v = *vehicles_[i];
        r.u[i] = control::Vec4::Zero();
        r.saturated[i] = false;
        if (const LeaderCore* l = v.leader()) {
            if (motorsEnabled(l->status().mode)) r.u[i] = l->ownMixer().achieved;
            r.saturated[i] = l->status().own_saturated;
        } else if (const FollowerCore* f = v.follower()) {
            if (f->status().motors_enabled) r.u[i] = f->mixer().achieved;
            r.saturated[i] = f->status().saturated;
        }
    }
    writeFlightRow(log, r, false);
}

void LockstepSim::accumulate() noexcept {
    bool any = leader().status().own_saturated;
    for (const auto& v : vehicles_) {
        if (const FollowerCore* f = v->follower()) any = any || f->status().saturated;
    }
    score_.add(time(), world_->position(), ground_->plannedReference().position, world_->tilt(),
               any, leader().status().mode);
}

SimSummary LockstepSim::run(CsvWriter* log) {
    const auto wall_start = std::chrono::steady_clock::now();
    const std::int64_t total_ticks =
        static_cast<std::int64_t>(std::llround(scenario_.duration * 1000.0));
    SimSummary out;
    while (ticks_ < total_ticks) {
        step();
        if (base::inSlowSlot(ticks_, 0)) {
            accumulate();
            if (log != nullptr) writeRow(*log);
        }
        if (world_->crashed()) {
            out.crashed = true;
            out.crash_reason = hal::host::crashReasonName(world_->crashReason());
            break;
        }
        if (score_.diverged()) {
            out.crashed = true;
            out.crash_reason = kDivergedReason;
            break;
        }
    }
    const auto wall_end = std::chrono::steady_clock::now();
    out.completed = !out.crashed;
    out.sim_time_s = time();
    out.wall_time_s = std::chrono::duration<double>(wall_end - wall_start).count();
    score_.finish((world_->position() - ground_->plannedReference().position).cwiseAbs(), out);
    return out;
}

}  // namespace rigidlift::firmware::sil
