// rigidlift-keygen PATH: make a new team key (firmware/config/team_key.hpp)
// and write it to PATH, mode 0600, never over an existing file. Prints the
// path and the key's fingerprint (which two hosts compare to know they hold
// the same key), never the key. Generate one per team, copy it to every
// vehicle (scripts/flash --key) and the ground station: docs/service.md,
// "The team key".
// Exit 0 written, 2 when PATH exists or cannot be written (message on stderr).
#include <iostream>

#include <CLI/CLI.hpp>

#include "firmware/config/config_error.hpp"
#include "firmware/config/team_key.hpp"

int main(int argc, char** argv) {
    using namespace rigidlift::firmware;
    CLI::App app{"Write a new rigidlift team key file (mode 0600; never overwrites)",
                 "rigidlift-keygen"};
    std::string path;
    app.add_option("path", path, "the key file to create (e.g. team.key)")->required();
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : kExitBadInput;
    }
    try {
        const rigidlift::firmware::link::TeamKey key = randomTeamKey();
        writeNewTeamKeyFile(path, key);
        std::cout << path << ": new team key, fingerprint " << teamKeyFingerprint(key) << "\n";
        return 0;
    } catch (const ConfigError& e) {
        std::cerr << "rigidlift-keygen: " << e.what() << "\n";
        return kExitBadInput;
    } catch (const std::exception& e) {
        std::cerr << "rigidlift-keygen: " << e.what() << "\n";
        return 1;
    }
}
