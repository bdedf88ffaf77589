#include "firmware/tuning/console_commands.hpp"

#include <vector>

namespace rigidlift::firmware::tuning {
namespace {

std::vector<std::string_view> splitWords(std::string_view line) {
    std::vector<std::string_view> words;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && line[i] == ' ') ++i;
        const std::size_t start = i;
        while (i < line.size() && line[i] != ' ') ++i;
        if (i > start) words.push_back(line.substr(start, i - start));
    }
    return words;
}

std::string err(const ParamProblem& p) {
    return "ERR " + (p.key.empty() ? "" : p.key + ": ") + p.reason;
}

std::string describe(const ParamSpec& spec, const Assignment& a) {
    std::string s = paramName(spec) + " = " + formatValues(a.value.data(), a.width) + " " +
                    spec.unit + "  (" + spec.range.describe().substr(8) + "; " +
                    paramApplyName(spec.apply);
    if (spec.guard == ParamGuard::kDisarmed) s += "; refused while armed";
    return s + ")  " + spec.description;
}

const char* const kHelp =
    "OK commands\n"
    "help                               this list\n"
    "list [PREFIX]                      parameters: value, unit, range, when it takes effect\n"
    "get NAME                           one parameter\n"
    "set NAME VALUE... [NAME VALUE...]  one atomic change of one or more parameters\n"
    "save                               the current values to the overlay beside the team file\n"
    "revert                             back to the values at boot\n"
    "defaults                           back to the team file's values (without the overlay)\n"
    "status                             mode, state, failures, health, loop timing, links\n"
    "log start|stop                     the flight log\n"
    "arm | disarm | kill                flight commands, if the board file allows them";

}  // namespace

ConsoleCommands::ConsoleCommands(ParamStore& store, ConsoleTarget& target,
                                 bool allow_flight_commands)
    : store_(store), target_(target), allow_flight_commands_(allow_flight_commands) {}

std::string ConsoleCommands::execute(std::string_view line) {
    ++counters_.lines;
    const std::vector<std::string_view> words = splitWords(line);
    std::string answer;
    if (words.empty()) {
        answer = "ERR empty command (help lists them)";
    } else if (words[0] == "help" && words.size() == 1) {
        answer = kHelp;
    } else if (words[0] == "list" && words.size() <= 2) {
        answer = list(words.size() == 2 ? words[1] : std::string_view());
    } else if (words[0] == "get" && words.size() == 2) {
        answer = get(words[1]);
    } else if (words[0] == "set") {
        const auto parsed = store_.parse(std::span(words).subspan(1));
        if (const auto* problem = std::get_if<ParamProblem>(&parsed)) {
            answer = err(*problem);
        } else {
            answer = change(std::get<std::vector<Assignment>>(parsed), "set");
        }
    } else if (words[0] == "save" && words.size() == 1) {
        std::string message;
        answer = (target_.save(store_.current(), message) ? "OK " : "ERR ") + message;
    } else if (words[0] == "revert" && words.size() == 1) {
        answer = change(store_.differencesTo(store_.boot()), "revert");
    } else if (words[0] == "defaults" && words.size() == 1) {
        answer = change(store_.differencesTo(store_.teamFile()), "defaults");
    } else if (words[0] == "status" && words.size() == 1) {
        answer = "OK status\n" + target_.status();
    } else if (words[0] == "log" && words.size() == 2 &&
               (words[1] == "start" || words[1] == "stop")) {
        std::string message;
        answer = (target_.setLogging(words[1] == "start", message) ? "OK " : "ERR ") + message;
    } else if (words[0] == "arm" && words.size() == 1) {
        answer = flightCommand(GroundCommandKind::kArm, words[0]);
    } else if (words[0] == "disarm" && words.size() == 1) {
        answer = flightCommand(GroundCommandKind::kDisarm, words[0]);
    } else if (words[0] == "kill" && words.size() == 1) {
        answer = flightCommand(GroundCommandKind::kKill, words[0]);
    } else {
        const bool known = words[0] == "help" || words[0] == "list" || words[0] == "get" ||
                           words[0] == "save" || words[0] == "revert" || words[0] == "defaults" ||
                           words[0] == "status" || words[0] == "log";
        answer = known ? "ERR " + std::string(words[0]) + ": wrong arguments (help shows them)"
                       : "ERR unknown command \"" + std::string(words[0]) + "\" (help lists them)";
    }
    if (answer.compare(0, 3, "ERR") == 0) ++counters_.errors;
    return answer;
}

std::string ConsoleCommands::list(std::string_view prefix) const {
    std::string lines;
    int n = 0;
    for (const ParamSpec& spec : parameterTable()) {
        const std::string name = paramName(spec);
        if (name.compare(0, prefix.size(), prefix) != 0 || !paramApplies(spec, store_.current()))
            continue;
        lines += "\n" + describe(spec, store_.get(spec));
        ++n;
    }
    if (n == 0) return "ERR no parameter starts with \"" + std::string(prefix) + "\"";
    return "OK " + std::to_string(n) + " parameters" + lines;
}

std::string ConsoleCommands::get(std::string_view name) const {
    const ParamSpec* spec = findParameter(name);
    if (spec == nullptr || !paramApplies(*spec, store_.current()))
        return "ERR " + std::string(name) + ": unknown parameter (list shows them)";
    const Assignment a = store_.get(*spec);
    return "OK " + paramName(*spec) + " = " + formatValues(a.value.data(), a.width);
}

std::string ConsoleCommands::change(std::span<const Assignment> assignments, const char* what) {
    if (assignments.empty()) return std::string("OK ") + what + ": nothing to change";
    bool any_new = false;
    for (const Assignment& a : assignments) {
        const Assignment now = store_.get(*a.spec);
        for (int k = 0; k < a.width; ++k) any_new = any_new || now.value[k] != a.value[k];
    }
    if (!any_new) return "OK no change: every value is already in force";
    const auto prepared = store_.prepare(assignments, target_.armed());
    if (const auto* problem = std::get_if<ParamProblem>(&prepared)) return err(*problem);
    const Proposal& proposal = std::get<Proposal>(prepared);
    std::string why;
    if (!target_.apply(proposal.tunables, why)) return "ERR not applied: " + why;
    store_.commit(proposal);
    ++counters_.changes;
    std::string answer = "OK revision " + std::to_string(proposal.tunables.revision);
    const ParamChangeSet& set = proposal.tunables.changes;
    for (int k = 0; k < set.count; ++k) {
        const ParamChange& c = set.changes[k];
        const ParamSpec* spec = findParameter(c.name.data());
        answer += std::string("\n") + c.name.data() + " " +
                  formatValues(c.old_value.data(), c.width) + " -> " +
                  formatValues(c.new_value.data(), c.width) + " (" +
                  (spec ? paramApplyName(spec->apply) : "?") + ")";
    }
    if (proposal.tunables.followers.revision == proposal.tunables.revision)
        answer += "\npushed to every follower: the team arms once each has confirmed revision " +
                  std::to_string(proposal.tunables.revision) + " (status names any that has not)";
    return answer;
}

std::string ConsoleCommands::flightCommand(GroundCommandKind kind, std::string_view word) {
    if (!allow_flight_commands_)
        return "ERR " + std::string(word) +
               " is not allowed from the console (the board file's "
               "console.allow_flight_commands is false)";
    std::string message;
    return (target_.command(kind, message) ? "OK " : "ERR ") + message;
}

}  // namespace rigidlift::firmware::tuning
