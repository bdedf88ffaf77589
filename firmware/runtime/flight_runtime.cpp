#include "firmware/runtime/flight_runtime.hpp"

#include <pthread.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "base/latest_value.hpp"
#include "base/rates.hpp"
#include "base/spsc_ring.hpp"
#include "base/time.hpp"
#include "firmware/runtime/role_logs.hpp"
#include "firmware/runtime/service_notify.hpp"
#include "firmware/runtime/status_file.hpp"
#include "firmware/runtime/watchdog_gate.hpp"

namespace rigidlift::firmware::runtime {
namespace {

constexpr hal::Nanoseconds kFlushPeriod = 1'000'000'000;
constexpr hal::Nanoseconds kLogPoll = 5'000'000;
constexpr std::uint64_t kServiceEveryTicks = 100;  // the service status at 10 Hz
constexpr hal::Nanoseconds kStatusFilePeriod = 1'000'000'000;

std::int64_t realtimeNs() {
    timespec ts{};
    ::clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct RuntimeEvent {
    ShutdownEvent kind = ShutdownEvent::kStopRequested;
    hal::Nanoseconds clock = 0;
    const char* state = "";  // the leader's mode or the follower's state
};

}  // namespace

struct FlightRuntime::Shared {
    base::SpscRing<RuntimeEvent, 64> events;
    std::atomic<std::uint64_t> dropped{0};  // rows and events lost to full rings
    std::atomic<bool> realtime_done{false};
    // The role's rows, service status and console status (role_logs.hpp).
    std::unique_ptr<RoleLogs> role;
    base::LatestValue<ServiceStatus> service;  // read by the log thread
    // Ticks the real-time thread has run: its progress, which the log thread
    // watches before each systemd watchdog ping. One relaxed store a tick.
    std::atomic<std::uint64_t> rt_ticks{0};
    hal::Nanoseconds boot = 0;
    hal::linux_board::PeriodicTimer timer{base::kTickPeriod};
};

FlightRuntime::FlightRuntime(Vehicle& vehicle, const BoardConfig& config, const hal::Clock& clock,
                             hal::Motors& motors, RuntimeOptions options)
    : vehicle_(vehicle),
      config_(config),
      clock_(clock),
      motors_(motors),
      options_(std::move(options)),
      shared_(std::make_unique<Shared>()),
      shutdown_(hal::toNanoseconds(config.timeouts.shutdown_landing)) {
    shared_->role = makeRoleLogs(vehicle_, config_, shared_->dropped);
}

FlightRuntime::~FlightRuntime() {
    requestStop();
    requestStop();
    if (realtime_thread_.joinable() || log_thread_.joinable()) join();
}

bool FlightRuntime::start(std::string& error) {
    if (!options_.log_dir.empty()) {
        if (::mkdir(options_.log_dir.c_str(), 0755) != 0 && errno != EEXIST) {
            error = options_.log_dir + ": cannot create the log directory: " + std::strerror(errno);
            return false;
        }
        if (!shared_->role->open(options_.log_dir, error)) return false;
    }
    shared_->boot = clock_.now();
    log_thread_ = std::thread([this] { logLoop(); });
    if (options_.devices != nullptr) device_thread_ = std::thread([this] { deviceLoop(); });
    realtime_thread_ = std::thread([this] { realtimeLoop(); });
    return true;
}

const RuntimeReport& FlightRuntime::join() {
    if (realtime_thread_.joinable()) realtime_thread_.join();
    if (log_thread_.joinable()) log_thread_.join();
    if (device_thread_.joinable()) device_thread_.join();
    report_.ticks = vehicle_.ticks();
    report_.deadline_misses = shared_->timer.deadlineMisses();
    report_.lateness = shared_->timer.lateness();
    report_.log_records_dropped = shared_->dropped.load();
    return report_;
}

void FlightRuntime::reportShutdown(const ShutdownEvents& events, hal::Nanoseconds now) noexcept {
    for (int k = 0; k < events.count; ++k) {
        RuntimeEvent e;
        e.kind = events.events[k];
        e.clock = now;
        e.state = vehicle_.stateName();
        if (!shared_->events.push(e)) shared_->dropped.fetch_add(1, std::memory_order_relaxed);
    }
    report_.shutdown_timed_out = shutdown_.timedOut();
}

void FlightRuntime::realtimeLoop() noexcept {
    report_.realtime_warnings = hal::linux_board::prepareRealtimeThread(options_.realtime);
    Shared& s = *shared_;
    hal::linux_board::PeriodicTimer& timer = s.timer;
    const hal::Nanoseconds boot = s.boot;
    RoleLogs& role = *s.role;
    hal::Nanoseconds lateness_max = 0, tick_max = 0, tick_window_max = 0;
    std::uint64_t tick = 0;
    timer.start();
    // From here on this thread is "the real-time thread" (see the header).
    ::pthread_setname_np(::pthread_self(), kRealtimeThreadName);
    for (;;) {
        const hal::Nanoseconds lateness = timer.wait();
        const hal::Nanoseconds start = clock_.now();
        lateness_max = std::max(lateness_max, lateness);
        TickTiming timing;
        timing.tick = tick;
        timing.start = start;
        timing.boot = boot;
        timing.timer = &timer;
        role.beforeTick(timing);
        // The console's commands, as the ground station's (the leader alone has
        // a console). Each is handed over; the supervisor keeps the most
        // safety-relevant of a slot's requests (kill over disarm over arm).
        if (const unsigned commands = console_commands_.exchange(0, std::memory_order_acq_rel);
            commands != 0) {
            for (unsigned k = static_cast<unsigned>(kFirstWireCommand);
                 k <= static_cast<unsigned>(kLastWireCommand); ++k) {
                if (commands & (1u << k))
                    vehicle_.requestCommand(static_cast<GroundCommandKind>(k));
            }
        }
        ShutdownEvents events;
        const bool done = tickVehicle(
            vehicle_, shutdown_, stop_requests_.load(std::memory_order_relaxed), start, events);
        reportShutdown(events, start);
        if (options_.devices != nullptr) options_.devices->afterTick(start);
        timing.tick_max = tick_max;
        timing.lateness_window_max = lateness_max;
        timing.tick_window_max = tick_window_max;
        role.afterTick(timing);
        if (tick % kServiceEveryTicks == 0) s.service.publish(role.serviceStatus());
        // The 100 Hz row (after slot 0) has taken the windows' maxima.
        if (base::inSlowSlot(tick, 0)) {
            lateness_max = 0;
            tick_window_max = 0;
        }
        ++tick;
        s.rt_ticks.store(tick, std::memory_order_relaxed);
        const hal::Nanoseconds duration = clock_.now() - start;
        tick_max = std::max(tick_max, duration);
        tick_window_max = std::max(tick_window_max, duration);
        if (done) break;
    }
    // Whatever the firmware last wrote, the motors are off on the way out:
    // ten writes 1 ms apart, so that a zero command or a disarm lost to a full
    // transmit queue goes out again (never rely on an ESC's timeout: some hold
    // the last throttle). The loop is over: sleeping here delays nothing.
    for (int k = 0; k < kExitMotorWrites; ++k) {
        motors_.write(hal::RotorCommands{}, false);
        const timespec one_ms{0, 1'000'000};
        ::nanosleep(&one_ms, nullptr);
    }
    report_.tick_max = tick_max;
    s.realtime_done.store(true, std::memory_order_release);
    finished_.store(true, std::memory_order_release);
}

// The drivers' start-up and retries at normal priority: the BMI160's waits
// (tens of milliseconds) never sit in the 1 kHz thread. Woken at least every
// kDeviceServiceMaxSleep so it notices the end of the flight, and sleeping
// at least kDeviceServiceMinSleep so a driver asking "now" cannot spin a CPU.
void FlightRuntime::deviceLoop() noexcept {
    constexpr hal::Nanoseconds kDeviceServiceMaxSleep = 10'000'000;
    constexpr hal::Nanoseconds kDeviceServiceMinSleep = 100'000;
    ::pthread_setname_np(::pthread_self(), "rl-dev");
    while (!shared_->realtime_done.load(std::memory_order_acquire)) {
        const hal::Nanoseconds now = clock_.now();
        const hal::Nanoseconds next = options_.devices->service(now);
        const hal::Nanoseconds wait = std::clamp<hal::Nanoseconds>(
            next - now, kDeviceServiceMinSleep, kDeviceServiceMaxSleep);
        const timespec ts{static_cast<time_t>(wait / 1'000'000'000),
                          static_cast<long>(wait % 1'000'000'000)};
        ::nanosleep(&ts, nullptr);
    }
}

tuning::StatusSnapshot FlightRuntime::latestStatus() noexcept {
    return shared_->role->latestStatus();
}

void FlightRuntime::logLoop() noexcept {
    Shared& s = *shared_;
    hal::Nanoseconds last_flush = clock_.now();
    RuntimeEvent event;
    const ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
    // sd_watchdog_enabled(3): ping at half the timeout. Without a watchdog the
    // gate still runs (it says so on stderr when the thread stalls).
    const hal::Nanoseconds ping_period =
        notifier.watchdogEnabled() ? notifier.watchdogTimeout() / 2 : kFlushPeriod;
    WatchdogGate gate(ping_period, options_.realtime_stall_limit);
    bool ready = false;
    hal::Nanoseconds last_status_file = 0;
    const std::string who = "vehicle " + std::to_string(options_.vehicle_id) + " (" +
                            (vehicle_.role() == Role::kLeader ? "leader" : "follower") + ")";
    for (;;) {
        // Read the flag before draining: everything pushed before it was set
        // is drained in this pass.
        const bool last_pass = s.realtime_done.load(std::memory_order_acquire);
        while (s.events.pop(event)) {
            std::fprintf(stderr, "rigidlift-fw: t = %.3f s (%s): %s\n",
                         base::toSeconds(event.clock - s.boot), event.state,
                         shutdownEventText(event.kind));
        }
        // `log stop` on the console: the rows are taken off the rings and dropped.
        s.role->drain(logging_.load(std::memory_order_acquire));
        const hal::Nanoseconds now = clock_.now();
        if (now - last_flush >= kFlushPeriod || last_pass) {
            // Once a second the rows reach the disk: a run cut short (even by
            // SIGKILL or a power cut) keeps everything up to the last flush.
            if (!s.role->flush()) report_.log_write_error = true;
            last_flush = now;
        }
        // systemd: ready once the real-time thread has run a tick; then the
        // watchdog pings while its tick counter moves.
        const std::uint64_t rt_ticks = s.rt_ticks.load(std::memory_order_relaxed);
        if (!ready && rt_ticks > 0 && !last_pass) {
            notifier.ready(who + " running");
            ready = true;
        }
        if (ready && !last_pass) {
            const WatchdogGate::Decision d = gate.step(now, rt_ticks);
            if (d.event == WatchdogGate::Event::kStalled) {
                const std::string text = "real-time thread stalled (no tick for " +
                                         std::to_string(options_.realtime_stall_limit / 1'000'000) +
                                         " ms): systemd watchdog pings stopped";
                std::fprintf(stderr, "rigidlift-fw: %s\n", text.c_str());
                notifier.status(text);
            } else if (d.event == WatchdogGate::Event::kResumed) {
                const std::string text = "real-time thread running again: watchdog pings resumed";
                std::fprintf(stderr, "rigidlift-fw: %s\n", text.c_str());
                notifier.status(text);
            }
            if (d.ping && notifier.watchdogEnabled()) notifier.watchdog();
        }
        if (!options_.status_file.empty() && !last_pass &&
            now - last_status_file >= kStatusFilePeriod) {
            const ServiceStatus& st = s.service.latest();
            if (st.valid) {
                std::string error;
                if (!writeFileAtomically(
                        options_.status_file,
                        formatStatusFile(options_.vehicle_id, vehicle_.role() == Role::kLeader, st,
                                         realtimeNs()),
                        error)) {
                    // Said once; flying goes on (the file serves the flash tool only).
                    if (!report_.status_file_error)
                        std::fprintf(stderr, "rigidlift-fw: --status-file: %s\n", error.c_str());
                    report_.status_file_error = true;
                }
                last_status_file = now;
            }
        }
        if (last_pass) {
            if (ready) notifier.stopping();
            // The motors are off and the process is leaving: no status at all
            // says "not running" at once, without waiting for the file to age 5 s.
            if (!options_.status_file.empty()) ::unlink(options_.status_file.c_str());
            break;
        }
        timespec ts{0, kLogPoll};
        ::nanosleep(&ts, nullptr);
    }
    if (!s.role->close()) report_.log_write_error = true;
}

}  // namespace rigidlift::firmware::runtime
