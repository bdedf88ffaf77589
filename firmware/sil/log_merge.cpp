#include "firmware/sil/log_merge.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <vector>

#include "firmware/config/config_error.hpp"
#include "firmware/record/csv_writer.hpp"
#include "firmware/sil/lockstep_sim.hpp"

namespace rigidlift::firmware::sil {
namespace {

using control::Vec3;

constexpr double kEndTolerance = 0.05;  // s: five of the leader's 10 ms log rows

// A CSV file read whole: the header's names and every row's fields, each
// with where it starts (for error messages). No quoting: our writers never
// quote (CsvWriter writes names, numbers and mode names only).
struct Field {
    std::string text;
    int column = 1;  // 1-based character column
};
struct Row {
    int line = 0;
    std::vector<Field> fields;
};
struct Table {
    std::string file;
    std::vector<std::string> header;
    std::vector<Row> rows;

    int column(const std::string& name) const {
        const auto it = std::find(header.begin(), header.end(), name);
        if (it == header.end()) throw ConfigError(file, name, "missing column", 1, 1);
        return static_cast<int>(it - header.begin());
    }
};

std::vector<Field> split(const std::string& line) {
    std::vector<Field> out;
    std::size_t start = 0;
    for (;;) {
        const std::size_t comma = line.find(',', start);
        out.push_back({line.substr(start, comma - start), static_cast<int>(start) + 1});
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return out;
}

// `text` is a whole file's contents; `path` names it in messages. A log cut
// short (SIGKILL, power loss) may end inside a row: the rows before it are
// whole (the writer flushes whole rows each second), so a torn last line
// (one without its newline, or with another field count than the header's)
// is dropped and said so, not taken for a bad row.
Table parseCsv(std::string text, const std::string& path) {
    const bool unterminated = !text.empty() && text.back() != '\n';
    if (unterminated) {
        const auto last = text.rfind('\n');
        const std::size_t kept = last == std::string::npos ? 0 : last + 1;
        std::fprintf(stderr,
                     "rigidlift-sim --merge: %s: the last line has no newline (a run "
                     "cut short): its %zu bytes are dropped\n",
                     path.c_str(), text.size() - kept);
        text.resize(kept);
    }
    std::istringstream in(text);
    Table t;
    t.file = path;
    std::string line;
    int number = 0;
    // A row of the wrong length is an error unless it is the file's last line
    // and that line was not cut short already (one torn line at most).
    std::optional<Row> bad;
    const auto reject = [&](const Row& r) {
        return ConfigError(path, "",
                           "row has " + std::to_string(r.fields.size()) + " fields, the header " +
                               std::to_string(t.header.size()),
                           r.line, 1);
    };
    while (std::getline(in, line)) {
        ++number;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (number == 1) {
            for (Field& f : split(line)) t.header.push_back(std::move(f.text));
            continue;
        }
        if (line.empty()) continue;
        if (bad) throw reject(*bad);
        Row r{number, split(line)};
        if (r.fields.size() != t.header.size()) {
            bad = std::move(r);
            continue;
        }
        t.rows.push_back(std::move(r));
    }
    if (bad && unterminated) throw reject(*bad);
    if (number == 0) throw ConfigError(path, "", "empty file (no header)");
    if (bad) {
        std::fprintf(stderr,
                     "rigidlift-sim --merge: %s:%d: the last line has %zu fields, the header "
                     "%zu (a run cut short): it is dropped\n",
                     path.c_str(), bad->line, bad->fields.size(), t.header.size());
    }
    return t;
}

Table readCsv(const std::string& path) {
    std::ifstream file(path, std::ios::binary);
    if (!file) throw ConfigError(path, "", "cannot open for reading");
    std::ostringstream content;
    content << file.rdbuf();
    return parseCsv(content.str(), path);
}

double number(const Table& t, const Row& r, int column) {
    const Field& f = r.fields[column];
    double v = 0.0;
    const char* end = f.text.data() + f.text.size();
    const auto [ptr, ec] = std::from_chars(f.text.data(), end, v);
    if (ec != std::errc() || ptr != end || !std::isfinite(v)) {
        throw ConfigError(t.file, t.header[column], "'" + f.text + "' is not a finite number",
                          r.line, f.column);
    }
    return v;
}

std::int64_t integer(const Table& t, const Row& r, int column) {
    const Field& f = r.fields[column];
    std::int64_t v = 0;
    const char* end = f.text.data() + f.text.size();
    const auto [ptr, ec] = std::from_chars(f.text.data(), end, v);
    if (ec != std::errc() || ptr != end) {
        throw ConfigError(t.file, t.header[column], "'" + f.text + "' is not an integer", r.line,
                          f.column);
    }
    return v;
}

bool flag(const Table& t, const Row& r, int column) {
    const std::int64_t v = integer(t, r, column);
    if (v != 0 && v != 1) {
        throw ConfigError(t.file, t.header[column], "expected 0 or 1, got " + std::to_string(v),
                          r.line, r.fields[column].column);
    }
    return v == 1;
}

Mode mode(const Table& t, const Row& r, int column) {
    const Field& f = r.fields[column];
    for (Mode m : {Mode::kDisarmed, Mode::kArmed, Mode::kFlying, Mode::kLanding, Mode::kFailsafe}) {
        if (f.text == modeName(m)) return m;
    }
    throw ConfigError(t.file, t.header[column], "'" + f.text + "' is not a mode", r.line, f.column);
}

// The world's rows, parsed.
struct WorldRow {
    std::int64_t clock_ns = 0;
    double t = 0.0;
    std::array<double, 9> state{};  // x y z vx vy vz roll pitch yaw
    bool crashed = false;
};
constexpr std::array<const char*, 9> kStateColumns = {"x",  "y",    "z",     "vx", "vy",
                                                      "vz", "roll", "pitch", "yaw"};

std::vector<WorldRow> readWorld(const Table& t) {
    const std::string& path = t.file;
    const int c_clock = t.column("clock_ns"), c_t = t.column("t"), c_crash = t.column("crashed");
    std::array<int, 9> c_state{};
    for (std::size_t k = 0; k < kStateColumns.size(); ++k) c_state[k] = t.column(kStateColumns[k]);
    std::vector<WorldRow> out;
    out.reserve(t.rows.size());
    for (const Row& r : t.rows) {
        WorldRow w;
        w.clock_ns = integer(t, r, c_clock);
        w.t = number(t, r, c_t);
        for (std::size_t k = 0; k < 9; ++k) w.state[k] = number(t, r, c_state[k]);
        w.crashed = flag(t, r, c_crash);
        if (!out.empty() && w.clock_ns < out.back().clock_ns) {
            throw ConfigError(path, "clock_ns", "goes backwards", r.line, r.fields[c_clock].column);
        }
        out.push_back(w);
    }
    if (out.empty()) throw ConfigError(path, "", "no rows: the world never started");
    return out;
}

// The angle between the system z axis and world z from ZYX roll and pitch:
// R(2,2) = cos(pitch) cos(roll) (eq. 21), as World::tilt().
double tiltOf(double roll, double pitch) {
    return std::acos(std::clamp(std::cos(roll) * std::cos(pitch), -1.0, 1.0));
}

MergeResult mergeTables(const BoardConfig& board, const Scenario& scenario,
                        const Table& world_table, const Table& flight,
                        const std::string& log_path) {
    const std::vector<WorldRow> world = readWorld(world_table);
    const std::string& flight_csv = flight.file;
    const std::vector<std::string> columns = logColumns(board);
    if (flight.header.size() < columns.size()) {
        throw ConfigError(flight_csv, "",
                          "header has " + std::to_string(flight.header.size()) +
                              " columns, log.csv alone has " + std::to_string(columns.size()),
                          1, 1);
    }
    for (std::size_t k = 0; k < columns.size(); ++k) {
        if (flight.header[k] != columns[k]) {
            throw ConfigError(flight_csv, "",
                              "column " + std::to_string(k + 1) + " is '" + flight.header[k] +
                                  "', log.csv has '" + columns[k] + "' there",
                              1, 1);
        }
    }
    const int c_clock = flight.column("clock_ns");
    const int c_xd = flight.column("xd");
    const int c_mode = flight.column("mode");
    std::vector<int> c_sat;
    for (int i = 0; i < board.vehicle_count; ++i)
        c_sat.push_back(flight.column("sat_" + std::to_string(board.vehicles[i].id)));
    // x..yaw are columns 1..9 of log.csv (LockstepSim::writeHeader).
    const int c_state = flight.column("x");

    CsvWriter log(log_path);
    if (!log.ok()) throw ConfigError(log_path, "", "cannot open for writing");
    for (const std::string& c : columns) log.text(c.c_str());
    log.endRow();

    MergeResult result;
    FlightScore score(scenario);
    Vec3 final_error = Vec3::Zero();
    double last_t = 0.0;
    std::int64_t last_clock = world.front().clock_ns;
    for (const Row& r : flight.rows) {
        ++result.flight_rows;
        const std::int64_t c = integer(flight, r, c_clock);
        if (c < world.front().clock_ns || c > world.back().clock_ns) {
            ++result.skipped_rows;  // before the world started or after it stopped
            continue;
        }
        const auto hi_it =
            std::lower_bound(world.begin(), world.end(), c,
                             [](const WorldRow& w, std::int64_t v) { return w.clock_ns < v; });
        const WorldRow& hi = *hi_it;
        const WorldRow& lo = hi_it == world.begin() ? hi : *(hi_it - 1);
        const double span = static_cast<double>(hi.clock_ns - lo.clock_ns);
        const double t =
            span > 0.0 ? lo.t + (hi.t - lo.t) * static_cast<double>(c - lo.clock_ns) / span : hi.t;
        if (t > scenario.duration + 1e-9) {
            ++result.skipped_rows;
            continue;
        }
        const WorldRow& truth = (c - lo.clock_ns <= hi.clock_ns - c) ? lo : hi;

        const Vec3 reference(number(flight, r, c_xd), number(flight, r, c_xd + 1),
                             number(flight, r, c_xd + 2));
        bool any_saturated = false;
        for (int k : c_sat) any_saturated = flag(flight, r, k) || any_saturated;

        log.number(t);
        for (int k = 0; k < 9; ++k) log.number(truth.state[k]);
        for (std::size_t k = static_cast<std::size_t>(c_state) + 9; k < columns.size(); ++k)
            log.text(r.fields[k].text.c_str());
        log.endRow();

        const Vec3 position(truth.state[0], truth.state[1], truth.state[2]);
        score.add(t, position, reference, tiltOf(truth.state[6], truth.state[7]), any_saturated,
                  mode(flight, r, c_mode));
        final_error = (position - reference).cwiseAbs();
        last_t = t;
        last_clock = c;
        if (score.diverged()) break;  // as the lockstep run stops there
    }
    if (!log.close()) throw ConfigError(log_path, "", "write error");

    SimSummary& s = result.summary;
    if (world.back().crashed) {
        const auto first =
            std::find_if(world.begin(), world.end(), [](const WorldRow& w) { return w.crashed; });
        s.crashed = true;
        s.crash_reason =
            "the world crashed (world.csv: crashed = 1 from t = " + std::to_string(first->t) +
            " s)";
    } else if (score.diverged()) {
        s.crashed = true;
        s.crash_reason = kDivergedReason;
    }
    // Completed: flown to the scenario's end (to within a few 100 Hz rows; a
    // world stopped early, e.g. by a signal, did not complete it).
    s.completed = !s.crashed && last_t >= scenario.duration - kEndTolerance;
    s.sim_time_s = last_t;
    s.wall_time_s = static_cast<double>(last_clock - world.front().clock_ns) * 1e-9;
    score.finish(final_error, s);
    return result;
}

}  // namespace

MergeResult mergeLogs(const BoardConfig& board, const Scenario& scenario,
                      const std::string& world_csv, const std::string& flight_csv,
                      const std::string& log_path) {
    return mergeTables(board, scenario, readCsv(world_csv), readCsv(flight_csv), log_path);
}

MergeResult mergeLogTexts(const BoardConfig& board, const Scenario& scenario,
                          const std::string& world_text, const std::string& world_name,
                          const std::string& flight_text, const std::string& flight_name,
                          const std::string& log_path) {
    return mergeTables(board, scenario, parseCsv(world_text, world_name),
                       parseCsv(flight_text, flight_name), log_path);
}

}  // namespace rigidlift::firmware::sil
