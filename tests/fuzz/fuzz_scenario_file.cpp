// Scenario files (firmware/scenario, and sil/'s [sim] table): what
// board/scenarios/*.toml can hold, read for a team of vehicles 1 and 2 (the
// pair boards). Bad input must be a ConfigError naming the file; a scenario
// that loads has a positive finite duration and its events and console lines
// in time order within it.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "firmware/config/config_error.hpp"
#include "firmware/sil/scenario.hpp"
#include "fuzz_check.hpp"

namespace fw = rigidlift::firmware;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    static const std::vector<int> kIds = {1, 2};
    try {
        const fw::sil::Scenario s = fw::sil::parseScenario(text, "fuzz.toml", kIds);
        RIGIDLIFT_FUZZ_CHECK(std::isfinite(s.duration) && s.duration > 0.0,
                             "a scenario without a positive finite duration");
        for (std::size_t k = 1; k < s.events.size(); ++k)
            RIGIDLIFT_FUZZ_CHECK(s.events[k - 1].t <= s.events[k].t, "events out of time order");
        for (std::size_t k = 1; k < s.console.size(); ++k)
            RIGIDLIFT_FUZZ_CHECK(s.console[k - 1].t <= s.console[k].t,
                                 "console lines out of time order");
        for (const auto& line : s.console)
            RIGIDLIFT_FUZZ_CHECK(line.line.size() <= 256, "a console line over 256 characters");
    } catch (const fw::ConfigError& e) {
        RIGIDLIFT_FUZZ_CHECK(std::string_view(e.what()).substr(0, 9) == "fuzz.toml",
                             "an error that does not name the file");
    }
    return 0;
}
