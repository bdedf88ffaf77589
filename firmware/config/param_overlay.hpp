// The parameter overlay (issue 13, `save`): the tunable parameters of a team,
// saved beside its team file as NAME.params.toml and applied over it at boot.
//
// saveOverlay writes crash-safely: the whole text goes to a new temporary file
// in the overlay's directory, which is fsynced, renamed over the overlay, and
// the directory fsynced; a power loss leaves the old overlay or the new one.
// applyOverlay takes the overlay whole or not at all: any problem (a syntax
// error, a torn file, an unknown or boot-only key, a bad value, a set that
// fails checkParameterSet, a team file changed since the save) leaves the
// configuration untouched and the vehicle boots on its team file.
// docs/parameters.md ("Saving: the overlay") describes the format.
#pragma once

#include <string>

namespace rigidlift::firmware {

struct BoardConfig;

// NAME.params.toml beside NAME.toml; a path not ending in ".toml" gets
// ".params.toml" appended.
std::string overlayPathFor(const std::string& team_file_path);

// Writes every tunable parameter (ParamSpec::tunable()) of `config` to
// `overlay_path`, recording the team file it belongs to (config.file's
// basename and link::teamFileHash(config.text)). False with `error` naming the
// path and strerror when any step fails; no temporary file is left behind.
bool saveOverlay(const BoardConfig& config, const std::string& overlay_path, std::string& error);

struct OverlayResult {
    enum class Status {
        kAbsent,   // no overlay file: the team file stands (message empty)
        kApplied,  // every parameter of the overlay is in the configuration
        kIgnored,  // the overlay was rejected whole: the configuration is untouched
    };
    Status status = Status::kAbsent;
    std::string message;  // why it was ignored (file:line:column: key: reason), or what was applied
    int applied = 0;      // parameters applied (kApplied only)
};

// Applies the overlay at `overlay_path` over `config` (loaded from the team
// file), all of it or nothing. Never throws.
OverlayResult applyOverlay(const std::string& overlay_path, BoardConfig& config);

}  // namespace rigidlift::firmware
