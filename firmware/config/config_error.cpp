#include "firmware/config/config_error.hpp"

namespace rigidlift::firmware {
namespace {

std::string format(const std::string& file, const std::string& key, const std::string& reason,
                   int line, int column) {
    std::string where = file;
    if (line > 0) where += ":" + std::to_string(line) + ":" + std::to_string(column);
    return where + ": " + (key.empty() ? std::string() : key + ": ") + reason;
}

}  // namespace

ConfigError::ConfigError(std::string file, std::string key, std::string reason, int line,
                         int column)
    : std::runtime_error(format(file, key, reason, line, column)),
      file_(std::move(file)),
      key_(std::move(key)),
      reason_(std::move(reason)) {}

}  // namespace rigidlift::firmware
