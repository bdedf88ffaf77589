#include "firmware/config/board_config.hpp"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "firmware/config/config_error.hpp"
#include "firmware/config/parameters.hpp"
#include "firmware/config/toml_fields.hpp"

namespace rigidlift::firmware {
namespace {

void readVehicle(TomlFields& v, VehicleEntry& out) {
    out.id = static_cast<int>(v.integer("id", 1, 65535));
    out.role =
        v.string("role", {"leader", "follower"}) == "leader" ? Role::kLeader : Role::kFollower;
    out.position = v.vector<3>("position");
    // Mounting angles: |roll|, |pitch| < pi/2 keeps the thrust axis upward-ish; yaw any.
    out.attitude = v.vector<3>("attitude", Range::closed(-M_PI, M_PI));
    if (std::abs(out.attitude.x()) >= M_PI_2 || std::abs(out.attitude.y()) >= M_PI_2) {
        v.fail("attitude",
               "roll and pitch must be inside (-pi/2, pi/2): a vehicle mounted on its side or "
               "upside down cannot lift");
    }
    out.weight = v.vector<4>("weight", kAllocationWeight);  // the table's vehicleK.weight range
}

// The standard rates a USB-serial adapter and termios both know.
constexpr long long kConsoleBauds[] = {9600,   19200,  38400,  57600,  115200,
                                       230400, 460800, 500000, 576000, 921600};

void readConsole(TomlFields& root, ConsoleConfig& out) {
    auto table = root.optionalTable("console");
    if (!table) return;
    if (table->has("baud")) {
        const long long baud = table->integer("baud", 1, 10'000'000);
        bool standard = false;
        for (long long b : kConsoleBauds) standard = standard || b == baud;
        if (!standard)
            table->fail("baud",
                        "must be a standard rate: 9600, 19200, 38400, 57600, 115200, "
                        "230400, 460800, 500000, 576000 or 921600 (got " +
                            std::to_string(baud) + ")");
        out.baud = static_cast<int>(baud);
    }
    if (table->has("allow_flight_commands"))
        out.allow_flight_commands = table->boolean("allow_flight_commands");
    table->finish();
}

}  // namespace

const VehicleEntry* BoardConfig::findVehicle(int id) const {
    for (int i = 0; i < vehicle_count; ++i) {
        if (vehicles[i].id == id) return &vehicles[i];
    }
    return nullptr;
}

BoardConfig parseBoardConfig(std::string_view text, const std::string& source_name) {
    const toml::table root_table = parseTomlText(text, source_name);
    TomlFields root(root_table, source_name, "");
    BoardConfig cfg;
    cfg.file = source_name;

    const std::int64_t schema = root.integer("schema", 0, 1000000);
    if (schema != kBoardSchema) {
        root.fail("schema", "unsupported schema " + std::to_string(schema) +
                                " (this firmware reads schema " + std::to_string(kBoardSchema) +
                                ")");
    }
    cfg.name = root.string("name");
    if (cfg.name.empty()) root.fail("name", "must not be empty");

    control::TeamDescription& team = cfg.team;
    if (auto env = root.optionalTable("environment")) {
        team.gravity = env->number("gravity", 9.81, Range::positive());
        env->finish();
    }

    TomlFields payload = root.table("payload");
    // Masses divide (the ESO's 1/m, eq. 9; the poles of eq. 14): from 1 g, below
    // any airframe or payload, to 10 t, beyond any multirotor team.
    const Range mass_range = Range::closed(1e-3, 1e4);
    team.payload_mass = payload.number("mass", mass_range);
    team.payload_inertia = payload.inertia("inertia");
    team.payload_center = payload.vector<3>("center", control::Vec3::Zero(), Range{});
    payload.finish();

    TomlFields airframe = root.table("airframe");
    team.airframe_mass = airframe.number("mass", mass_range);
    team.airframe_inertia = airframe.inertia("inertia");
    team.max_thrust = airframe.number("max_thrust", Range::positive());
    readParameters(airframe, "airframe", cfg);
    airframe.finish();

    TomlFields control_table = root.table("control");
    cfg.allocation.epsilon = control_table.number("epsilon", Range::positive());
    cfg.allocation.delta = control_table.number("delta", kAllocationDelta);
    if (control_table.has("allocator")) {
        cfg.allocator = control_table.string("allocator", {"paper", "bounded"}) == "paper"
                            ? AllocatorKind::kPaper
                            : AllocatorKind::kBounded;
    }
    readParameters(control_table, "control", cfg);
    control_table.finish();

    if (auto timeouts = root.optionalTable("timeouts")) {
        readParameters(*timeouts, "timeouts", cfg);
        timeouts->finish();
    } else {
        const toml::table empty;
        TomlFields none(empty, source_name, "timeouts");
        readParameters(none, "timeouts", cfg);
    }

    if (auto log = root.optionalTable("log")) {
        readParameters(*log, "log", cfg);
        log->finish();
    } else {
        const toml::table empty;
        TomlFields none(empty, source_name, "log");
        readParameters(none, "log", cfg);
    }
    if (const double every = 1000.0 / cfg.log.attitude_rate; every != std::floor(every)) {
        throw ConfigError(source_name, "log.attitude_rate",
                          "must divide 1000 (a row every whole number of 1 kHz ticks)");
    }

    std::vector<TomlFields> vehicles = root.tableArray("vehicle");
    if (vehicles.empty()) root.fail("vehicle", "the team needs at least 1 [[vehicle]] (got none)");
    if (static_cast<int>(vehicles.size()) > control::kMaxVehicles) {
        root.fail("vehicle", "at most " + std::to_string(control::kMaxVehicles) +
                                 " vehicles are supported (got " + std::to_string(vehicles.size()) +
                                 ")");
    }
    std::set<int> ids;
    int leaders = 0;
    for (std::size_t k = 0; k < vehicles.size(); ++k) {
        VehicleEntry& entry = cfg.vehicles[k];
        readVehicle(vehicles[k], entry);
        if (!ids.insert(entry.id).second) {
            vehicles[k].fail("id", "duplicate vehicle id " + std::to_string(entry.id));
        }
        if (entry.role == Role::kLeader) {
            ++leaders;
            cfg.leader_index = static_cast<int>(k);
            if (leaders > 1) vehicles[k].fail("role", "more than one vehicle has role \"leader\"");
        }
    }
    if (leaders == 0) root.fail("vehicle", "no vehicle has role \"leader\" (exactly one must)");
    cfg.vehicle_count = static_cast<int>(vehicles.size());
    readNetwork(root, vehicles, cfg);
    readMocap(root, cfg);
    readReference(root, cfg);
    readDevices(root, cfg);
    readConsole(root, cfg.console);
    for (TomlFields& v : vehicles) v.finish();
    root.finish();

    team.vehicle_count = cfg.vehicle_count;
    if (cfg.gains.max_force < 0) cfg.gains.max_force = 0.9 * cfg.vehicle_count * team.max_thrust;
    for (int k = 0; k < 3; ++k) {
        const double axis = cfg.gains.accel_match[k];
        if (axis != 0.0 && axis != 1.0) {
            std::ostringstream got;
            got << "must be 0 or 1 on each axis (got " << axis << " on "
                << "xyz"[k] << ")";
            control_table.fail("accel_match", got.str());
        }
    }
    if (cfg.gains.eso_applied_force != 0.0 && cfg.gains.eso_applied_force != 1.0) {
        control_table.fail(
            "eso_applied_force",
            "must be 0 or 1 (got " + std::to_string(cfg.gains.eso_applied_force) + ")");
    }
    if (cfg.gains.min_rotor_thrust < 0) {
        cfg.gains.min_rotor_thrust = rotorThrustAt(cfg, cfg.rotors.idle_command);
    } else if (cfg.gains.min_rotor_thrust >= team.max_thrust / 4) {
        control_table.fail("min_rotor_thrust", "must be below airframe.max_thrust / 4 = " +
                                                   std::to_string(team.max_thrust / 4) + " N");
    }
    if (cfg.gains.disturbance_limit < 0) {
        const double mass = team.payload_mass + cfg.vehicle_count * team.airframe_mass;
        cfg.gains.disturbance_limit = 0.25 * mass * team.gravity;
    }
    for (int k = 0; k < 4; ++k) {
        const double spin = cfg.rotors.rotor_spin(k);
        if (spin != 1.0 && spin != -1.0) {
            throw ConfigError(source_name, "airframe.rotor_spin[" + std::to_string(k) + "]",
                              "must be +1 (counter-clockwise) or -1 (clockwise)");
        }
    }
    if (cfg.rotors.rotor_spin.sum() != 0.0) {
        throw ConfigError(source_name, "airframe.rotor_spin",
                          "an X quadrotor needs two rotors of each direction");
    }
    cfg.text = std::string(text);
    for (int i = 0; i < cfg.vehicle_count; ++i) {
        team.vehicles[i].position_design = cfg.vehicles[i].position;
        team.vehicles[i].rotation = control::rotationFromRollPitchYaw(cfg.vehicles[i].attitude);
        team.vehicles[i].weight = cfg.vehicles[i].weight;
    }
    return cfg;
}

BoardConfig loadBoardConfig(const std::string& path) {
    return parseBoardConfig(readConfigFile(path), path);
}

double rotorThrustAt(const BoardConfig& config, double command) {
    // PX4's thrust model: T = (max_thrust / 4) ((1 - k) c + k c^2).
    const double k = config.rotors.thrust_model_factor;
    return config.team.max_thrust / 4 * ((1 - k) * command + k * command * command);
}

control::InputVector allocationWeights(const BoardConfig& config) {
    control::InputVector w = control::InputVector::Ones();
    for (int i = 0; i < config.vehicle_count; ++i) {
        w.segment<control::kInputsPerVehicle>(control::kInputsPerVehicle * i) =
            config.vehicles[i].weight;
    }
    return w;
}

}  // namespace rigidlift::firmware
