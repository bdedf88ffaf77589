#include "firmware/runtime/role_logs.hpp"

#include <cerrno>
#include <cstring>

#include "base/latest_value.hpp"
#include "base/rates.hpp"
#include "base/spsc_ring.hpp"
#include "firmware/record/csv_writer.hpp"
#include "firmware/record/flight_record.hpp"

namespace rigidlift::firmware::runtime {
namespace {

constexpr std::uint64_t kStatusEveryTicks = 100;  // the console's status at 10 Hz

bool openCsv(const std::string& dir, const char* name, std::unique_ptr<CsvWriter>& out,
             std::string& error) {
    const std::string path = dir + "/" + name;
    out = std::make_unique<CsvWriter>(path);
    if (!out->ok()) {
        error = path + ": cannot open for writing: " + std::strerror(errno);
        return false;
    }
    return true;
}

bool flushCsv(const std::unique_ptr<CsvWriter>& log) noexcept {
    return log == nullptr || log->flush();
}

bool closeCsv(const std::unique_ptr<CsvWriter>& log) noexcept {
    return log == nullptr || log->close();
}

template <class Ring, class Row>
void push(Ring& ring, const Row& row, std::atomic<std::uint64_t>& dropped) noexcept {
    if (!ring.push(row)) dropped.fetch_add(1, std::memory_order_relaxed);
}

// The leader: flight.csv at 100 Hz (after slot 0, the mode and position loop),
// attitude.csv every control.attitude_log_every ticks, the console's status.
class LeaderLogs final : public RoleLogs {
  public:
    LeaderLogs(LeaderCore& leader, const BoardConfig& config, std::atomic<std::uint64_t>& dropped)
        : leader_(leader), config_(config), dropped_(dropped) {}

    bool open(const std::string& dir, std::string& error) override {
        if (!openCsv(dir, "flight.csv", flight_log_, error) ||
            !openCsv(dir, "attitude.csv", attitude_log_, error))
            return false;
        writeFlightHeader(*flight_log_, config_, true);
        writeAttitudeHeader(*attitude_log_);
        return true;
    }

    void beforeTick(const TickTiming& t) noexcept override {
        link::LoopTiming timing;
        timing.deadline_misses = static_cast<std::uint32_t>(t.timer->deadlineMisses());
        timing.max_lateness = t.timer->lateness().max();
        leader_.setLoopTiming(timing);
    }

    void afterTick(const TickTiming& t) noexcept override {
        if (t.tick % leader_.tunables().attitude_log_every == 0)
            push(attitude_, leaderAttitudeRecord(leader_, t.start, t.boot), dropped_);
        if (t.tick % kStatusEveryTicks == 0) publishStatus(t);
        if (base::inSlowSlot(t.tick, 0)) {
            FlightRecord r = leaderFlightRecord(leader_, config_, t.start, t.boot);
            r.lateness_max = t.lateness_window_max;
            r.deadline_misses = t.timer->deadlineMisses();
            r.tick_max = t.tick_window_max;
            push(flight_, r, dropped_);
        }
    }

    ServiceStatus serviceStatus() const noexcept override {
        const Mode mode = leader_.status().mode;
        ServiceStatus s;
        s.valid = true;
        s.mode = modeName(mode);
        s.armed = motorsEnabled(mode);
        s.airborne = airborneMode(mode);
        return s;
    }

    tuning::StatusSnapshot latestStatus() noexcept override { return status_.latest(); }

    void drain(bool writing) noexcept override {
        FlightRecord f;
        while (flight_.pop(f)) {
            if (flight_log_ && writing) writeFlightRow(*flight_log_, f, true);
        }
        AttitudeRecord a;
        while (attitude_.pop(a)) {
            if (attitude_log_ && writing) writeAttitudeRow(*attitude_log_, a);
        }
    }
    bool flush() noexcept override {
        const bool flight = flushCsv(flight_log_);
        return flushCsv(attitude_log_) && flight;
    }
    bool close() noexcept override {
        const bool flight = closeCsv(flight_log_);
        return closeCsv(attitude_log_) && flight;
    }

  private:
    void publishStatus(const TickTiming& t) noexcept {
        tuning::StatusSnapshot status = tuning::snapshotOf(leader_);
        const hal::linux_board::LatenessHistogram& h = t.timer->lateness();
        status.timing.measured = true;
        status.timing.deadline_misses = t.timer->deadlineMisses();
        status.timing.lateness_p50 = h.quantileUpperBound(0.5);
        status.timing.lateness_p99 = h.quantileUpperBound(0.99);
        status.timing.lateness_p999 = h.quantileUpperBound(0.999);
        status.timing.lateness_max = h.max();
        status.timing.tick_max = t.tick_max;
        status_.publish(status);
    }

    LeaderCore& leader_;
    const BoardConfig& config_;
    std::atomic<std::uint64_t>& dropped_;
    base::SpscRing<FlightRecord, 256> flight_;       // 2.5 s at 100 Hz
    base::SpscRing<AttitudeRecord, 4096> attitude_;  // 4 s at 1 kHz
    base::LatestValue<tuning::StatusSnapshot> status_;
    std::unique_ptr<CsvWriter> flight_log_;
    std::unique_ptr<CsvWriter> attitude_log_;
};

// A follower: follower.csv at 100 Hz (after slot 0).
class FollowerLogs final : public RoleLogs {
  public:
    FollowerLogs(const FollowerCore& follower, std::atomic<std::uint64_t>& dropped)
        : follower_(follower), dropped_(dropped) {}

    bool open(const std::string& dir, std::string& error) override {
        if (!openCsv(dir, "follower.csv", log_, error)) return false;
        writeFollowerHeader(*log_);
        return true;
    }

    void beforeTick(const TickTiming&) noexcept override {}

    void afterTick(const TickTiming& t) noexcept override {
        if (!base::inSlowSlot(t.tick, 0)) return;
        FollowerRecord r = followerRecord(follower_, t.start, t.boot);
        r.lateness_max = t.lateness_window_max;
        push(rows_, r, dropped_);
    }

    // Its own state (idle, following, command_loss, ...); armed while its
    // motors run, airborne while it follows a leader in the air or ramps its
    // thrust down after losing it.
    ServiceStatus serviceStatus() const noexcept override {
        const FollowerStatus& f = follower_.status();
        ServiceStatus s;
        s.valid = true;
        s.mode = followerStateName(f.state);
        s.armed = f.motors_enabled;
        s.airborne = (f.state == FollowerState::kFollowing &&
                      airborneMode(follower_.lastCommand().leader_mode)) ||
                     f.state == FollowerState::kCommandLoss;
        return s;
    }

    tuning::StatusSnapshot latestStatus() noexcept override { return {}; }

    void drain(bool writing) noexcept override {
        FollowerRecord r;
        while (rows_.pop(r)) {
            if (log_ && writing) writeFollowerRow(*log_, r);
        }
    }
    bool flush() noexcept override { return flushCsv(log_); }
    bool close() noexcept override { return closeCsv(log_); }

  private:
    const FollowerCore& follower_;
    std::atomic<std::uint64_t>& dropped_;
    base::SpscRing<FollowerRecord, 256> rows_;  // 2.5 s at 100 Hz
    std::unique_ptr<CsvWriter> log_;
};

}  // namespace

std::unique_ptr<RoleLogs> makeRoleLogs(Vehicle& vehicle, const BoardConfig& config,
                                       std::atomic<std::uint64_t>& dropped) {
    if (LeaderCore* leader = vehicle.leaderMutable(); leader != nullptr)
        return std::make_unique<LeaderLogs>(*leader, config, dropped);
    return std::make_unique<FollowerLogs>(*vehicle.follower(), dropped);
}

}  // namespace rigidlift::firmware::runtime
