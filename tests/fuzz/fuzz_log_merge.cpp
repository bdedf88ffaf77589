// The live SIL's CSV merge (firmware/sil/log_merge): world.csv and the
// leader's flight.csv as a killed, full-disk or foreign process may leave
// them. The input is world.csv's text, a NUL byte, then flight.csv's, merged
// for board/qdrone-pair.toml and board/scenarios/live-hover.toml into
// /dev/null. Bad input must be a ConfigError naming one of the two files (any
// other exception escapes and libFuzzer reports it); a merge that succeeds
// has skipped no more rows than it read and scored finite figures.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/sil/log_merge.hpp"
#include "firmware/sil/scenario.hpp"
#include "fuzz_check.hpp"

namespace fw = rigidlift::firmware;

namespace {

const fw::BoardConfig& board() {
    static const fw::BoardConfig b =
        fw::loadBoardConfig(std::string(RIGIDLIFT_SOURCE_DIR) + "/board/qdrone-pair.toml");
    return b;
}
const fw::sil::Scenario& scenario() {
    static const fw::sil::Scenario s = fw::sil::loadScenario(
        std::string(RIGIDLIFT_SOURCE_DIR) + "/board/scenarios/live-hover.toml", {1, 2});
    return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view all(reinterpret_cast<const char*>(data), size);
    const std::size_t nul = all.find('\0');
    const std::string world(all.substr(0, nul));
    const std::string flight(nul == std::string_view::npos ? std::string_view()
                                                           : all.substr(nul + 1));
    try {
        const fw::sil::MergeResult r = fw::sil::mergeLogTexts(
            board(), scenario(), world, "world.csv", flight, "flight.csv", "/dev/null");
        RIGIDLIFT_FUZZ_CHECK(r.skipped_rows >= 0 && r.skipped_rows <= r.flight_rows,
                             "more rows skipped than read");
        RIGIDLIFT_FUZZ_CHECK(
            std::isfinite(r.summary.sim_time_s) && std::isfinite(r.summary.wall_time_s),
            "a merge that scored a non-finite time");
    } catch (const fw::ConfigError& e) {
        const std::string_view what(e.what());
        RIGIDLIFT_FUZZ_CHECK(what.substr(0, 9) == "world.csv" ||
                                 what.substr(0, 10) == "flight.csv" ||
                                 what.substr(0, 9) == "/dev/null",
                             "an error that names neither file");
    }
    return 0;
}
