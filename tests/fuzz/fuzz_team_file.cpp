// Team files (firmware/config): what an operator (or a broken copy) can put
// in board/*.toml. Bad input must be a ConfigError naming the file (any other
// exception escapes and libFuzzer reports it); a file that loads names one
// leader among 1..kMaxVehicles vehicles.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "fuzz_check.hpp"

namespace fw = rigidlift::firmware;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    try {
        const fw::BoardConfig b = fw::parseBoardConfig(text, "fuzz.toml");
        RIGIDLIFT_FUZZ_CHECK(
            b.vehicle_count >= 1 && b.vehicle_count <= rigidlift::control::kMaxVehicles,
            "a team of an impossible size");
        RIGIDLIFT_FUZZ_CHECK(b.leader_index >= 0 && b.leader_index < b.vehicle_count,
                             "a leader outside the team");
        RIGIDLIFT_FUZZ_CHECK(b.text == text, "the hashed text is not the file's");
    } catch (const fw::ConfigError& e) {
        RIGIDLIFT_FUZZ_CHECK(std::string_view(e.what()).substr(0, 9) == "fuzz.toml",
                             "an error that does not name the file");
    }
    return 0;
}
