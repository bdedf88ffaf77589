#include "firmware/config/param_overlay.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <vector>

#include <toml++/toml.h>

#include "firmware/config/board_config.hpp"
#include "firmware/config/config_error.hpp"
#include "firmware/config/param_checks.hpp"
#include "firmware/config/parameters.hpp"
#include "firmware/config/toml_fields.hpp"
#include "firmware/link_protocol.hpp"

namespace rigidlift::firmware {
namespace {

// The overlay's tables, in the order they are written.
constexpr const char* kTables[] = {"control",  "airframe", "timeouts", "log",
                                   "vehicle1", "vehicle2", "vehicle3", "vehicle4",
                                   "vehicle5", "vehicle6", "vehicle7", "vehicle8"};
constexpr const char* kTeamFileKey = "team_file";
constexpr const char* kHashKey = "team_file_hash";
constexpr const char* kCountKey = "parameter_count";
constexpr const char* kIgnoredSuffix = "; overlay ignored, booting on the team file";

std::string baseName(const std::string& path) {
    const std::size_t slash = path.rfind('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string directoryOf(const std::string& path) {
    const std::size_t slash = path.rfind('/');
    if (slash == std::string::npos) return ".";
    if (slash == 0) return "/";
    return path.substr(0, slash);
}

std::string hashText(std::uint64_t hash) {
    char text[24];
    std::snprintf(text, sizeof text, "0x%016llx", static_cast<unsigned long long>(hash));
    return text;
}

// The shortest text that reads back bitwise equal (std::to_chars' guarantee):
// 5.56 stays 5.56 for the person who opens the file, and round-trips exactly.
std::string exactNumber(double v) {
    char text[40];
    const std::to_chars_result r = std::to_chars(text, text + sizeof text, v);
    return std::string(text, r.ptr);
}

// A TOML basic string.
std::string tomlString(const std::string& s) {
    std::string out = "\"";
    for (const char ch : s) {
        const auto c = static_cast<unsigned char>(ch);
        if (c == '"' || c == '\\') {
            out += '\\';
            out += ch;
        } else if (c < 0x20 || c == 0x7f) {
            char escape[8];
            std::snprintf(escape, sizeof escape, "\\u%04x", c);
            out += escape;
        } else {
            out += ch;
        }
    }
    return out + "\"";
}

std::string overlayText(const BoardConfig& config, const std::string& overlay_path) {
    const std::string team = baseName(config.file);
    int count = 0;
    for (const ParamSpec& p : parameterTable())
        count += p.tunable() && paramApplies(p, config) ? 1 : 0;

    std::string s;
    s += "# " + baseName(overlay_path) + ": the parameter overlay of the team file " + team +
         ",\n"
         "# written by rigidlift's `save` (docs/parameters.md, \"Saving: the overlay\").\n"
         "# At boot every value below replaces the team file's, all of them or none: the\n"
         "# overlay is ignored whole when the team file has changed since the save\n"
         "# (team_file_hash), when it holds fewer or more parameters than parameter_count,\n"
         "# or when any key or value is wrong. Only parameters tunable at run time appear;\n"
         "# the boot-only ones are read from the team file.\n";
    s += std::string(kTeamFileKey) + " = " + tomlString(team) + "\n";
    s += std::string(kHashKey) + " = \"" + hashText(link::teamFileHash(config.text)) + "\"\n";
    s += std::string(kCountKey) + " = " + std::to_string(count) + "\n";
    for (const char* table : kTables) {
        bool header = false;
        for (const ParamSpec& p : parameterTable()) {
            if (!p.tunable() || !paramApplies(p, config) || std::strcmp(p.table, table) != 0)
                continue;
            if (!header) s += std::string("\n[") + table + "]\n";
            header = true;
            const double* v = p.value(config);
            const int width = paramWidth(p.shape);
            s += std::string(p.key) + " = ";
            if (width == 1) {
                s += exactNumber(v[0]);
            } else {
                s += "[";
                for (int k = 0; k < width; ++k) s += (k ? ", " : "") + exactNumber(v[k]);
                s += "]";
            }
            s += "\n";
        }
    }
    return s;
}

// "what PATH: strerror(err)".
std::string systemError(const std::string& what, const std::string& path, int err) {
    return what + " " + path + ": " + std::strerror(err);
}

// Writes every byte, through short writes and EINTR. False with errno set.
bool writeAll(int fd, const std::string& text) {
    std::size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            return false;
        }
        if (n == 0) {
            errno = EIO;
            return false;
        }
        done += static_cast<std::size_t>(n);
    }
    return true;
}

int fsyncRetrying(int fd) {
    int rc;
    do {
        rc = ::fsync(fd);
    } while (rc != 0 && errno == EINTR);
    return rc;
}

int openRetrying(const char* path, int flags, mode_t mode = 0) {
    int fd;
    do {
        fd = ::open(path, flags, mode);
    } while (fd < 0 && errno == EINTR);
    return fd;
}

// ---- reading ----

std::string typeName(const toml::node& node) {
    switch (node.type()) {
        case toml::node_type::table:
            return "a table";
        case toml::node_type::array:
            return "an array";
        case toml::node_type::string:
            return "a string";
        case toml::node_type::integer:
            return "an integer";
        case toml::node_type::floating_point:
            return "a number";
        case toml::node_type::boolean:
            return "a boolean";
        default:
            return "a date/time";
    }
}

[[noreturn]] void fail(const std::string& file, const std::string& key, const std::string& reason,
                       const toml::source_region& where) {
    throw ConfigError(file, key, reason, static_cast<int>(where.begin.line),
                      static_cast<int>(where.begin.column));
}

double numberOf(const toml::node& node) {
    if (node.is_integer()) return static_cast<double>(node.as_integer()->get());
    return node.as_floating_point()->get();
}

// One parameter's value from the overlay: checked against its table entry.
std::vector<double> readValue(const std::string& file, const ParamSpec& spec,
                              const std::string& name, const toml::node& node) {
    const int width = paramWidth(spec.shape);
    std::vector<double> values;
    std::vector<const toml::node*> sources;
    if (width == 1) {
        if (!node.is_number())
            fail(file, name, "expected a number, got " + typeName(node), node.source());
        values.push_back(numberOf(node));
        sources.push_back(&node);
    } else if (spec.scalar_on_every_element && node.is_number()) {
        // Saved while the key was a scalar: that value on every element.
        values.assign(static_cast<std::size_t>(width), numberOf(node));
        sources.assign(static_cast<std::size_t>(width), &node);
    } else {
        const toml::array* array = node.as_array();
        if (array == nullptr) {
            fail(
                file, name,
                "expected an array of " + std::to_string(width) + " numbers, got " + typeName(node),
                node.source());
        }
        for (std::size_t k = 0; k < array->size(); ++k) {
            const toml::node& element = *array->get(k);
            if (!element.is_number()) {
                fail(file, name + "[" + std::to_string(k) + "]",
                     "expected a number, got " + typeName(element), element.source());
            }
            values.push_back(numberOf(element));
            sources.push_back(&element);
        }
    }
    if (const auto problem = checkParamValue(spec, values)) {
        // "control.kd[1]": located at that element.
        const toml::node* at = &node;
        const std::size_t bracket = problem->key.rfind('[');
        if (bracket != std::string::npos) {
            const std::size_t k = std::stoul(problem->key.substr(bracket + 1));
            if (k < sources.size()) at = sources[k];
        }
        fail(file, problem->key, problem->reason, at->source());
    }
    return values;
}

// The source of the first "table.key" of `names` ("control.kp/ki/kd" or
// "control.min_rotor_thrust") present in the overlay, for a set's problem.
const toml::node* locate(const toml::table& root, const std::string& names) {
    const std::size_t dot = names.find('.');
    if (dot == std::string::npos) return nullptr;
    const toml::table* table = root.get_as<toml::table>(names.substr(0, dot));
    if (table == nullptr) return nullptr;
    std::size_t start = dot + 1;
    while (start <= names.size()) {
        const std::size_t slash = std::min(names.find('/', start), names.size());
        if (const toml::node* node = table->get(names.substr(start, slash - start))) return node;
        start = slash + 1;
    }
    return nullptr;
}

// Throws ConfigError for the first problem; fills `result` on success.
void applyOrThrow(const std::string& path, BoardConfig& config, OverlayResult& result) {
    const std::string text = readConfigFile(path);
    if (text.empty()) throw ConfigError(path, "", "is empty (a torn or partly written file)");
    if (text.back() != '\n') {
        const int line = static_cast<int>(std::count(text.begin(), text.end(), '\n')) + 1;
        const std::size_t last_newline = text.rfind('\n');
        const int column = static_cast<int>(
            text.size() - (last_newline == std::string::npos ? 0 : last_newline + 1) + 1);
        throw ConfigError(path, "",
                          "ends in the middle of line " + std::to_string(line) +
                              " (no final newline: a torn or partly written file; every saved "
                              "overlay ends with one)",
                          line, column);
    }
    const toml::table root = parseTomlText(text, path);

    // Which team file it belongs to.
    const toml::node* hash_node = root.get(kHashKey);
    if (hash_node == nullptr) {
        throw ConfigError(path, kHashKey,
                          "missing: the overlay does not record the team file it was saved "
                          "against");
    }
    const toml::node* team_node = root.get(kTeamFileKey);
    if (team_node == nullptr)
        throw ConfigError(path, kTeamFileKey, "missing: the overlay does not name its team file");
    if (!team_node->is_string())
        fail(path, kTeamFileKey, "expected a string, got " + typeName(*team_node),
             team_node->source());
    const std::string team_file = team_node->as_string()->get();
    const std::string expected_form = "expected \"0x\" and 16 hex digits";
    if (!hash_node->is_string())
        fail(path, kHashKey, expected_form + ", got " + typeName(*hash_node), hash_node->source());
    const std::string hash_text = hash_node->as_string()->get();
    const bool well_formed = hash_text.size() == 18 && hash_text.compare(0, 2, "0x") == 0 &&
                             std::all_of(hash_text.begin() + 2, hash_text.end(), [](char c) {
                                 return std::isxdigit(static_cast<unsigned char>(c)) != 0;
                             });
    if (!well_formed)
        fail(path, kHashKey, expected_form + " (got \"" + hash_text + "\")", hash_node->source());
    const std::uint64_t saved_hash = std::strtoull(hash_text.c_str() + 2, nullptr, 16);
    const std::uint64_t team_hash = link::teamFileHash(config.text);
    if (saved_hash != team_hash) {
        fail(path, kHashKey,
             "saved against team file " + team_file + " with hash " + hashText(saved_hash) +
                 ", but " + config.file + " now hashes to " + hashText(team_hash) +
                 ": the team file has changed since the save",
             hash_node->source());
    }
    const toml::node* count_node = root.get(kCountKey);
    if (count_node == nullptr)
        throw ConfigError(path, kCountKey, "missing: the overlay does not say how many it holds");
    if (!count_node->is_integer())
        fail(path, kCountKey, "expected an integer, got " + typeName(*count_node),
             count_node->source());

    // The parameters, applied to a copy: `config` changes only at the very end.
    BoardConfig candidate = config;
    int applied = 0;
    for (const auto& [key, node] : root) {
        const std::string name(key.str());
        if (name == kTeamFileKey || name == kHashKey || name == kCountKey) continue;
        const bool known_table = std::any_of(std::begin(kTables), std::end(kTables),
                                             [&](const char* table) { return name == table; });
        if (!known_table) {
            fail(path, name,
                 "unknown key (an overlay holds [control], [airframe], [timeouts], [log] and "
                 "[vehicleK])",
                 node.source());
        }
        const toml::table* table = node.as_table();
        if (table == nullptr)
            fail(path, name, "expected a table, got " + typeName(node), node.source());
        for (const auto& [param_key, value] : *table) {
            const std::string full = name + "." + std::string(param_key.str());
            const ParamSpec* spec = findParameter(full);
            if (spec == nullptr || !paramApplies(*spec, candidate))
                fail(path, full, "unknown key", value.source());
            if (!spec->tunable()) {
                fail(path, full,
                     "is read from the team file only, not settable in an overlay (takes effect "
                     "at boot)",
                     value.source());
            }
            const std::vector<double> v = readValue(path, *spec, full, value);
            std::copy(v.begin(), v.end(), spec->field(candidate));
            ++applied;
        }
    }
    const std::int64_t declared = count_node->as_integer()->get();
    if (declared != applied) {
        fail(path, kCountKey,
             "says " + std::to_string(declared) + " parameters, the overlay holds " +
                 std::to_string(applied) + " (a torn or edited file)",
             count_node->source());
    }
    if (const auto problem = checkParameterSet(candidate)) {
        const toml::node* at = locate(root, problem->key);
        if (at != nullptr) fail(path, problem->key, problem->reason, at->source());
        throw ConfigError(path, problem->key, problem->reason);
    }

    config = std::move(candidate);
    result.status = OverlayResult::Status::kApplied;
    result.applied = applied;
    result.message = "applied " + std::to_string(applied) + " parameters from " + path +
                     " (saved against " + team_file + ")";
}

}  // namespace

std::string overlayPathFor(const std::string& team_file_path) {
    const std::string suffix = ".toml";
    if (team_file_path.size() >= suffix.size() &&
        team_file_path.compare(team_file_path.size() - suffix.size(), suffix.size(), suffix) == 0)
        return team_file_path.substr(0, team_file_path.size() - suffix.size()) + ".params.toml";
    return team_file_path + ".params.toml";
}

bool saveOverlay(const BoardConfig& config, const std::string& overlay_path, std::string& error) {
    const std::string text = overlayText(config, overlay_path);

    // A new file beside the overlay (rename() stays within one file system).
    static std::atomic<unsigned> serial{0};
    std::string temporary;
    int fd = -1;
    for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
        temporary = overlay_path + ".tmp." + std::to_string(::getpid()) + "." +
                    std::to_string(serial.fetch_add(1));
        fd = openRetrying(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
        if (fd < 0 && errno != EEXIST) break;
    }
    if (fd < 0) {
        error = systemError("cannot create a temporary file for", overlay_path, errno) + " (" +
                temporary + ")";
        return false;
    }
    const auto abandon = [&](const std::string& what) {
        const int err = errno;
        if (fd >= 0) ::close(fd);
        ::unlink(temporary.c_str());
        error = systemError(what, temporary, err) + " (saving " + overlay_path + ")";
        return false;
    };
    if (!writeAll(fd, text)) return abandon("cannot write");
    // The bytes are on the disk before the name points at them: otherwise a
    // power loss after the rename could leave the new name on an empty file.
    if (fsyncRetrying(fd) != 0) return abandon("cannot fsync");
    const int closed = ::close(fd);
    fd = -1;
    if (closed != 0) return abandon("cannot close");
    if (::rename(temporary.c_str(), overlay_path.c_str()) != 0) {
        const int err = errno;
        ::unlink(temporary.c_str());
        error = systemError("cannot rename " + temporary + " to", overlay_path, err);
        return false;
    }
    // The rename itself is durable only once the directory is.
    const std::string directory = directoryOf(overlay_path);
    const int dir_fd = openRetrying(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dir_fd < 0) {
        error = systemError("saved " + overlay_path + " but cannot open its directory", directory,
                            errno) +
                " to fsync it";
        return false;
    }
    if (fsyncRetrying(dir_fd) != 0) {
        const int err = errno;
        ::close(dir_fd);
        error = systemError("saved " + overlay_path + " but cannot fsync its directory", directory,
                            err);
        return false;
    }
    ::close(dir_fd);
    return true;
}

OverlayResult applyOverlay(const std::string& overlay_path, BoardConfig& config) {
    OverlayResult result;
    struct stat info {};
    if (::stat(overlay_path.c_str(), &info) != 0) {
        if (errno == ENOENT) return result;  // kAbsent
        result.status = OverlayResult::Status::kIgnored;
        result.message = systemError("cannot stat", overlay_path, errno) + kIgnoredSuffix;
        return result;
    }
    try {
        if (!S_ISREG(info.st_mode)) throw ConfigError(overlay_path, "", "is not a regular file");
        applyOrThrow(overlay_path, config, result);
    } catch (const ConfigError& e) {
        result = OverlayResult{OverlayResult::Status::kIgnored,
                               e.what() + std::string(kIgnoredSuffix), 0};
    } catch (const std::exception& e) {
        result = OverlayResult{OverlayResult::Status::kIgnored,
                               overlay_path + ": " + e.what() + kIgnoredSuffix, 0};
    } catch (...) {
        result =
            OverlayResult{OverlayResult::Status::kIgnored,
                          overlay_path + ": unexpected error" + std::string(kIgnoredSuffix), 0};
    }
    return result;
}

}  // namespace rigidlift::firmware
