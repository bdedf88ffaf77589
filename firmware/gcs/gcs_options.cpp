#include "firmware/gcs/gcs_options.hpp"

#include <CLI/CLI.hpp>

#include "firmware/config/config_error.hpp"
#include "hal/linux/udp_link.hpp"

namespace rigidlift::firmware {
namespace {

GcsOptionsResult failed(const std::string& why) {
    GcsOptionsResult r;
    r.exit_code = kExitBadInput;
    r.message = "rigidlift-gcs: " + why;
    return r;
}

constexpr const char* kMocapSources =
    "available: world (the live SIL's world, with --world HOST:PORT), none (no motion "
    "capture); a rig client (NatNet, VRPN) is not implemented yet";

}  // namespace

GcsOptionsResult parseGcsOptions(const std::vector<std::string>& args) {
    CLI::App app{
        "rigidlift ground station: streams motion capture and the reference to the "
        "leader at 100 Hz, sends its commands and shows its telemetry",
        "rigidlift-gcs"};
    GcsOptionsResult result;
    GcsOptions& o = result.options;
    std::string mocap, world;
    app.add_option("--board", o.board, "team file (board/*.toml)")->required();
    app.add_option("--scenario", o.scenario,
                   "play this scenario's operator (board/scenarios/*.toml); default: a prompt");
    app.add_option("--leader", o.leader, "HOST:PORT of the leader (default: the team file's)");
    app.add_option("--mocap", mocap,
                   "motion-capture source: world|none (default: world with --world)");
    app.add_option("--world", world, "HOST:PORT of the live SIL's world (rigidlift-sim --serve)");
    app.add_option("--status-period", o.status_period,
                   "seconds between telemetry lines, 0: none (default 1)");
    app.add_option("--key-file", o.key_file,
                   "the team key file (default: the team file's network.key_file, "
                   "/etc/rigidlift/team.key)");
    // CLI11 takes the arguments without the program name, last one first.
    std::vector<std::string> reversed(args.rbegin(), args.rend());
    try {
        app.parse(reversed);
    } catch (const CLI::CallForHelp&) {
        result.message = app.help();
        return result;
    } catch (const CLI::ParseError& e) {
        return failed(e.what());
    }
    std::string error;
    if (!world.empty()) {
        const std::optional<LoopbackMap> map = parseWorldOption(world, error);
        if (!map) return failed(error);
        o.world_given = true;
        o.world = *map;
    }
    if (!o.leader.empty() && !hal::linux_board::parseSocketAddress(o.leader, error)) {
        return failed("--leader " + error);
    }
    if (mocap.empty()) {
        if (!o.world_given) {
            return failed(
                "--mocap: without --world there is no motion-capture source to default to (" +
                std::string(kMocapSources) + ")");
        }
        o.mocap = MocapKind::kWorld;
    } else if (mocap == "world") {
        if (!o.world_given) return failed("--mocap world needs --world HOST:PORT");
        o.mocap = MocapKind::kWorld;
    } else if (mocap == "none") {
        o.mocap = MocapKind::kNone;
    } else {
        return failed("--mocap " + mocap + ": unknown motion-capture source; " + kMocapSources);
    }
    if (!(o.status_period >= 0.0 && o.status_period <= 3600.0)) {
        return failed("--status-period " + std::to_string(o.status_period) +
                      ": must be in [0, 3600] s");
    }
    result.run = true;
    return result;
}

}  // namespace rigidlift::firmware
