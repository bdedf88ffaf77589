#include "firmware/sil/world_server.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <thread>

#include "base/spsc_ring.hpp"
#include "control/math.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/network_config.hpp"
#include "firmware/sil/sim_world.hpp"
#include "hal/host/world_wire.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/realtime.hpp"

namespace rigidlift::firmware::sil {
namespace {

using control::Vec3;
using hal::Nanoseconds;
namespace wire = hal::host::wire;

Nanoseconds monotonicNow() noexcept {
    return hal::linux_board::MonotonicClock().now();
}

// world.csv rows go through a ring to a normal thread that writes and
// fdatasync()s them, so a slow disk never stalls the 1 kHz stepping.
struct Row {
    Nanoseconds clock_ns = 0;
    double t = 0.0;
    std::array<double, 9> state{};  // x y z vx vy vz roll pitch yaw
    bool crashed = false;
};

// 16 s of rows at 1 kHz.
using RowRing = base::SpscRing<Row, 1 << 14>;

void writeRow(CsvWriter& log, const Row& r) noexcept {
    log.integer(r.clock_ns);
    log.number(r.t);
    for (double v : r.state) log.number(v);
    log.integer(r.crashed ? 1 : 0);
    log.endRow();
}

}  // namespace

WorldServer::WorldServer(const BoardConfig& board, const Scenario& scenario, std::uint64_t seed,
                         int world_port)
    : board_(board), scenario_(scenario), n_(board.vehicle_count) {
    for (const ScenarioEvent& e : scenario.events) {
        if (e.kind == EventKind::kFollowerLinkLoss || e.kind == EventKind::kGroundLinkLoss) {
            throw ConfigError(scenario.file, "event",
                              std::string(eventKindName(e.kind)) +
                                  " at t = " + std::to_string(e.t) +
                                  " s cannot be modelled with real sockets in --serve (the "
                                  "processes' links are real UDP); use the lockstep simulator");
        }
        if (e.kind == EventKind::kImuStuck || e.kind == EventKind::kEscSilent) {
            throw ConfigError(scenario.file, "event",
                              std::string(eventKindName(e.kind)) +
                                  " at t = " + std::to_string(e.t) +
                                  " s is a fault of a bus model inside each rigidlift-fw "
                                  "process, which the world wire does not carry; use the "
                                  "lockstep simulator");
        }
    }
    // The same world as the lockstep run for this seed.
    const hal::host::SimParams& p = scenario.sim;
    world_ = makeWorld(board, scenario, seed);
    mocap_ = makeMocap(*world_, clock_, board, scenario, seed);
    // The sensors themselves run in each firmware process (its bus models);
    // the world draws their errors exactly as the lockstep run does.
    for (int i = 0; i < n_; ++i) imu_errors_.push_back(busDeviceSetup(board, p, seed, i).imu_model);
    imu_failed_.assign(static_cast<std::size_t>(n_), false);

    const LoopbackMap map{"127.0.0.1", world_port};
    slots_.resize(static_cast<std::size_t>(n_) + 1);
    for (int s = 0; s <= n_; ++s) {
        std::string error;
        std::optional<hal::linux_board::UdpLink> link = hal::linux_board::UdpLink::open(
            worldLinkServerEndpoint(map, s), worldLinkClientEndpoint(map, s), error);
        if (!link) {
            throw ConfigError("--port", "slot " + std::to_string(s),
                              "cannot open the world link: " + error);
        }
        slots_[s].link.emplace(std::move(*link));
    }
    stats_.esc_timeout_t.fill(-1.0);
    stats_.last_motor_t_before_timeout.fill(-1.0);
}

WorldServer::~WorldServer() = default;

void WorldServer::writeHeader(CsvWriter& log) {
    for (const char* c :
         {"clock_ns", "t", "x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw", "crashed"}) {
        log.text(c);
    }
    log.endRow();
}

void WorldServer::drain(Nanoseconds now) noexcept {
    std::array<std::uint8_t, wire::kMaxSize> buffer{};
    for (int s = 0; s <= n_; ++s) {
        Slot& slot = slots_[s];
        // At most hal::kMaxDatagramsPerTick reads per slot per wake-up: a
        // flood at one slot's port costs each wake-up a bounded time, and what
        // it leaves waits for the next one (a vehicle sends one frame per ms).
        int reads = 0;
        for (; reads < hal::kMaxDatagramsPerTick; ++reads) {
            const int got = slot.link->receive(buffer);
            if (got == 0) break;
            if (got < 0) {  // larger than any world datagram, or a stranger's
                ++stats_.rejected[s];
                continue;
            }
            const std::span<const std::uint8_t> d(buffer.data(), static_cast<std::size_t>(got));
            bool ok = false;
            if (s == kGroundSlot) {
                wire::StartFrame start;
                ok = wire::decode(d, start) == wire::Status::kOk && start.slot == kGroundSlot;
                if (ok && !started_) {
                    started_ = true;
                    start_ns_ = now;
                }
            } else {
                wire::MotorFrame m;
                ok = wire::decode(d, m) == wire::Status::kOk && m.slot == s;
                if (ok) {
                    slot.commands = m.commands;
                    slot.armed = m.armed;
                    slot.heard = true;
                    slot.last_rx = now;
                    slot.last_rx_world_t = time();
                    slot.timed_out = false;
                }
            }
            ++(ok ? stats_.accepted[s] : stats_.rejected[s]);
        }
        if (reads == hal::kMaxDatagramsPerTick) ++stats_.drains_at_bound[s];
        stats_.most_reads_per_drain[s] = std::max(stats_.most_reads_per_drain[s], reads);
    }
}

void WorldServer::applyEvents(double t) noexcept {
    // IMU faults (the links' are refused in --serve: they are real sockets).
    const ActiveFaults f = activeFaults(scenario_, board_, t);
    for (int i = 0; i < n_; ++i) imu_failed_[i] = f.imu_failed[i];
    applyRotorFaults(*world_, f);
    applyDisturbances(*world_, scenario_, t);
}

void WorldServer::applyMotors(Nanoseconds now) noexcept {
    for (int i = 0; i < n_; ++i) {
        Slot& slot = slots_[1 + i];
        // The ESC's command timeout (kEscTimeout): no commands for more than
        // 0.1 s and the rotors spin down (disarmed), as a DroneCAN ESC does.
        if (slot.heard && !slot.timed_out && now - slot.last_rx > kEscTimeout) {
            slot.timed_out = true;
            ++stats_.esc_timeouts[1 + i];
            stats_.esc_timeout_t[1 + i] = time();
            stats_.last_motor_t_before_timeout[1 + i] = slot.last_rx_world_t;
        }
        const bool armed = slot.heard && !slot.timed_out && slot.armed;
        world_->setRotorCommands(i, slot.commands, armed);
    }
}

void WorldServer::send(int slot, std::span<const std::uint8_t> datagram) noexcept {
    if (!datagram.empty()) slots_[slot].link->send(datagram);
}

void WorldServer::step(Nanoseconds now) noexcept {
    applyEvents(time());
    applyMotors(now);
    world_->step();
    clock_.advance(kStep);
    mocap_->tick();
    std::array<std::uint8_t, wire::kMaxSize> buffer{};
    for (int i = 0; i < n_; ++i) {
        const hal::host::ImuTruth truth = world_->imuTruth(i);
        const hal::host::Bmi160ModelParams& e = imu_errors_[i];
        wire::ImuFrame f;
        f.slot = static_cast<std::uint8_t>(1 + i);
        f.world_time = clock_.now();
        for (int k = 0; k < 3; ++k) {
            f.gyro[k] = truth.gyro[k];
            f.accel[k] = truth.accel[k];
        }
        f.failed = imu_failed_[i];
        f.gyro_bias = e.gyro_bias;
        f.gyro_noise_density = e.gyro_noise_density;
        f.accel_noise_density = e.accel_noise_density;
        f.noise_seed = e.seed;
        send(1 + i, std::span(buffer.data(), wire::encode(f, buffer)));
    }
    hal::host::MocapSample m;
    if (mocap_->read(m)) {
        wire::MocapFrame f;
        f.world_time = m.time;
        for (int k = 0; k < 3; ++k) f.position[k] = m.position[k];
        f.yaw = m.yaw;
        const Vec3 rpy = control::rollPitchYawFromRotation(world_->rotation());
        for (int k = 0; k < 3; ++k) {
            f.true_position[k] = world_->position()(k);
            f.true_velocity[k] = world_->velocity()(k);
            f.true_attitude[k] = rpy(k);
        }
        f.crashed = world_->crashed();
        send(kGroundSlot, std::span(buffer.data(), wire::encode(f, buffer)));
    }
    ++stats_.steps;
}

void WorldServer::run(double end_time_s, const std::atomic<bool>& stop, CsvWriter* log) {
    auto ring_owner = std::make_unique<RowRing>();  // before the loop: no heap in it
    RowRing& ring = *ring_owner;
    std::atomic<bool> writer_done{false};
    std::atomic<std::int64_t> ring_full{0};
    std::thread writer;
    if (log != nullptr) {
        writer = std::thread([&] {
            Row r;
            Nanoseconds last_flush = monotonicNow();
            for (;;) {
                const bool done = writer_done.load(std::memory_order_acquire);
                while (ring.pop(r)) writeRow(*log, r);
                if (done) break;
                if (monotonicNow() - last_flush >= hal::kNanosecondsPerSecond) {
                    log->flush();
                    last_flush = monotonicNow();
                }
                std::this_thread::sleep_for(std::chrono::milliseconds(10));
            }
            log->flush();
        });
    }

    // The world is the vehicles' physics and their IMUs: when it stalls, the
    // firmware sees its IMU go silent (timeouts.imu is 10 ms). So it steps on
    // a SCHED_FIFO thread just below the firmware's own priority (the writer
    // thread, started above, stays at normal priority), on any CPU. Without
    // the privilege this is a warning and the world runs at normal priority.
    hal::linux_board::RealtimeSettings realtime;
    realtime.priority = 79;
    realtime.lock_memory = false;  // a sanitizer build's shadow memory is terabytes
    const std::string warnings = hal::linux_board::prepareRealtimeThread(realtime);
    if (!warnings.empty())
        std::fprintf(stderr, "rigidlift-sim --serve: warning: %s\n", warnings.c_str());

    const Nanoseconds end = hal::toNanoseconds(end_time_s);
    hal::linux_board::PeriodicTimer timer(kStep);
    timer.start();
    while (!stop.load(std::memory_order_relaxed) && clock_.now() < end && !world_->crashed()) {
        timer.wait();
        const Nanoseconds now = monotonicNow();
        drain(now);
        if (!started_) continue;
        // Steps due: world time must equal the real time since the start.
        Nanoseconds due = (now - start_ns_) / kStep - clock_.now() / kStep;
        if (due > kMaxCatchUp) {
            stats_.slipped_ms += due - kMaxCatchUp;
            start_ns_ += (due - kMaxCatchUp) * kStep;
            due = kMaxCatchUp;
        }
        for (Nanoseconds k = 0; k < due && clock_.now() < end && !world_->crashed(); ++k) {
            if (k > 0) ++stats_.late_steps;
            step(now);
            if (log != nullptr) {
                Row r;
                // The moment this state is due in real time (a catch-up burst
                // computes several at once), on the clock the vehicles log.
                r.clock_ns = start_ns_ + clock_.now();
                r.t = time();
                const Vec3 rpy = control::rollPitchYawFromRotation(world_->rotation());
                for (int j = 0; j < 3; ++j) {
                    r.state[j] = world_->position()(j);
                    r.state[3 + j] = world_->velocity()(j);
                    r.state[6 + j] = rpy(j);
                }
                r.crashed = world_->crashed();
                if (!ring.push(r)) ring_full.fetch_add(1);
            }
        }
    }
    if (log != nullptr) {
        writer_done.store(true, std::memory_order_release);
        writer.join();
        if (ring_full.load() > 0) {
            std::fprintf(stderr, "rigidlift-sim: world.csv: %lld rows lost (writer behind)\n",
                         static_cast<long long>(ring_full.load()));
        }
    }
}

std::string WorldServer::summaryLine() const {
    std::ostringstream s;
    s << "rigidlift-sim --serve: " << stats_.steps << " steps (t = " << time() << " s), "
      << stats_.late_steps << " late steps, " << stats_.slipped_ms << " ms slipped; rejected";
    for (int k = 0; k <= n_; ++k) s << " slot" << k << "=" << stats_.rejected[k];
    // Datagrams from an address other than the slot's process (UdpLink drops them).
    s << "; foreign";
    for (int k = 0; k <= n_; ++k) s << " slot" << k << "=" << slots_[k].link->counters().foreign;
    s << "; wake-ups at the read bound";
    for (int k = 0; k <= n_; ++k) s << " slot" << k << "=" << stats_.drains_at_bound[k];
    s << "; ESC timeouts";
    for (int k = 1; k <= n_; ++k) s << " slot" << k << "=" << stats_.esc_timeouts[k];
    if (world_->crashed()) s << "; CRASHED: " << hal::host::crashReasonName(world_->crashReason());
    return s.str();
}

}  // namespace rigidlift::firmware::sil
