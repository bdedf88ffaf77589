#include "firmware/config/reference_config.hpp"

#include "firmware/config/board_config.hpp"
#include "firmware/config/toml_fields.hpp"

namespace rigidlift::firmware {

void readReference(TomlFields& root, BoardConfig& config) {
    auto table = root.optionalTable("reference");
    if (!table) return;
    config.reference.corner_blend =
        table->number("corner_blend", 0.0, Range::closed(0.0, kMaxCornerBlend));
    table->finish();
}

}  // namespace rigidlift::firmware
