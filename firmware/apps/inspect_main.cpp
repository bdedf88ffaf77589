// rigidlift-inspect BOARD.toml: print the team model and allocation as JSON.
// rigidlift-inspect BOARD.toml --service-env (--vehicle ID | --vehicle-file F):
// check the team file and this board's vehicle id as rigidlift-fw would, and
// print the settings the service applies before starting it (KEY=VALUE lines,
// firmware/service/rigidlift-prestart). It also reads the team key file as
// rigidlift-fw would (network.key_file, or --key-file) and refuses a missing
// or world-readable one; the lines then name the file and its fingerprint.
// Exit 0 on success, 2 on a bad board file or id, a refused key file, or a
// board whose report would hold a non-finite number (message on stderr).
#include <iostream>

#include <CLI/CLI.hpp>

#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/parameters.hpp"
#include "firmware/config/service_env.hpp"
#include "firmware/config/team_key.hpp"
#include "firmware/config/team_report.hpp"

int main(int argc, char** argv) {
    using namespace rigidlift::firmware;
    CLI::App app{"Print a team file's model, allocation and stability report as JSON"};
    std::string board;
    bool params_markdown = false;
    bool service_env = false;
    int vehicle_id = 0;
    std::string vehicle_file, key_file;
    app.add_option("board", board, "team file (board/*.toml)");
    app.add_flag("--params-markdown", params_markdown,
                 "print the parameter reference table (Markdown, for the README) and exit");
    app.add_flag("--service-env", service_env,
                 "check the team file and the vehicle's id, print the service's settings");
    auto* id_option = app.add_option("--vehicle", vehicle_id, "the vehicle's id (--service-env)")
                          ->check(CLI::Range(1, 65535));
    auto* file_option =
        app.add_option("--vehicle-file", vehicle_file, "file holding the id (--service-env)");
    id_option->excludes(file_option);
    app.add_option("--key-file", key_file,
                   "the team key file to check (--service-env; default: the team file's "
                   "network.key_file)");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : kExitBadInput;
    }
    if (params_markdown) {
        std::cout << parameterReferenceMarkdown();
        return 0;
    }
    if (board.empty()) {
        std::cerr << "rigidlift-inspect: a board file is required (see --help)\n";
        return kExitBadInput;
    }
    try {
        const BoardConfig config = loadBoardConfig(board);
        if (service_env) {
            if (id_option->count() == 0 && file_option->count() == 0) {
                std::cerr << "rigidlift-inspect: --service-env needs --vehicle or --vehicle-file\n";
                return kExitBadInput;
            }
            if (id_option->count() == 0) vehicle_id = readVehicleIdFile(vehicle_file);
            const std::string settings = serviceEnvironment(config, vehicle_id);
            const std::string key_path = key_file.empty() ? config.network.key_file : key_file;
            const link::TeamKey key = readTeamKeyFile(key_path);
            std::cout << settings << "RIGIDLIFT_KEY_FILE=" << key_path
                      << "\nRIGIDLIFT_KEY_FINGERPRINT=" << teamKeyFingerprint(key) << "\n";
            return 0;
        }
        const nlohmann::json report = teamReport(config);
        // A NaN or inf would print as null with exit 0: refuse the board instead.
        if (const std::string bad = nonFiniteReportValue(report); !bad.empty()) {
            std::cerr << "rigidlift-inspect: " << board << ": " << bad
                      << ": the board's values make a derived value overflow\n";
            return kExitBadInput;
        }
        std::cout << report.dump(2) << "\n";
        return 0;
    } catch (const ConfigError& e) {
        std::cerr << "rigidlift-inspect: " << e.what() << "\n";
        return kExitBadInput;
    }
}
