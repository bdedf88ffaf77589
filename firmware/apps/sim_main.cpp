// rigidlift-sim --board BOARD.toml --scenario SCENARIO.toml --out DIR [--seed N]
// Flies every vehicle's firmware in lockstep with the host world. Exit 0 when
// the scenario completed, 1 when the team crashed or diverged, 2 on bad input.
#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "firmware/board_config.hpp"
#include "firmware/config_error.hpp"
#include "firmware/sil/lockstep_sim.hpp"
#include "firmware/sil/summary_file.hpp"

int main(int argc, char** argv) {
    using namespace rigidlift::firmware;
    CLI::App app{"Lockstep software-in-the-loop simulation of a rigidlift team"};
    std::string board_path, scenario_path, out_dir;
    std::int64_t seed = -1;
    app.add_option("--board", board_path, "team file (board/*.toml)")->required();
    app.add_option("--scenario", scenario_path, "scenario file (board/scenarios/*.toml)")
        ->required();
    app.add_option("--out", out_dir, "output directory (log.csv, summary.json)")->required();
    app.add_option("--seed", seed, "random seed (default: the scenario's)")
        ->check(CLI::NonNegativeNumber);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : kExitBadInput;
    }
    try {
        const BoardConfig board = loadBoardConfig(board_path);
        std::vector<int> ids;
        for (int i = 0; i < board.vehicle_count; ++i) ids.push_back(board.vehicles[i].id);
        const sil::Scenario scenario = sil::loadScenario(scenario_path, ids);
        const std::uint64_t used_seed =
            seed >= 0 ? static_cast<std::uint64_t>(seed) : scenario.seed;
        if (::mkdir(out_dir.c_str(), 0755) != 0 && errno != EEXIST) {
            std::cerr << "rigidlift-sim: " << out_dir
                      << ": cannot create directory: " << std::strerror(errno) << "\n";
            return kExitBadInput;
        }
        CsvWriter log(out_dir + "/log.csv");
        if (!log.ok()) {
            std::cerr << "rigidlift-sim: " << out_dir << "/log.csv: cannot open for writing\n";
            return kExitBadInput;
        }
        sil::LockstepSim sim(board, scenario, used_seed);
        sil::LockstepSim::writeHeader(log, board);
        const sil::SimSummary summary = sim.run(&log);
        if (!log.close()) std::cerr << "rigidlift-sim: warning: write error on log.csv\n";
        const nlohmann::json j = sil::summaryJson(summary, scenario, board, used_seed);
        if (!sil::writeFileAtomically(out_dir + "/summary.json", j.dump(2) + "\n")) {
            std::cerr << "rigidlift-sim: " << out_dir << "/summary.json: write failed\n";
        }
        std::cout << j.dump(2) << "\n";
        if (summary.crashed) {
            std::cerr << "rigidlift-sim: " << scenario.name
                      << ": crashed at t = " << summary.sim_time_s << " s: " << summary.crash_reason
                      << "\n";
            return 1;
        }
        return 0;
    } catch (const ConfigError& e) {
        std::cerr << "rigidlift-sim: " << e.what() << "\n";
        return kExitBadInput;
    }
}
