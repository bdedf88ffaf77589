#include "firmware/scenario/scenario.hpp"

#include <algorithm>

#include "firmware/config/config_error.hpp"
#include "firmware/config/toml_fields.hpp"

namespace rigidlift::firmware::scenario {
namespace {

struct EventName {
    const char* name;
    EventKind kind;
    bool per_vehicle;
    bool has_duration;
    bool has_rotor = false;  // a `rotor` key, 1..4
    bool has_scale = false;  // a `scale` key, 0..1
};

constexpr EventName kEventNames[] = {
    {"arm", EventKind::kArm, false, false},
    {"takeoff", EventKind::kTakeoff, false, false},
    {"land", EventKind::kLand, false, false},
    {"disarm", EventKind::kDisarm, false, false},
    {"kill", EventKind::kKill, false, false},
    {"mocap_dropout", EventKind::kMocapDropout, false, true},
    {"follower_link_loss", EventKind::kFollowerLinkLoss, true, true},
    {"ground_link_loss", EventKind::kGroundLinkLoss, false, true},
    {"imu_fault", EventKind::kImuFault, true, true},
    {"imu_stuck", EventKind::kImuStuck, true, true},
    {"esc_silent", EventKind::kEscSilent, true, true, true},
    {"rotor_thrust", EventKind::kRotorThrust, true, true, true, true},
};

}  // namespace

const char* eventKindName(EventKind kind) noexcept {
    for (const EventName& e : kEventNames) {
        if (e.kind == kind) return e.name;
    }
    return "unknown";
}

Scenario parseScenario(const std::string& text, const std::string& source_name,
                       const std::vector<int>& vehicle_ids, const SimTableReader& sim_reader) {
    const toml::table root_table = parseTomlText(text, source_name);
    TomlFields root(root_table, source_name, "");
    Scenario s;
    s.file = source_name;
    const std::int64_t schema = root.integer("schema", 0, 1000000);
    if (schema != 1)
        root.fail("schema", "unsupported schema " + std::to_string(schema) +
                                " (this simulator reads schema 1)");
    s.name = root.string("name");
    s.duration = root.number("duration", Range::leftOpen(0.0, 24 * 3600.0));
    s.seed = root.has("seed") ? static_cast<std::uint64_t>(root.integer("seed", 0, INT64_MAX)) : 1;
    if (root.has("auto_takeoff")) s.auto_takeoff = root.boolean("auto_takeoff");

    TomlFields start = root.table("start");
    s.start_position = start.vector<3>("position");
    s.start_yaw = start.number("yaw", 0.0, Range::closed(-M_PI, M_PI));
    start.finish();

    double previous_t = 0.0;
    for (TomlFields& sp : root.tableArray("setpoint")) {
        control::Setpoint p;
        p.t = sp.number("t", Range::nonNegative());
        if (!(p.t > previous_t)) {
            sp.fail("t",
                    "setpoint times must increase (previous " + std::to_string(previous_t) + ")");
        }
        previous_t = p.t;
        p.position = sp.vector<3>("position");
        p.yaw = sp.number("yaw", Range::closed(-4 * M_PI, 4 * M_PI));
        const std::string shape = sp.string("shape", {"step", "linear", "minjerk"});
        p.shape = shape == "step"     ? control::SetpointShape::kStep
                  : shape == "linear" ? control::SetpointShape::kLinear
                                      : control::SetpointShape::kMinJerk;
        sp.finish();
        if (static_cast<int>(s.setpoints.size()) >= control::kMaxSetpoints) {
            sp.fail("", "at most " + std::to_string(control::kMaxSetpoints) +
                            " setpoints are supported");
        }
        s.setpoints.push_back(p);
    }

    if (auto sim = root.optionalTable("sim")) {
        if (sim_reader) sim_reader(*sim);
    }

    for (TomlFields& d : root.tableArray("disturbance")) {
        Disturbance dist;
        dist.from = d.number("from", Range::nonNegative());
        dist.to = d.number("to", Range::nonNegative());
        if (!(dist.to > dist.from)) d.fail("to", "must be after `from`");
        dist.force = d.vector<3>("force", control::Vec3::Zero(), Range::closed(-1000, 1000));
        dist.torque = d.vector<3>("torque", control::Vec3::Zero(), Range::closed(-100, 100));
        d.finish();
        s.disturbances.push_back(dist);
    }

    std::vector<std::string> names;
    for (const EventName& e : kEventNames) names.emplace_back(e.name);
    for (TomlFields& ev : root.tableArray("event")) {
        ScenarioEvent event;
        event.t = ev.number("t", Range::nonNegative());
        const std::string kind = ev.string("kind", names);
        const EventName* spec = nullptr;
        for (const EventName& e : kEventNames) {
            if (kind == e.name) spec = &e;
        }
        event.kind = spec->kind;
        if (spec->has_duration) {
            event.duration = ev.number("duration", Range::positive());
        } else if (ev.has("duration")) {
            event.duration = ev.number("duration", Range::closed(0.0, 0.0));
        }
        if (spec->per_vehicle) {
            event.vehicle = static_cast<int>(ev.integer("vehicle", 1, 65535));
            if (std::find(vehicle_ids.begin(), vehicle_ids.end(), event.vehicle) ==
                vehicle_ids.end()) {
                ev.fail("vehicle", "no vehicle with id " + std::to_string(event.vehicle) +
                                       " in the board file");
            }
        } else if (ev.has("vehicle")) {
            ev.fail("vehicle",
                    "event \"" + kind + "\" concerns the whole team and takes no vehicle");
        }
        if (spec->has_rotor) {
            event.rotor = static_cast<int>(ev.integer("rotor", 1, 4)) - 1;
        } else if (ev.has("rotor")) {
            ev.fail("rotor", "event \"" + kind + "\" concerns no single rotor");
        }
        if (spec->has_scale) {
            // A rotor that gives more than its model's thrust is no fault;
            // 0 is a lost propeller.
            event.scale = ev.number("scale", Range::closed(0.0, 1.0));
        } else if (ev.has("scale")) {
            ev.fail("scale", "event \"" + kind + "\" takes no scale");
        }
        ev.finish();
        s.events.push_back(event);
    }
    std::stable_sort(s.events.begin(), s.events.end(),
                     [](const ScenarioEvent& a, const ScenarioEvent& b) { return a.t < b.t; });
    for (TomlFields& c : root.tableArray("console")) {
        ConsoleLine line;
        line.t = c.number("t", Range::closed(0.0, s.duration));
        line.line = c.string("line");
        if (line.line.empty() || line.line.size() > 256)
            c.fail("line", "must hold 1 to 256 characters (a console line)");
        for (char ch : line.line) {
            if (ch < 0x20 || ch > 0x7E) c.fail("line", "must be printable ASCII (a console line)");
        }
        c.finish();
        s.console.push_back(line);
    }
    std::stable_sort(s.console.begin(), s.console.end(),
                     [](const ConsoleLine& a, const ConsoleLine& b) { return a.t < b.t; });
    root.finish();
    return s;
}

Scenario loadScenario(const std::string& path, const std::vector<int>& vehicle_ids,
                      const SimTableReader& sim) {
    return parseScenario(readConfigFile(path), path, vehicle_ids, sim);
}

}  // namespace rigidlift::firmware::scenario
