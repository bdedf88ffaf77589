// rigidlift-inspect BOARD.toml: print the team model and allocation as JSON.
// Exit 0 on success, 2 on a bad board file (message on stderr).
#include <iostream>

#include <CLI/CLI.hpp>

#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/parameters.hpp"
#include "firmware/config/team_report.hpp"

int main(int argc, char** argv) {
    using namespace rigidlift::firmware;
    CLI::App app{"Print a team file's model, allocation and stability report as JSON"};
    std::string board;
    bool params_markdown = false;
    app.add_option("board", board, "team file (board/*.toml)");
    app.add_flag("--params-markdown", params_markdown,
                 "print the parameter reference table (Markdown, for the README) and exit");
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
        std::cout << teamReport(config).dump(2) << "\n";
        return 0;
    } catch (const ConfigError& e) {
        std::cerr << "rigidlift-inspect: " << e.what() << "\n";
        return kExitBadInput;
    }
}
