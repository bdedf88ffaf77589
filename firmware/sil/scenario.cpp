#include "firmware/sil/scenario.hpp"

#include "firmware/config/config_error.hpp"
#include "firmware/config/toml_fields.hpp"
#include "firmware/sil/sim_overrides.hpp"

namespace rigidlift::firmware::sil {

Scenario parseScenario(const std::string& text, const std::string& source_name,
                       const std::vector<int>& vehicle_ids) {
    Scenario s;
    static_cast<scenario::Scenario&>(s) =
        scenario::parseScenario(text, source_name, vehicle_ids, [&](TomlFields& sim) {
            applySimOverrides(sim, s.sim);
            sim.finish();
        });
    return s;
}

Scenario loadScenario(const std::string& path, const std::vector<int>& vehicle_ids) {
    return parseScenario(readConfigFile(path), path, vehicle_ids);
}

}  // namespace rigidlift::firmware::sil
