// rigidlift-sim --board BOARD.toml --scenario SCENARIO.toml --out DIR [--seed N]
//               [--set sim.KEY=VALUE]...
//   Flies every vehicle's firmware in lockstep with the host world. Exit 0 when
//   the scenario completed, 1 when the team crashed or diverged, 2 on bad input,
//   3 when the run failed: the scenario asked for a flight and the team never
//   took off or the leader never reached flying mode. --set overrides a world
//   parameter of the scenario's [sim] table (after the table; same checks).
//   --check only loads and checks the board, the scenario and the --set values
//   (exit 0 or 2; nothing flown, no --out needed: scripts/campaign's up-front check).
// rigidlift-sim --serve --board B --scenario S [--port P] [--seed N] [--out DIR]
//   The live SIL's world: serves the host world in real time over loopback UDP
//   to rigidlift-fw --hal host and rigidlift-gcs --mocap world processes
//   (firmware/sil/world_server.hpp), writes DIR/world.csv; runs to the
//   scenario's end + 1 s or SIGINT/SIGTERM. Exit 0, 1 when the world crashed.
// rigidlift-sim --merge --board B --scenario S --world-log W.csv --flight-log F.csv --out DIR
//   The live SIL's log.csv and summary.json from world.csv and the leader's
//   flight.csv (firmware/sil/log_merge.hpp). Exit 0, 1 crashed, 2 bad input, 3 failed.
#include <sys/stat.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/hover_check.hpp"
#include "firmware/config/network_config.hpp"
#include "firmware/sil/lockstep_sim.hpp"
#include "firmware/sil/log_merge.hpp"
#include "firmware/sil/sim_overrides.hpp"
#include "firmware/sil/summary_file.hpp"
#include "firmware/sil/world_server.hpp"

namespace {

using namespace rigidlift::firmware;

// Not crashed, but never flown as the scenario asked (SimSummary::failed).
constexpr int kExitFailed = 3;

std::atomic<bool> g_stop{false};  // lock-free: safe to store from a signal handler

void onSignal(int) {
    g_stop.store(true);
}

bool makeDirectory(const std::string& dir) {
    if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
        std::cerr << "rigidlift-sim: " << dir
                  << ": cannot create directory: " << std::strerror(errno) << "\n";
        return false;
    }
    return true;
}

int report(const sil::SimSummary& summary, const sil::Scenario& scenario, const BoardConfig& board,
           std::uint64_t seed, const std::string& out_dir) {
    const nlohmann::json j = sil::summaryJson(summary, scenario, board, seed);
    if (!sil::writeFileAtomically(out_dir + "/summary.json", j.dump(2) + "\n")) {
        std::cerr << "rigidlift-sim: " << out_dir << "/summary.json: write failed\n";
    }
    std::cout << j.dump(2) << "\n";
    if (summary.crashed) {
        std::cerr << "rigidlift-sim: " << scenario.name << ": crashed at t = " << summary.sim_time_s
                  << " s: " << summary.crash_reason << "\n";
        return 1;
    }
    if (summary.failed) {
        std::cerr << "rigidlift-sim: " << scenario.name << ": failed: " << summary.failed_reason
                  << "\n";
        return kExitFailed;
    }
    return 0;
}

int lockstep(const BoardConfig& board, const sil::Scenario& scenario, std::uint64_t seed,
             const std::string& out_dir, bool can_log) {
    if (!makeDirectory(out_dir)) return kExitBadInput;
    CsvWriter log(out_dir + "/log.csv");
    if (!log.ok()) {
        std::cerr << "rigidlift-sim: " << out_dir << "/log.csv: cannot open for writing\n";
        return kExitBadInput;
    }
    sil::LockstepSim sim(board, scenario, seed);
    std::string error;
    if (can_log && !sim.logBuses(out_dir, error)) {
        std::cerr << "rigidlift-sim: " << error << "\n";
        return kExitBadInput;
    }
    if (!sim.logConsole(out_dir, error)) {
        std::cerr << "rigidlift-sim: " << error << "\n";
        return kExitBadInput;
    }
    sil::LockstepSim::writeHeader(log, board);
    const sil::SimSummary summary = sim.run(&log);
    if (!log.close()) std::cerr << "rigidlift-sim: warning: write error on log.csv\n";
    if (!sim.closeBusLogs()) std::cerr << "rigidlift-sim: warning: write error on a can-ID.log\n";
    return report(summary, scenario, board, seed, out_dir);
}

int serve(const BoardConfig& board, const sil::Scenario& scenario, std::uint64_t seed, int port,
          const std::string& out_dir) {
    std::unique_ptr<CsvWriter> log;
    if (!out_dir.empty()) {
        if (!makeDirectory(out_dir)) return kExitBadInput;
        log = std::make_unique<CsvWriter>(out_dir + "/world.csv");
        if (!log->ok()) {
            std::cerr << "rigidlift-sim: " << out_dir << "/world.csv: cannot open for writing\n";
            return kExitBadInput;
        }
        sil::WorldServer::writeHeader(*log);
    }
    sil::WorldServer server(board, scenario, seed, port);
    struct sigaction sa {};
    sa.sa_handler = onSignal;
    sigemptyset(&sa.sa_mask);
    ::sigaction(SIGINT, &sa, nullptr);
    ::sigaction(SIGTERM, &sa, nullptr);
    std::cerr << "rigidlift-sim --serve: " << scenario.name << " on 127.0.0.1, world port " << port
              << ", waiting for the ground station's start\n";
    // Past the scenario's end the world keeps serving while the vehicles may
    // still be landing (SIGTERM lands them): until shutdown_landing has passed.
    server.run(scenario.duration + board.timeouts.shutdown_landing + 5.0, g_stop, log.get());
    if (log && !log->close()) std::cerr << "rigidlift-sim: warning: write error on world.csv\n";
    std::cout << server.summaryLine() << "\n";
    return server.world().crashed() ? 1 : 0;
}

int merge(const BoardConfig& board, const sil::Scenario& scenario, std::uint64_t seed,
          const std::string& world_log, const std::string& flight_log, const std::string& out_dir) {
    if (!makeDirectory(out_dir)) return kExitBadInput;
    const sil::MergeResult r =
        sil::mergeLogs(board, scenario, world_log, flight_log, out_dir + "/log.csv");
    std::cerr << "rigidlift-sim --merge: " << r.flight_rows - r.skipped_rows << " of "
              << r.flight_rows << " flight rows inside the world's run\n";
    return report(r.summary, scenario, board, seed, out_dir);
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "Software-in-the-loop simulation of a rigidlift team: lockstep, or the live "
        "SIL's world server and log merge"};
    app.footer(
        "Exit status: 0 completed, 1 crashed or diverged, 2 bad input, 3 failed (not crashed, "
        "but the scenario asked for a flight and the team never took off or the leader never "
        "reached flying mode; summary.json's failed_reason says which).");
    std::string board_path, scenario_path, out_dir, world_log, flight_log;
    std::vector<std::string> settings;
    std::int64_t seed = -1;
    int port = 20000;
    bool serve_mode = false, merge_mode = false, check_only = false;
    std::string can_log = "on";
    app.add_option("--board", board_path, "team file (board/*.toml)")->required();
    app.add_option("--scenario", scenario_path, "scenario file (board/scenarios/*.toml)")
        ->required();
    app.add_option("--out", out_dir,
                   "output directory (log.csv, summary.json; world.csv with --serve)");
    app.add_option("--seed", seed, "random seed (default: the scenario's)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--set", settings,
                   "sim.KEY=VALUE: override a world parameter of the scenario's [sim] table "
                   "(repeatable; applied after the table, same keys and ranges)")
        ->take_all();
    app.add_option("--can-log", can_log,
                   "write each vehicle's CAN bus to OUT/can-ID.log (candump -l format): on "
                   "(the default for one run) or off (what campaigns pass)")
        ->check(CLI::IsMember({"on", "off"}));
    app.add_flag("--check", check_only,
                 "only load and check the board, the scenario and the --set values (exit 0 or 2)");
    app.add_flag("--serve", serve_mode, "serve the world to live SIL processes in real time");
    app.add_option("--port", port, "--serve: the loopback map's world port P")
        ->check(CLI::Range(1024, kHighestWorldPort));
    app.add_flag("--merge", merge_mode, "merge world.csv and the leader's flight.csv");
    app.add_option("--world-log", world_log, "--merge: world.csv of rigidlift-sim --serve");
    app.add_option("--flight-log", flight_log, "--merge: the leader's flight.csv");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : kExitBadInput;
    }
    if (serve_mode && merge_mode) {
        std::cerr << "rigidlift-sim: --serve and --merge exclude each other\n";
        return kExitBadInput;
    }
    if (!serve_mode && !check_only && out_dir.empty()) {
        std::cerr << "rigidlift-sim: --out is required\n";
        return kExitBadInput;
    }
    if (merge_mode && (world_log.empty() || flight_log.empty())) {
        std::cerr << "rigidlift-sim: --merge needs --world-log and --flight-log\n";
        return kExitBadInput;
    }
    try {
        const BoardConfig board = loadBoardConfig(board_path);
        std::vector<int> ids;
        for (int i = 0; i < board.vehicle_count; ++i) ids.push_back(board.vehicles[i].id);
        sil::Scenario scenario = sil::loadScenario(scenario_path, ids);
        for (const std::string& setting : settings) sil::applySimSetting(setting, scenario.sim);
        const std::uint64_t used_seed =
            seed >= 0 ? static_cast<std::uint64_t>(seed) : scenario.seed;
        if (!merge_mode) requireHover(board);  // a team that cannot hover is not flown
        if (check_only) return 0;
        if (serve_mode) return serve(board, scenario, used_seed, port, out_dir);
        if (merge_mode) return merge(board, scenario, used_seed, world_log, flight_log, out_dir);
        return lockstep(board, scenario, used_seed, out_dir, can_log == "on");
    } catch (const ConfigError& e) {
        std::cerr << "rigidlift-sim: " << e.what() << "\n";
        return kExitBadInput;
    }
}
