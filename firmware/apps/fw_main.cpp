// rigidlift-fw --board BOARD.toml [--vehicle ID | --vehicle-file PATH]
//              [--key-file PATH] [--hal linux|host] [--world HOST:PORT] [--log DIR]
//              [--console DEVICE|pty] [--status-file PATH]
// One vehicle's flight firmware as a process: its role comes from the team
// file at boot, its links are the team file's [network] endpoints (moved onto
// loopback with --world, see firmware/config/network_config.hpp), its devices the
// board's (--hal linux) or a world served by `rigidlift-sim --serve`
// (--hal host). SIGINT / SIGTERM land first when airborne (see
// firmware/runtime/flight_runtime.hpp); a second one stops the motors.
// The leader's console (--console: a serial device at [console] baud, or a
// new pseudo-terminal whose name goes to stderr) tunes the parameters at run
// time; `save` writes BOARD.params.toml beside the team file, which this
// program (and no other) applies at boot, whole or not at all.
// Under systemd (rigidlift.service, Type=notify) the log thread sends READY=1
// and the watchdog pings (firmware/runtime/flight_runtime.hpp); --status-file
// PATH is rewritten about once a second for scripts/flash (status_file.hpp).
// The team key (firmware/config/team_key.hpp) is read right after the team
// file, from --key-file or the file's network.key_file, before any device or
// link is opened: a missing or world-readable key file is bad input.
// Exit 0 after a clean stop, 1 on a run-time failure, 2 on bad input.
// A board build (RIGIDLIFT_WITH_SIL_HAL 0: the aero and aarch64 presets) has no
// --hal host and no --world, and links no simulator code (no hal/host, no bus
// models): tests/fw_has_no_simulator.sh checks the binary.
#include <signal.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <time.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "base/time.hpp"
#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/hover_check.hpp"
#include "firmware/config/network_config.hpp"
#include "firmware/config/param_overlay.hpp"
#include "firmware/config/role_params.hpp"
#include "firmware/config/service_env.hpp"
#include "firmware/config/team_key.hpp"
#include "firmware/runtime/board_devices.hpp"
#include "firmware/runtime/flight_runtime.hpp"
#include "firmware/runtime/runtime_console.hpp"
#include "firmware/tuning/status_report.hpp"
#include "firmware/vehicle.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/serial_console.hpp"
#include "hal/linux/udp_link.hpp"
#include "hal/linux/udp_team_socket.hpp"

#ifndef RIGIDLIFT_WITH_SIL_HAL
#error "RIGIDLIFT_WITH_SIL_HAL must be 0 (board build) or 1 (host build with --hal host)"
#endif
#if RIGIDLIFT_WITH_SIL_HAL
#include "firmware/sil/bus_devices.hpp"
#include "hal/host/world_client.hpp"
#endif

namespace {

using namespace rigidlift;
using namespace rigidlift::firmware;
using hal::linux_board::UdpLink;

constexpr int kExitFailure = 1;

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitizerBuild = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitizerBuild = true;
#else
constexpr bool kSanitizerBuild = false;
#endif
#else
constexpr bool kSanitizerBuild = false;
#endif

#if RIGIDLIFT_WITH_SIL_HAL
// --hal host --log DIR: the bus models' frames in DIR/can-ID.log (candump -l,
// stamped with CLOCK_MONOTONIC as flight.csv's clock_ns), written by this
// thread from the ring the 1 kHz thread fills, every 50 ms and at the end.
class BusLogWriter {
  public:
    BusLogWriter(std::FILE* file, sil::BusLogRing& ring)
        : file_(file), ring_(ring), log_(file, "can0") {
        thread_ = std::thread([this] {
            while (!stop_.load(std::memory_order_acquire)) {
                ring_.drainTo(log_);
                log_.flush();
                std::this_thread::sleep_for(std::chrono::milliseconds(50));
            }
        });
    }
    BusLogWriter(const BusLogWriter&) = delete;
    BusLogWriter& operator=(const BusLogWriter&) = delete;
    ~BusLogWriter() {
        if (thread_.joinable()) finish();
    }
    // The last frames and the file closed; false on a write error.
    bool finish() {
        stop_.store(true, std::memory_order_release);
        thread_.join();
        ring_.drainTo(log_);
        const bool flushed = log_.flush();
        return std::fclose(file_) == 0 && flushed;
    }

  private:
    std::FILE* file_;
    sil::BusLogRing& ring_;
    hal::host::CandumpLog log_;
    std::atomic<bool> stop_{false};
    std::thread thread_;
};
#endif

// The team socket's and UdpLink's read-ahead slots hold any datagram of the
// link protocol (the link's receive buffer is kMaxDatagramSize: read ahead).
static_assert(hal::linux_board::UdpTeamSocket::kSlotBytes >= link::kMaxDatagramSize);
static_assert(UdpLink::kSlotBytes >= link::kMaxDatagramSize);

UdpLink openLink(const LinkEndpoints& e, const char* what) {
    std::string error;
    std::optional<UdpLink> link = UdpLink::open(e.local, e.peer, error);
    if (!link) throw std::runtime_error(std::string(what) + ": " + error);
    return std::move(*link);
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"rigidlift flight firmware: one vehicle of the team"};
    std::string board_path, hal_name = "linux", world, log_dir, console_device, status_file,
                            key_file;
    std::string vehicle_file = "/etc/rigidlift/vehicle";  // written by scripts/flash
    int vehicle_id = 0;
    app.add_option("--board", board_path, "team file (board/*.toml)")->required();
    auto* id_option = app.add_option("--vehicle", vehicle_id, "this vehicle's id in the team file")
                          ->check(CLI::Range(1, 65535));
    app.add_option("--vehicle-file", vehicle_file,
                   "file holding the id when --vehicle is not given (provisioned on the board)");
    app.add_option("--key-file", key_file,
                   "the team key file (default: the team file's network.key_file, "
                   "/etc/rigidlift/team.key)");
#if RIGIDLIFT_WITH_SIL_HAL
    app.add_option("--hal", hal_name, "devices: linux (the board's) or host (a served world)")
        ->check(CLI::IsMember({"linux", "host"}));
    app.add_option("--world", world,
                   "HOST:PORT of `rigidlift-sim --serve` (with --hal host); moves the team's "
                   "links onto that host's loopback ports");
#else
    // Kept so that a command line written for the host build's default still parses.
    app.add_option("--hal", hal_name, "devices: linux (the board's)")
        ->check(CLI::IsMember({"linux"}));
#endif
    app.add_option("--log", log_dir,
                   "directory for flight.csv and attitude.csv (leader) or "
                   "follower.csv");
    app.add_option("--console", console_device,
                   "the leader's tuning console: a serial device (at [console] baud) or \"pty\" "
                   "(a new pseudo-terminal, named on stderr)");
    app.add_option("--status-file", status_file,
                   "rewritten about once a second (tmp + rename): vehicle, role, mode, armed, "
                   "airborne, time_ns; removed at exit");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : kExitBadInput;
    }

    // SIGINT and SIGTERM are taken by sigtimedwait below, never by a handler:
    // blocked here, before any thread starts, so every thread inherits the mask.
    sigset_t stop_signals;
    sigemptyset(&stop_signals);
    sigaddset(&stop_signals, SIGINT);
    sigaddset(&stop_signals, SIGTERM);
    ::pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

    try {
        const BoardConfig team_file = loadBoardConfig(board_path);
        // A team that cannot hover is not flown. The saved parameters are
        // checked for it too (checkParameterSet): a set that fails is ignored
        // with a message, and the vehicle boots on its team file.
        requireHover(team_file);
        // The team key and this boot's session, before anything else.
        const link::Credentials credentials =
            loadCredentials(key_file.empty() ? team_file.network.key_file : key_file);
        // The saved parameters (console `save`), whole or not at all.
        BoardConfig board = team_file;
        const OverlayResult overlay = applyOverlay(overlayPathFor(board_path), board);
        if (overlay.status != OverlayResult::Status::kAbsent)
            std::cerr << "rigidlift-fw: " << overlay.message << "\n";
        if (id_option->count() == 0) vehicle_id = readVehicleIdFile(vehicle_file);
        const VehicleEntry* me = board.findVehicle(vehicle_id);
        if (me == nullptr) {
            throw ConfigError(
                board.file, "vehicle",
                "no vehicle with id " + std::to_string(vehicle_id) + " in the team file");
        }
        const int team_index = static_cast<int>(me - board.vehicles.data());

        std::optional<LoopbackMap> map;
#if RIGIDLIFT_WITH_SIL_HAL
        if (hal_name == "host") {
            if (world.empty()) {
                std::cerr << "rigidlift-fw: --hal host needs --world HOST:PORT\n";
                return kExitBadInput;
            }
            std::string error;
            map = parseWorldOption(world, error);
            if (!map) {
                std::cerr << "rigidlift-fw: " << error << "\n";
                return kExitBadInput;
            }
        }
#endif

        const VehicleLinks plan = vehicleLinks(board, vehicle_id, map ? &*map : nullptr);
        hal::linux_board::MonotonicClock clock;
        // The board's devices, opened before anything else starts: a board
        // without them exits 2 naming the device and the reason.
        std::unique_ptr<runtime::BoardDevices> board_devices;
        if (!map) {
            std::string error;
            board_devices = runtime::BoardDevices::open(board, clock, error);
            if (!board_devices) {
                std::cerr << "rigidlift-fw: " << error << "\n";
                return kExitBadInput;
            }
        }
        std::vector<UdpLink> links;
        links.reserve(control::kMaxVehicles + 2);
        VehicleIo io;
        io.clock = &clock;
        if (me->role == Role::kLeader) {
            links.push_back(openLink(plan.ground, "ground-station link"));
            io.ground = &links.back();
        }
        // The leader: one socket for every follower link, its system calls
        // batched per tick (hal/linux/udp_team_socket.hpp). A follower: its one link.
        std::unique_ptr<hal::linux_board::UdpTeamSocket> team_socket;
        if (me->role == Role::kLeader && plan.peer_count > 0) {
            std::vector<std::string> peers;
            for (int k = 0; k < plan.peer_count; ++k) peers.push_back(plan.peers[k].peer);
            std::string error;
            team_socket = hal::linux_board::UdpTeamSocket::open(plan.peers[0].local, peers, error);
            if (!team_socket) throw std::runtime_error("team socket: " + error);
            for (int k = 0; k < plan.peer_count; ++k) io.peers[k] = &team_socket->link(k);
            io.peer_batch = team_socket.get();
        } else {
            for (int k = 0; k < plan.peer_count; ++k) {
                links.push_back(openLink(plan.peers[k], "team link"));
                io.peers[k] = &links.back();
            }
        }
        DeviceTasks* device_tasks = board_devices.get();
#if RIGIDLIFT_WITH_SIL_HAL
        // --hal host: the same drivers over bus models fed by the served world.
        std::optional<hal::host::WorldClient> world_client;
        std::optional<sil::LiveBusDevices> host_devices;
        sil::BusLogRing bus_ring;
        std::optional<BusLogWriter> bus_log;
        if (map) {
            const int slot = vehicleSlot(team_index);
            links.push_back(openLink(LinkEndpoints{worldLinkClientEndpoint(*map, slot),
                                                   worldLinkServerEndpoint(*map, slot)},
                                     "world link"));
            world_client.emplace(links.back(), slot);
            // The sensor errors come with the world's first frame.
            host_devices.emplace(*world_client, clock,
                                 sil::busDeviceSetup(board, hal::host::SimParams{}, 0, team_index));
            io.imu = &host_devices->imu();
            io.motors = &host_devices->motors();
            device_tasks = &*host_devices;
            if (!log_dir.empty()) {
                ::mkdir(log_dir.c_str(), 0755);  // the runtime reports it if this failed
                const std::string path = log_dir + "/can-" + std::to_string(vehicle_id) + ".log";
                std::FILE* f = std::fopen(path.c_str(), "w");
                if (f == nullptr) throw ConfigError(path, "--log", std::strerror(errno));
                host_devices->logBusTo(bus_ring);
                bus_log.emplace(f, bus_ring);
            }
        } else
#endif
        {
            io.imu = &board_devices->imu();
            io.motors = &board_devices->motors();
        }

        VehicleParams vehicle_params = makeVehicleParams(board, vehicle_id);
        vehicle_params.leader.team.credentials = credentials;
        vehicle_params.follower.team.credentials = credentials;
        if (vehicle_params.role == Role::kLeader) {
            // This boot's session, salting the parameter revisions it pushes
            // (firmware/flight_params.hpp): never 0.
            std::uint16_t session = 0;
            while (session == 0) {
                if (::getrandom(&session, sizeof session, 0) != sizeof session)
                    session = static_cast<std::uint16_t>(clock.now() & 0xFFFF);
            }
            vehicle_params.leader.session = session;
        }
        Vehicle vehicle(vehicle_params, io);
        runtime::RuntimeOptions options;
        options.realtime.priority = board.realtime.priority;
        // realtime.cpu names a CPU of the vehicle's own board. In the live SIL
        // every vehicle shares this host's CPUs: pinning them all to the same
        // one would queue their 1 kHz ticks behind each other, so it is not applied.
        options.realtime.cpu = map ? -1 : board.realtime.cpu;
        // A sanitizer's shadow memory is terabytes of reservations: never mlockall it.
        options.realtime.lock_memory = !kSanitizerBuild;
        options.log_dir = log_dir;
        options.devices = device_tasks;
        options.status_file = status_file;
        options.vehicle_id = vehicle_id;
        runtime::FlightRuntime runtime(vehicle, board, clock, *io.motors, options);
        if (!console_device.empty() && me->role != Role::kLeader) {
            std::cerr << "rigidlift-fw: --console: the console runs on the leader (vehicle "
                      << board.vehicles[board.leader_index].id << "), not on follower "
                      << vehicle_id << "\n";
            return kExitBadInput;
        }
        // The console's descriptor is opened before the threads start: a
        // missing device is bad input, like a missing IMU.
        int console_fd = -1;
        std::string console_where;
        if (!console_device.empty()) {
            std::string error;
            console_fd = console_device == "pty"
                             ? hal::linux_board::openConsolePty(console_where, error)
                             : hal::linux_board::openSerialConsole(console_device,
                                                                   board.console.baud, error);
            if (console_device != "pty") console_where = console_device;
            if (console_fd < 0) {
                std::cerr << "rigidlift-fw: --console: " << error << "\n";
                return kExitBadInput;
            }
        }
        std::string error;
        if (!runtime.start(error)) {
            std::cerr << "rigidlift-fw: " << error << "\n";
            return kExitBadInput;
        }
        // The console: its own normal-priority thread, declared after the
        // runtime so that it stops first.
        std::optional<tuning::ParamStore> store;
        std::optional<tuning::ParamChangeLog> change_log;
        std::optional<runtime::RuntimeConsole> console_target;
        std::optional<tuning::ConsoleCommands> console_commands;
        std::optional<runtime::ConsoleLines> console_lines;
        std::optional<console::ConsoleServer> console_server;
        if (console_fd >= 0) {
            store.emplace(board, team_file);
            if (!log_dir.empty()) {
                change_log.emplace();
                if (!change_log->open(log_dir + "/params.csv", error)) {
                    std::cerr << "rigidlift-fw: " << error << "\n";
                    change_log.reset();
                }
            }
            console_target.emplace(runtime, *vehicle.leaderMutable(), overlayPathFor(board_path),
                                   change_log ? &*change_log : nullptr);
            console_commands.emplace(*store, *console_target, board.console.allow_flight_commands);
            console_lines.emplace(*console_commands);
            console_server.emplace(console_fd, *console_lines);
            console_server->start();
            std::cerr << "console: " << console_where << std::endl;
        }
        std::cerr << "rigidlift-fw: vehicle " << vehicle_id << " ("
                  << (me->role == Role::kLeader ? "leader" : "follower") << ") of \"" << board.name
                  << "\" running\n";
        while (!runtime.finished()) {
            const timespec wait{0, 100'000'000};
            const int sig = ::sigtimedwait(&stop_signals, nullptr, &wait);
            if (sig == SIGINT || sig == SIGTERM) {
                std::cerr << "rigidlift-fw: " << (sig == SIGINT ? "SIGINT" : "SIGTERM") << "\n";
                runtime.requestStop();
            }
        }
        const runtime::RuntimeReport& r = runtime.join();
        if (!r.realtime_warnings.empty())
            std::cerr << "rigidlift-fw: warning: " << r.realtime_warnings << "\n";
        const auto us = [](hal::Nanoseconds ns) { return base::toMicroseconds(ns); };
        std::cerr << "rigidlift-fw: " << r.ticks << " ticks, " << r.deadline_misses
                  << " deadline misses, wake-up lateness min " << us(r.lateness.min())
                  << " us, p50 <= " << us(r.lateness.quantileUpperBound(0.5))
                  << " us, p99 <= " << us(r.lateness.quantileUpperBound(0.99))
                  << " us, p99.9 <= " << us(r.lateness.quantileUpperBound(0.999)) << " us, max "
                  << us(r.lateness.max()) << " us; longest tick " << us(r.tick_max) << " us; "
                  << r.log_records_dropped << " log records dropped";
#if RIGIDLIFT_WITH_SIL_HAL
        if (world_client)
            std::cerr << "; world link: " << world_client->counters().rejected
                      << " datagrams rejected";
        std::cerr << "\n";
        if (bus_log && !bus_log->finish()) {
            std::cerr << "rigidlift-fw: a CAN bus log write failed (disk full?)\n";
            return kExitFailure;
        }
        if (bus_ring.dropped() > 0)
            std::cerr << "rigidlift-fw: " << bus_ring.dropped() << " CAN log frames dropped\n";
#else
        std::cerr << "\n";
#endif
        // Every link's counters by reason, for the journal (issue 15).
        std::istringstream link_report(tuning::linkReport(vehicle));
        for (std::string line; std::getline(link_report, line);)
            std::cerr << "rigidlift-fw: " << line << "\n";
        if (team_socket) {
            // What only the shared socket sees: strangers (no follower's
            // address), datagrams dropped for a full queue, reads at the bound.
            const auto& c = team_socket->counters();
            std::uint64_t queue_full = 0;
            for (int k = 0; k < team_socket->peerCount(); ++k)
                queue_full += team_socket->peerCounters(k).queue_full;
            std::cerr << "rigidlift-fw: team socket: " << c.datagrams << " datagrams read, "
                      << c.foreign << " from strangers, " << queue_full
                      << " dropped for a full queue, " << c.polls_at_bound
                      << " reads at the bound, " << c.kernel_drops << " kernel drops\n";
        }
        if (r.log_write_error) {
            std::cerr << "rigidlift-fw: a log write failed (disk full?)\n";
            return kExitFailure;
        }
        return 0;
    } catch (const ConfigError& e) {
        std::cerr << "rigidlift-fw: " << e.what() << "\n";
        return kExitBadInput;
    } catch (const std::exception& e) {
        std::cerr << "rigidlift-fw: " << e.what() << "\n";
        return kExitFailure;
    }
}
