// The one error type of configuration loading (board and scenario files).
// Configuration is read once at boot, so it may throw; the real-time path never does.
#pragma once

#include <stdexcept>
#include <string>

namespace rigidlift::firmware {

// Names the file, the key (a dotted path such as "vehicle[2].weight") and the
// reason, e.g. "board/x.toml:14:10: vehicle[2].weight: expected 4 numbers, got 3".
class ConfigError : public std::runtime_error {
  public:
    ConfigError(std::string file, std::string key, std::string reason, int line = 0,
                int column = 0);

    const std::string& file() const { return file_; }
    const std::string& key() const { return key_; }
    const std::string& reason() const { return reason_; }

  private:
    std::string file_;
    std::string key_;
    std::string reason_;
};

// Exit status of every tool on bad input (configuration, command line).
inline constexpr int kExitBadInput = 2;

}  // namespace rigidlift::firmware
