// rigidlift-gcs --board BOARD [--scenario SCENARIO] [--leader HOST:PORT]
//               [--mocap world|none] [--world HOST:PORT] [--status-period S]
//               [--key-file PATH]
// The team key (firmware/config/team_key.hpp: --key-file, else the team
// file's network.key_file) is read right after the team file, before any
// link opens; a missing or world-readable key file exits 2 with the reason.
// The workstation side (Section 4): streams motion capture and the reference
// to the leader at 100 Hz (firmware::GroundStation, ticked at 1 kHz on
// absolute CLOCK_MONOTONIC deadlines), sends its commands and prints its
// telemetry. With --scenario it plays the scenario's operator (the lockstep
// simulator's, firmware/scenario/scenario_operator.hpp) and exits at the
// scenario's end: 0, or 1 when it never heard the leader. The scenario's
// [sim] table is the served world's (rigidlift-sim --serve reads and checks
// it), so the gcs skips it and links no simulator. Without, it reads
// commands from stdin (firmware/gcs/operator_line.hpp).
//
// Two threads: this one runs the 1 kHz loop (no heap, no lock, no blocking
// call after start-up); the console thread reads stdin and prints; they talk
// through two SPSC rings.
//
// SIGINT / SIGTERM: streaming stops and the process exits 0. Nothing is sent
// first, not even in flight: the leader's motion-capture-loss failsafe (its
// [timeouts]) is the designed reaction to a silent ground station.
#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <thread>

#include "base/rates.hpp"
#include "base/spsc_ring.hpp"
#include "base/time.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/network_config.hpp"
#include "firmware/config/team_key.hpp"
#include "firmware/gcs/gcs_options.hpp"
#include "firmware/gcs/goto_planner.hpp"
#include "firmware/gcs/operator_line.hpp"
#include "firmware/gcs/status_line.hpp"
#include "firmware/gcs/world_mocap.hpp"
#include "firmware/ground/ground_station.hpp"
#include "firmware/scenario/scenario.hpp"
#include "firmware/scenario/scenario_operator.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/realtime.hpp"
#include "hal/linux/udp_link.hpp"

namespace {

using namespace rigidlift;
using namespace rigidlift::firmware;
using hal::Nanoseconds;

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void onSignal(int) {
    g_stop.store(true, std::memory_order_relaxed);
}

constexpr std::int64_t kSnapshotEveryTicks = 100;  // 10 Hz to the console

// Console -> loop.
struct Request {
    enum class Kind : std::uint8_t { kCommand, kGoto } kind = Kind::kCommand;
    link::Command command = link::Command::kNone;
    double x = 0, y = 0, z = 0, yaw = 0;
};
// Loop -> console.
struct Notice {
    enum class Kind : std::uint8_t {
        kSnapshot,
        kGotoAccepted,
        kGotoRefused,
        kParamChanged,  // the leader accepted a parameter change (printed once each)
    } kind = Kind::kSnapshot;
    GcsSnapshot snapshot{};
    link::ParamChanged param{};
    double a = 0.0, b = 0.0;  // goto: start and end (accepted), or the current move's end
};

base::SpscRing<Request, 64> g_requests;
base::SpscRing<Notice, 64> g_notices;

// No motion capture (--mocap none): every GroundToLeader says "no fix".
class NoMocap final : public MocapSource {
  public:
    bool poll(MocapFix&) noexcept override { return false; }
};

// Remembers the first valid fix (the interactive reference starts where the team stands).
class FirstFixTap final : public MocapSource {
  public:
    explicit FirstFixTap(MocapSource& inner) : inner_(inner) {}
    bool poll(MocapFix& fix) noexcept override {
        if (!inner_.poll(fix)) return false;
        if (!has_first_ && fix.valid) {
            first_ = fix;
            has_first_ = true;
        }
        return true;
    }
    bool hasFirst() const noexcept { return has_first_; }
    const MocapFix& first() const noexcept { return first_; }

  private:
    MocapSource& inner_;
    MocapFix first_{};
    bool has_first_ = false;
};

void say(const std::string& line) {
    std::fputs((line + "\n").c_str(), stdout);
    std::fflush(stdout);
}

void complain(const std::string& line) {
    std::fputs(("rigidlift-gcs: " + line + "\n").c_str(), stderr);
    std::fflush(stderr);
}

// The console thread: stdin (interactive mode), notices and status lines.
void console(bool interactive, double status_period) {
    const hal::linux_board::MonotonicClock clock;
    GcsSnapshot latest{};
    bool have_snapshot = false;
    Nanoseconds next_status = clock.now() + base::toNanoseconds(status_period);
    std::string pending;
    long line_number = 0, bad_lines = 0;
    bool stdin_open = interactive;
    char chunk[512];
    while (!g_stop.load(std::memory_order_relaxed)) {
        pollfd fd{STDIN_FILENO, POLLIN, 0};
        const int ready = ::poll(&fd, stdin_open ? 1 : 0, 20);
        if (ready > 0 && (fd.revents & (POLLIN | POLLHUP)) != 0) {
            const ssize_t n = ::read(STDIN_FILENO, chunk, sizeof chunk);
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) {
                // End of input is the operator's quit (Ctrl-D), as in a shell.
                say("end of input: quitting");
                g_stop.store(true);
                break;
            }
            pending.append(chunk, static_cast<std::size_t>(n));
            for (auto eol = pending.find('\n'); eol != std::string::npos;
                 eol = pending.find('\n')) {
                const std::string text = pending.substr(0, eol);
                pending.erase(0, eol + 1);
                ++line_number;
                const OperatorLineResult r = parseOperatorLine(text);
                if (!r.ok) {
                    ++bad_lines;
                    complain("stdin line " + std::to_string(line_number) + ": \"" + text + "\": " +
                             r.error + " (" + std::to_string(bad_lines) + " bad lines so far)");
                    continue;
                }
                Request q;
                switch (r.line.action) {
                    case OperatorAction::kNothing:
                        continue;
                    case OperatorAction::kStatus:
                        say(have_snapshot ? formatStatus(latest) : "no status yet");
                        continue;
                    case OperatorAction::kQuit:
                        say("quit");
                        g_stop.store(true);
                        continue;
                    case OperatorAction::kCommand:
                        q.kind = Request::Kind::kCommand;
                        q.command = r.line.command;
                        break;
                    case OperatorAction::kGoto:
                        q.kind = Request::Kind::kGoto;
                        q.x = r.line.position.x();
                        q.y = r.line.position.y();
                        q.z = r.line.position.z();
                        q.yaw = r.line.yaw;
                        break;
                }
                if (!g_requests.push(q)) complain("too many commands queued: line dropped");
            }
        }
        Notice notice;
        while (g_notices.pop(notice)) {
            switch (notice.kind) {
                case Notice::Kind::kSnapshot:
                    latest = notice.snapshot;
                    have_snapshot = true;
                    break;
                case Notice::Kind::kGotoAccepted:
                    say("goto: moving from t " + std::to_string(notice.a) + " s to t " +
                        std::to_string(notice.b) + " s");
                    break;
                case Notice::Kind::kGotoRefused:
                    complain("goto refused: the previous move runs until t " +
                             std::to_string(notice.a) + " s");
                    break;
                case Notice::Kind::kParamChanged:
                    say(formatParamChanged(notice.param));
                    break;
            }
        }
        if (status_period > 0 && have_snapshot && clock.now() >= next_status) {
            say(formatStatus(latest));
            next_status += base::toNanoseconds(status_period);
        }
    }
}

int run(const GcsOptions& options) {
    const BoardConfig board = loadBoardConfig(options.board);
    // The team key and this run's session, before anything else.
    const link::Credentials credentials =
        loadCredentials(options.key_file.empty() ? board.network.key_file : options.key_file);
    std::optional<scenario::Scenario> scenario;
    if (!options.scenario.empty()) {
        std::vector<int> ids;
        for (int i = 0; i < board.vehicle_count; ++i) ids.push_back(board.vehicles[i].id);
        scenario = scenario::loadScenario(options.scenario, ids);
    }
    LinkEndpoints ends = groundStationLink(board, options.world_given ? &options.world : nullptr);
    if (!options.leader.empty()) ends.peer = options.leader;
    std::string error;
    auto leader_link = hal::linux_board::UdpLink::open(ends.local, ends.peer, error);
    if (!leader_link) {
        complain("leader link: " + error +
                 (options.world_given ? ""
                                      : " (without --world the gcs binds the team file's "
                                        "network.ground_address: run it on that workstation)"));
        return kExitBadInput;
    }
    const bool use_world = options.mocap == MocapKind::kWorld;
    std::optional<hal::linux_board::UdpLink> world_link =
        use_world ? hal::linux_board::UdpLink::open(
                        worldLinkClientEndpoint(options.world, kGroundSlot),
                        worldLinkServerEndpoint(options.world, kGroundSlot), error)
                  : std::nullopt;
    if (use_world) {
        if (!world_link) {
            complain("world link: " + error);
            return kExitBadInput;
        }
        if (board.mocap.present) {
            complain("note: " + board.file +
                     ": [mocap] maps the rig's cameras; the world streams C z-up, so it is "
                     "not applied to the world's frames");
        }
    }
    say("rigidlift-gcs: team \"" + board.name + "\", leader link " + ends.local + " -> " +
        ends.peer + ", mocap " + (options.mocap == MocapKind::kWorld ? "world" : "none") +
        (scenario ? ", scenario \"" + scenario->name + "\" (" + std::to_string(scenario->duration) +
                        " s)"
                  : ", interactive (arm, takeoff, land, disarm, kill, goto X Y Z YAW, status, "
                    "quit)"));

    const hal::linux_board::MonotonicClock clock;
    NoMocap no_mocap;
    std::optional<WorldMocapSource> world_mocap;
    if (world_link) world_mocap.emplace(*world_link, clock);
    FirstFixTap mocap(world_mocap ? static_cast<MocapSource&>(*world_mocap) : no_mocap);

    // The reference: the scenario's setpoints, or the prompt's gotos.
    std::optional<control::Trajectory> scenario_trajectory;
    std::optional<scenario::ScenarioOperator> scenario_operator;
    GotoPlanner planner(control::Vec3::Zero(), 0.0);
    if (scenario) {
        scenario_trajectory.emplace(
            scenario::scenarioTrajectory(*scenario, board.reference.corner_blend));
        scenario_operator.emplace(*scenario);
    }
    const control::Trajectory& trajectory =
        scenario_trajectory ? *scenario_trajectory : planner.trajectory();

    std::thread console_thread(console, !scenario.has_value(), options.status_period);

    hal::linux_board::PeriodicTimer timer(base::kTickPeriod);
    std::optional<GroundStation> ground;
    Nanoseconds start = 0, last_telemetry = 0;
    std::uint32_t accepted_seen = 0;
    bool held_at_first_fix = false, any_goto = false;
    const Nanoseconds duration = scenario ? base::toNanoseconds(scenario->duration) : 0;
    std::int64_t ticks = 0;
    bool finished = false;
    timer.start();
    while (!g_stop.load(std::memory_order_relaxed)) {
        timer.wait();
        const Nanoseconds now = clock.now();
        if (world_mocap) world_mocap->tick();
        if (!ground) {
            if (world_mocap && !world_mocap->started()) {
                if (ticks++ % kSnapshotEveryTicks == 0) g_notices.push(Notice{});
                continue;
            }
            // t = 0: the world's first frame, or now without a world.
            start = world_mocap ? world_mocap->firstFrameTime() : now;
            if (!scenario && world_mocap) {
                // The reference rests where the team stands from the first datagram on.
                const auto& f = world_mocap->lastFrame();
                planner.holdAt(control::Vec3(f.position[0], f.position[1], f.position[2]), f.yaw);
                held_at_first_fix = true;
            }
            ground.emplace(board, trajectory, *leader_link, clock, mocap, start, credentials);
        }
        const double t = hal::toSeconds(now - start);
        Request q;
        while (g_requests.pop(q)) {
            if (q.kind == Request::Kind::kCommand) {
                ground->command(q.command);
                continue;
            }
            if (scenario) continue;  // the console sends no goto in scenario mode
            Notice n;
            if (planner.request(t, control::Vec3(q.x, q.y, q.z), q.yaw)) {
                any_goto = true;
                n.kind = Notice::Kind::kGotoAccepted;
                n.a = t;
            } else {
                n.kind = Notice::Kind::kGotoRefused;
            }
            n.b = planner.moveEnd();
            if (n.kind == Notice::Kind::kGotoRefused) n.a = planner.moveEnd();
            g_notices.push(n);
        }
        if (scenario_operator) {
            const Mode mode = ground->telemetrySeen() ? ground->telemetry().mode : Mode::kDisarmed;
            scenario_operator->update(now - start, mode,
                                      [&](link::Command c) { ground->command(c); });
        }
        ground->tick();
        {
            Notice n;
            n.kind = Notice::Kind::kParamChanged;
            // Left in the ground station's queue when the ring is full: taken next tick.
            while (g_notices.size() < g_notices.capacity() && ground->nextParamChange(n.param))
                g_notices.push(n);
        }
        if (!scenario && !held_at_first_fix && !any_goto && mocap.hasFirst()) {
            // Before the first goto the reference rests where the team stands.
            planner.holdAt(mocap.first().position, mocap.first().yaw);
            held_at_first_fix = true;
        }
        const std::uint32_t accepted = ground->receiver().counters().accepted;
        if (accepted != accepted_seen) {
            accepted_seen = accepted;
            last_telemetry = now;
        }
        if (ticks++ % kSnapshotEveryTicks == 0) {
            Notice n;
            GcsSnapshot& s = n.snapshot;
            s.t = t;
            s.started = true;
            s.telemetry_seen = ground->telemetrySeen();
            s.telemetry_age = now - last_telemetry;
            s.telemetry = ground->telemetry();
            const link::LinkCounters& c = ground->receiver().counters();
            s.telemetry_accepted = c.accepted;
            s.telemetry_rejected = c.malformed + c.foreign;
            if (world_mocap) {
                s.mocap_frames = world_mocap->counters().frames;
                s.mocap_bad = world_mocap->counters().bad + world_mocap->counters().oversize;
            }
            s.gcs_deadline_misses = timer.deadlineMisses();
            s.gcs_max_lateness = timer.lateness().max();
            g_notices.push(n);
        }
        if (scenario && now - start >= duration) {
            finished = true;
            break;
        }
    }
    g_stop.store(true);
    console_thread.join();
    const auto& lateness = timer.lateness();
    say("rigidlift-gcs: stopped after " + std::to_string(ticks) + " ticks; wake-up lateness p50 " +
        std::to_string(lateness.quantileUpperBound(0.5) / 1000) + " us, p99 " +
        std::to_string(lateness.quantileUpperBound(0.99) / 1000) + " us, max " +
        std::to_string(lateness.max() / 1000) + " us, deadline misses " +
        std::to_string(timer.deadlineMisses()) + "; leader link sent " +
        std::to_string(leader_link->counters().sent) + ", send failures " +
        std::to_string(leader_link->counters().send_failures));
    if (finished && !ground->telemetrySeen()) {
        complain(scenario->name + ": no telemetry from the leader during the whole scenario");
        return 1;
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> args(argv + 1, argv + argc);
    const GcsOptionsResult parsed = parseGcsOptions(args);
    if (!parsed.run) {
        (parsed.exit_code == 0 ? std::cout : std::cerr) << parsed.message << "\n";
        return parsed.exit_code;
    }
    struct sigaction action {};
    action.sa_handler = onSignal;
    sigemptyset(&action.sa_mask);
    ::sigaction(SIGINT, &action, nullptr);
    ::sigaction(SIGTERM, &action, nullptr);
    try {
        return run(parsed.options);
    } catch (const ConfigError& e) {
        complain(e.what());
        return kExitBadInput;
    } catch (const std::runtime_error& e) {
        // Before the loop starts (libsodium unable to initialise, say).
        complain(e.what());
        return 1;
    }
}
