#include "firmware/config/toml_fields.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "firmware/config/toml_guard.hpp"

namespace rigidlift::firmware {
namespace {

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
        case toml::node_type::date:
        case toml::node_type::time:
        case toml::node_type::date_time:
            return "a date/time";
        default:
            return "nothing";
    }
}

// Levenshtein distance, to suggest the misspelt key next to a missing one.
std::size_t editDistance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diagonal = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t above = row[j];
            row[j] =
                std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diagonal = above;
        }
    }
    return row[b.size()];
}

std::string formatNumber(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
}

}  // namespace

toml::table parseTomlText(std::string_view text, const std::string& source_name) {
    // toml++ 3.3.0 does not survive some inputs (toml_guard.hpp): refused first.
    const TomlTextProblem header = findMalformedTableHeader(text);
    if (header.found)
        throw ConfigError(source_name, "", std::string("TOML syntax error: ") + header.reason,
                          header.line, header.column);
    try {
        return toml::parse(text, source_name);
    } catch (const toml::parse_error& e) {
        throw ConfigError(source_name, "", "TOML syntax error: " + std::string(e.description()),
                          static_cast<int>(e.source().begin.line),
                          static_cast<int>(e.source().begin.column));
    }
}

std::string readConfigFile(const std::string& path) {
    // A directory opens as a stream that reads nothing, which then parsed as an
    // empty file ("schema: missing required key"): say what the path is instead.
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0)
        throw ConfigError(path, "", std::string("cannot open file: ") + std::strerror(errno));
    if (S_ISDIR(st.st_mode)) throw ConfigError(path, "", "is a directory, not a file");
    if (!S_ISREG(st.st_mode)) throw ConfigError(path, "", "is not a regular file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw ConfigError(path, "", std::string("cannot open file: ") + std::strerror(errno));
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) throw ConfigError(path, "", "cannot read file");
    return text.str();
}

bool Range::contains(double v) const {
    const bool above = low_inclusive ? v >= low : v > low;
    const bool below = high_inclusive ? v <= high : v < high;
    return above && below;
}

// Always the whole interval, both ends: a value refused for being too large
// must not read "must be > 0" (1e308 against the 1e300 cap did).
std::string Range::describe() const {
    return std::string("must be in ") + (low_inclusive ? "[" : "(") + formatNumber(low) + ", " +
           formatNumber(high) + (high_inclusive ? "]" : ")");
}

TomlFields::TomlFields(const toml::table& table, std::string file, std::string path)
    : table_(&table), file_(std::move(file)), path_(std::move(path)) {}

std::string TomlFields::keyPath(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
}

void TomlFields::fail(const std::string& key, const std::string& reason) const {
    const toml::node* node = key.empty() ? nullptr : table_->get(key);
    const toml::source_region where = node ? node->source() : table_->source();
    throw ConfigError(file_, key.empty() ? path_ : keyPath(key), reason,
                      static_cast<int>(where.begin.line), static_cast<int>(where.begin.column));
}

bool TomlFields::has(const std::string& key) const {
    return table_->get(key) != nullptr;
}

bool TomlFields::hasNumber(const std::string& key) const {
    const toml::node* node = table_->get(key);
    return node != nullptr && node->is_number();
}

const toml::node& TomlFields::require(const std::string& key) {
    const toml::node* node = table_->get(key);
    if (node == nullptr) {
        const toml::source_region where = table_->source();
        std::string reason = "missing required key";
        for (const auto& [present, unused] : *table_) {
            const std::string name(present.str());
            if (used_.count(name) == 0 && editDistance(name, key) <= 2) {
                reason += " (found \"" + name + "\": misspelt?)";
                break;
            }
        }
        throw ConfigError(file_, keyPath(key), reason, static_cast<int>(where.begin.line),
                          static_cast<int>(where.begin.column));
    }
    used_.insert(key);
    return *node;
}

double TomlFields::toNumber(const toml::node& node, const std::string& key_path, const Range& range,
                            const toml::source_region& where) const {
    double v = 0.0;
    if (node.is_integer()) {
        v = static_cast<double>(node.as_integer()->get());
    } else if (node.is_floating_point()) {
        v = node.as_floating_point()->get();
    } else {
        throw ConfigError(file_, key_path, "expected a number, got " + typeName(node),
                          static_cast<int>(where.begin.line), static_cast<int>(where.begin.column));
    }
    if (!std::isfinite(v)) {
        throw ConfigError(file_, key_path, "must be finite (got " + formatNumber(v) + ")",
                          static_cast<int>(where.begin.line), static_cast<int>(where.begin.column));
    }
    if (!range.contains(v)) {
        throw ConfigError(file_, key_path, range.describe() + " (got " + formatNumber(v) + ")",
                          static_cast<int>(where.begin.line), static_cast<int>(where.begin.column));
    }
    return v;
}

double TomlFields::number(const std::string& key, Range range) {
    const toml::node& node = require(key);
    return toNumber(node, keyPath(key), range, node.source());
}

double TomlFields::number(const std::string& key, double fallback, Range range) {
    if (!has(key)) return fallback;
    return number(key, range);
}

std::int64_t TomlFields::integer(const std::string& key, std::int64_t low, std::int64_t high) {
    const toml::node& node = require(key);
    if (!node.is_integer()) fail(key, "expected an integer, got " + typeName(node));
    const std::int64_t v = node.as_integer()->get();
    if (v < low || v > high) {
        fail(key, "must be in [" + std::to_string(low) + ", " + std::to_string(high) + "] (got " +
                      std::to_string(v) + ")");
    }
    return v;
}

std::string TomlFields::string(const std::string& key) {
    const toml::node& node = require(key);
    if (!node.is_string()) fail(key, "expected a string, got " + typeName(node));
    return node.as_string()->get();
}

std::string TomlFields::string(const std::string& key, const std::vector<std::string>& allowed) {
    const std::string v = string(key);
    for (const std::string& a : allowed) {
        if (a == v) return v;
    }
    std::string list;
    for (const std::string& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
    fail(key, "must be one of " + list + " (got \"" + v + "\")");
}

std::vector<std::string> TomlFields::strings(const std::string& key, std::size_t count) {
    const toml::node& node = require(key);
    const toml::array* array = node.as_array();
    const std::string expected = "expected an array of " + std::to_string(count) + " strings";
    if (array == nullptr) fail(key, expected + ", got " + typeName(node));
    if (array->size() != count)
        fail(key, expected + ", got " + std::to_string(array->size()) + " elements");
    std::vector<std::string> out;
    for (std::size_t k = 0; k < count; ++k) {
        const toml::node& e = *array->get(k);
        if (!e.is_string()) {
            throw ConfigError(file_, keyPath(key) + "[" + std::to_string(k) + "]",
                              "expected a string, got " + typeName(e),
                              static_cast<int>(e.source().begin.line),
                              static_cast<int>(e.source().begin.column));
        }
        out.push_back(e.as_string()->get());
    }
    return out;
}

bool TomlFields::boolean(const std::string& key) {
    const toml::node& node = require(key);
    if (!node.is_boolean()) fail(key, "expected true or false, got " + typeName(node));
    return node.as_boolean()->get();
}

std::vector<double> TomlFields::numbers(const std::string& key, std::size_t count, Range range) {
    const toml::node& node = require(key);
    const toml::array* array = node.as_array();
    if (array == nullptr)
        fail(key,
             "expected an array of " + std::to_string(count) + " numbers, got " + typeName(node));
    if (array->size() != count) {
        fail(key, "expected an array of " + std::to_string(count) + " numbers, got " +
                      std::to_string(array->size()) + " elements");
    }
    std::vector<double> out;
    out.reserve(count);
    for (std::size_t k = 0; k < count; ++k) {
        const toml::node& element = *array->get(k);
        out.push_back(toNumber(element, keyPath(key) + "[" + std::to_string(k) + "]", range,
                               element.source()));
    }
    return out;
}

control::Mat3 TomlFields::inertia(const std::string& key) {
    const toml::node& node = require(key);
    const toml::array* array = node.as_array();
    if (array == nullptr)
        fail(key, "expected 3 numbers (diagonal) or a 3x3 matrix, got " + typeName(node));
    control::Mat3 j = control::Mat3::Zero();
    if (array->size() == 3 && array->get(0)->is_array()) {
        for (std::size_t r = 0; r < 3; ++r) {
            const toml::array* row = array->get(r)->as_array();
            const std::string row_path = keyPath(key) + "[" + std::to_string(r) + "]";
            if (row == nullptr || row->size() != 3) {
                throw ConfigError(file_, row_path, "expected a row of 3 numbers",
                                  static_cast<int>(array->get(r)->source().begin.line),
                                  static_cast<int>(array->get(r)->source().begin.column));
            }
            for (std::size_t c = 0; c < 3; ++c) {
                const toml::node& e = *row->get(c);
                j(static_cast<int>(r), static_cast<int>(c)) =
                    toNumber(e, row_path + "[" + std::to_string(c) + "]", Range{}, e.source());
            }
        }
    } else if (array->size() == 3) {
        for (std::size_t k = 0; k < 3; ++k) {
            const toml::node& e = *array->get(k);
            j(static_cast<int>(k), static_cast<int>(k)) =
                toNumber(e, keyPath(key) + "[" + std::to_string(k) + "]", Range{}, e.source());
        }
    } else {
        fail(key, "expected 3 numbers (diagonal) or a 3x3 matrix, got " +
                      std::to_string(array->size()) + " elements");
    }
    // Symmetric to a relative 1e-9: values typed by hand are symmetric exactly or not at all.
    const double scale = j.cwiseAbs().maxCoeff();
    if ((j - j.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale)
        fail(key, "inertia matrix is not symmetric");
    const double lambda_min =
        Eigen::SelfAdjointEigenSolver<control::Mat3>(j).eigenvalues().minCoeff();
    if (!(lambda_min > 0.0)) {
        fail(key, "inertia matrix is not positive definite (smallest eigenvalue " +
                      formatNumber(lambda_min) + ")");
    }
    return j;
}

TomlFields TomlFields::table(const std::string& key) {
    const toml::node& node = require(key);
    if (!node.is_table()) fail(key, "expected a table, got " + typeName(node));
    return TomlFields(*node.as_table(), file_, keyPath(key));
}

std::optional<TomlFields> TomlFields::optionalTable(const std::string& key) {
    if (!has(key)) return std::nullopt;
    return table(key);
}

std::vector<TomlFields> TomlFields::tableArray(const std::string& key) {
    std::vector<TomlFields> out;
    if (!has(key)) return out;
    const toml::node& node = require(key);
    const toml::array* array = node.as_array();
    if (array == nullptr || !array->is_array_of_tables()) {
        fail(key, "expected an array of tables ([[" + key + "]] entries), got " + typeName(node));
    }
    for (std::size_t k = 0; k < array->size(); ++k) {
        out.emplace_back(*array->get(k)->as_table(), file_,
                         keyPath(key) + "[" + std::to_string(k + 1) + "]");
    }
    return out;
}

void TomlFields::finish() const {
    for (const auto& [key, node] : *table_) {
        const std::string name(key.str());
        if (used_.count(name) == 0) {
            throw ConfigError(file_, keyPath(name), "unknown key",
                              static_cast<int>(node.source().begin.line),
                              static_cast<int>(node.source().begin.column));
        }
    }
}

}  // namespace rigidlift::firmware
