#include "firmware/gcs/operator_line.hpp"

#include <cmath>
#include <cstdlib>
#include <vector>

namespace rigidlift::firmware {
namespace {

std::vector<std::string> words(std::string_view text) {
    const auto hash = text.find('#');
    if (hash != std::string_view::npos) text = text.substr(0, hash);
    std::vector<std::string> out;
    std::size_t k = 0;
    auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
    while (k < text.size()) {
        while (k < text.size() && blank(text[k])) ++k;
        const std::size_t begin = k;
        while (k < text.size() && !blank(text[k])) ++k;
        if (k > begin) out.emplace_back(text.substr(begin, k - begin));
    }
    return out;
}

OperatorLineResult failure(std::string why) {
    OperatorLineResult r;
    r.error = std::move(why);
    return r;
}

OperatorLineResult success(const OperatorLine& line) {
    OperatorLineResult r;
    r.ok = true;
    r.line = line;
    return r;
}

// A finite decimal number, the whole word; false otherwise.
bool toNumber(const std::string& word, double& value) {
    char* end = nullptr;
    value = std::strtod(word.c_str(), &end);
    return !word.empty() && end == word.c_str() + word.size() && std::isfinite(value);
}

struct Named {
    const char* name;
    link::Command command;
};
constexpr Named kCommands[] = {
    {"arm", link::Command::kArm},   {"takeoff", link::Command::kTakeoff},
    {"land", link::Command::kLand}, {"disarm", link::Command::kDisarm},
    {"kill", link::Command::kKill},
};

constexpr const char* kExpected =
    "expected arm, takeoff, land, disarm, kill, goto X Y Z YAW, status or quit";

}  // namespace

OperatorLineResult parseOperatorLine(std::string_view text) {
    const std::vector<std::string> w = words(text);
    if (w.empty()) return success(OperatorLine{});
    const std::string& verb = w[0];
    const std::size_t args = w.size() - 1;
    auto noArguments = [&]() {
        return failure("\"" + verb + "\" takes no arguments (got " + std::to_string(args) + ")");
    };
    OperatorLine line;
    for (const Named& n : kCommands) {
        if (verb != n.name) continue;
        if (args != 0) return noArguments();
        line.action = OperatorAction::kCommand;
        line.command = n.command;
        return success(line);
    }
    if (verb == "status" || verb == "quit") {
        if (args != 0) return noArguments();
        line.action = verb == "status" ? OperatorAction::kStatus : OperatorAction::kQuit;
        return success(line);
    }
    if (verb != "goto") return failure("unknown command \"" + verb + "\": " + kExpected);
    if (args != 4) {
        return failure("goto takes 4 numbers X Y Z YAW (m, m, m, rad), got " +
                       std::to_string(args));
    }
    static const char* const kNames[] = {"X", "Y", "Z", "YAW"};
    double v[4];
    for (int k = 0; k < 4; ++k) {
        if (!toNumber(w[k + 1], v[k])) {
            return failure(std::string("goto: ") + kNames[k] + " \"" + w[k + 1] +
                           "\" is not a finite number");
        }
    }
    for (int k = 0; k < 2; ++k) {
        if (std::abs(v[k]) > kGotoMaxHorizontal) {
            return failure(std::string("goto: ") + kNames[k] + " = " + w[k + 1] +
                           " m is outside [-100, 100] m");
        }
    }
    if (v[2] < 0.0 || v[2] > kGotoMaxAltitude) {
        return failure("goto: Z = " + w[3] + " m is outside [0, 20] m");
    }
    if (std::abs(v[3]) > kGotoMaxYaw) {
        return failure("goto: YAW = " + w[4] + " rad is outside [-4 pi, 4 pi]");
    }
    line.action = OperatorAction::kGoto;
    line.position = control::Vec3(v[0], v[1], v[2]);
    line.yaw = v[3];
    return success(line);
}

}  // namespace rigidlift::firmware
