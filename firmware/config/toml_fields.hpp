// Strict typed access to a toml++ table: every read names its key, checks type,
// finiteness and range, and marks the key as used; finish() then rejects every
// key nobody asked for. No silent defaults: a default exists only where the
// caller passes one explicitly (and the README documents it).
#pragma once

#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "control/math.hpp"
#include "firmware/config/config_error.hpp"

namespace rigidlift::firmware {

// Inclusive or exclusive numeric bounds for validation messages.
struct Range {
    double low = -1e300;
    double high = 1e300;
    bool low_inclusive = true;
    bool high_inclusive = true;

    static Range positive() { return {0.0, 1e300, false, true}; }
    static Range nonNegative() { return {0.0, 1e300, true, true}; }
    static Range closed(double lo, double hi) { return {lo, hi, true, true}; }
    static Range open(double lo, double hi) { return {lo, hi, false, false}; }
    static Range leftOpen(double lo, double hi) { return {lo, hi, false, true}; }
    bool contains(double v) const;
    std::string describe() const;
};

// Parses TOML text; a syntax error becomes a ConfigError with file, line and column.
toml::table parseTomlText(std::string_view text, const std::string& source_name);
// Reads a whole configuration file; ConfigError "cannot open file" when it cannot.
std::string readConfigFile(const std::string& path);

class TomlFields {
  public:
    // `path` is this table's dotted key prefix ("" for the root).
    TomlFields(const toml::table& table, std::string file, std::string path);

    bool has(const std::string& key) const;
    // The key is present and its value a number (not an array, string, ...).
    bool hasNumber(const std::string& key) const;

    double number(const std::string& key, Range range = {});
    double number(const std::string& key, double fallback, Range range);
    std::int64_t integer(const std::string& key, std::int64_t low, std::int64_t high);
    std::string string(const std::string& key);
    std::string string(const std::string& key, const std::vector<std::string>& allowed);
    bool boolean(const std::string& key);
    // An array of exactly `count` strings.
    std::vector<std::string> strings(const std::string& key, std::size_t count);
    // An array of exactly N numbers, each in range.
    template <int N>
    Eigen::Matrix<double, N, 1> vector(const std::string& key, Range range = {});
    template <int N>
    Eigen::Matrix<double, N, 1> vector(const std::string& key,
                                       const Eigen::Matrix<double, N, 1>& fallback, Range range);
    // 3 numbers (the diagonal) or 3 rows of 3; must be symmetric positive definite.
    control::Mat3 inertia(const std::string& key);

    TomlFields table(const std::string& key);
    std::optional<TomlFields> optionalTable(const std::string& key);
    // An array of tables ([[key]]): one TomlFields per entry, path "key[i]" (1-based).
    std::vector<TomlFields> tableArray(const std::string& key);

    // Throws for the first key that was never read.
    void finish() const;

    // An error about `key` of this table, located at that key's source line.
    [[noreturn]] void fail(const std::string& key, const std::string& reason) const;
    const std::string& file() const { return file_; }
    std::string keyPath(const std::string& key) const;

  private:
    const toml::node& require(const std::string& key);
    double toNumber(const toml::node& node, const std::string& key_path, const Range& range,
                    const toml::source_region& where) const;
    std::vector<double> numbers(const std::string& key, std::size_t count, Range range);

    const toml::table* table_;
    std::string file_;
    std::string path_;
    std::set<std::string> used_;
};

template <int N>
Eigen::Matrix<double, N, 1> TomlFields::vector(const std::string& key, Range range) {
    const std::vector<double> v = numbers(key, N, range);
    Eigen::Matrix<double, N, 1> out;
    for (int k = 0; k < N; ++k) out(k) = v[static_cast<std::size_t>(k)];
    return out;
}

template <int N>
Eigen::Matrix<double, N, 1> TomlFields::vector(const std::string& key,
                                               const Eigen::Matrix<double, N, 1>& fallback,
                                               Range range) {
    if (!has(key)) return fallback;
    return vector<N>(key, range);
}

}  // namespace rigidlift::firmware
