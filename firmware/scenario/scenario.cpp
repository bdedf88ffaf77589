#include "firmware/scenario/scenario.hpp"

#include <algorithm>
#include <cstdio>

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

// "10 s": a scenario time in the messages.
std::string seconds(double t) {
    char text[32];
    std::snprintf(text, sizeof text, "%g s", t);
    return text;
}

// The reference is sampled once a 1 kHz tick: a segment shorter than that is
// never seen inside, and its shape divides by its length (up to its cube).
constexpr double kMinSegment = 0.001;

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
    s.duration = root.number("duration", Range::leftOpen(0.0, kMaxScenarioDuration));
    s.seed = root.has("seed") ? static_cast<std::uint64_t>(root.integer("seed", 0, INT64_MAX)) : 1;
    if (root.has("auto_takeoff")) s.auto_takeoff = root.boolean("auto_takeoff");

    TomlFields start = root.table("start");
    s.start_position = start.vector<3>("position");
    s.start_yaw = start.number("yaw", 0.0, Range::closed(-M_PI, M_PI));
    start.finish();

    // Every time of the file is checked against `duration`: what would start
    // at or after the end never happens, and is refused rather than dropped.
    const std::string ends = "the scenario ends at duration = " + seconds(s.duration);
    double previous_t = 0.0;
    for (TomlFields& sp : root.tableArray("setpoint")) {
        control::Setpoint p;
        // A ramp (linear, minjerk) arriving at the end still shapes the flight
        // before it: t = duration is allowed, later is not.
        p.t = sp.number("t", Range::nonNegative());
        if (!(p.t > previous_t)) {
            sp.fail("t",
                    "setpoint times must increase (previous " + std::to_string(previous_t) + ")");
        }
        if (p.t > s.duration)
            sp.fail("t", "must be in (0, " + seconds(s.duration) + "] (got " + seconds(p.t) +
                             "): " + ends + ", and this setpoint would never be reached");
        if (p.t - previous_t < kMinSegment)
            sp.fail("t", "must be at least 1 ms after the previous setpoint (" +
                             seconds(previous_t) + "): the reference is sampled once a tick");
        previous_t = p.t;
        p.position = sp.vector<3>("position");
        p.yaw = sp.number("yaw", Range::closed(-4 * M_PI, 4 * M_PI));
        const std::string shape = sp.string("shape", {"step", "linear", "minjerk"});
        p.shape = shape == "step"     ? control::SetpointShape::kStep
                  : shape == "linear" ? control::SetpointShape::kLinear
                                      : control::SetpointShape::kMinJerk;
        // A step happens at its t: at the end it never does.
        if (p.shape == control::SetpointShape::kStep && p.t >= s.duration)
            sp.fail("t", "a step setpoint must be before the end, in (0, " + seconds(s.duration) +
                             ") (got " + seconds(p.t) + "): " + ends +
                             ", and the step would never happen");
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
        if (dist.from >= s.duration)
            d.fail("from", "must be in [0, " + seconds(s.duration) + ") (got " +
                               seconds(dist.from) + "): " + ends +
                               ", and the disturbance would never happen");
        // Past the end a disturbance is simply cut off; the cap keeps `to` a time.
        dist.to = d.number("to", Range::closed(0.0, kMaxScenarioDuration));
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
        if (event.t >= s.duration)
            ev.fail("t", "must be in [0, " + seconds(s.duration) + ") (got " + seconds(event.t) +
                             "): " + ends + ", and event \"" + kind + "\" would never happen");
        const EventName* spec = nullptr;
        for (const EventName& e : kEventNames) {
            if (kind == e.name) spec = &e;
        }
        event.kind = spec->kind;
        if (spec->has_duration) {
            // A fault may outlast the flight (cut off at its end); capped at the
            // longest scenario, so t + duration stays a time in nanoseconds.
            event.duration = ev.number("duration", Range::leftOpen(0.0, kMaxScenarioDuration));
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
        // At t = duration the flight is over: the line would never be typed.
        line.t = c.number("t", Range{0.0, s.duration, true, false});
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

control::Trajectory scenarioTrajectory(const Scenario& scenario, double corner_blend) noexcept {
    control::Trajectory t(scenario.start_position, scenario.start_yaw);
    for (const control::Setpoint& s : scenario.setpoints) t.add(s);
    t.setCornerBlend(corner_blend);
    return t;
}

}  // namespace rigidlift::firmware::scenario
