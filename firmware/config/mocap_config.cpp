#include "firmware/config/mocap_config.hpp"

#include <cmath>

#include "firmware/config/board_config.hpp"
#include "firmware/config/toml_fields.hpp"

namespace rigidlift::firmware {

// A tracked rigid body further than this from C is a typing error (the
// payloads here are about a metre across).
constexpr double kMaxMarkerOffset = 5.0;  // m

void readMocap(TomlFields& root, BoardConfig& config) {
    auto table = root.optionalTable("mocap");
    if (!table) return;
    MocapConfig& m = config.mocap;
    m.present = true;
    m.axes = table->string("axes", {"z-up", "y-up"}) == "y-up" ? MocapAxes::kYUp : MocapAxes::kZUp;
    m.marker_offset = table->vector<3>("marker_offset", control::Vec3::Zero(),
                                       Range::closed(-kMaxMarkerOffset, kMaxMarkerOffset));
    m.yaw_offset = table->number("yaw_offset", 0.0, Range::closed(-M_PI, M_PI));
    table->finish();
}

const char* mocapAxesName(MocapAxes axes) noexcept {
    return axes == MocapAxes::kYUp ? "y-up" : "z-up";
}

}  // namespace rigidlift::firmware
