#include "firmware/tuning/param_store.hpp"

#include <charconv>
#include <cstdio>
#include <cstring>

#include "firmware/config/role_params.hpp"

namespace rigidlift::firmware::tuning {
namespace {

bool parseNumber(std::string_view word, double& out) {
    const char* end = word.data() + word.size();
    const auto [ptr, ec] = std::from_chars(word.data(), end, out);
    return ec == std::errc() && ptr == end;
}

bool sameValues(const double* a, const double* b, int width) {
    for (int k = 0; k < width; ++k)
        if (a[k] != b[k]) return false;  // exact: a set of the same bits is no change
    return true;
}

}  // namespace

std::string paramName(const ParamSpec& spec) {
    return std::string(spec.table) + "." + spec.key;
}

std::string formatValues(const double* values, int width) {
    std::string s;
    for (int k = 0; k < width; ++k) {
        char text[32];
        std::snprintf(text, sizeof text, "%.9g", values[k]);
        if (k > 0) s += ' ';
        s += text;
    }
    return s;
}

ParamStore::ParamStore(const BoardConfig& boot, const BoardConfig& team_file)
    : boot_(boot), team_file_(team_file), current_(boot), followers_(makeFollowerTunables(boot)) {
    followers_.revision = revision_;
}

std::variant<std::vector<Assignment>, ParamProblem> ParamStore::parse(
    std::span<const std::string_view> words) const {
    std::vector<Assignment> out;
    std::size_t i = 0;
    if (words.empty()) return ParamProblem{"", "expects NAME VALUE... [NAME VALUE...]"};
    while (i < words.size()) {
        const std::string name(words[i]);
        const ParamSpec* spec = findParameter(name);
        if (spec == nullptr || !paramApplies(*spec, current_))
            return ParamProblem{
                name, spec == nullptr ? "unknown parameter (list shows them)"
                                      : "this team has " + std::to_string(current_.vehicle_count) +
                                            " vehicles (list shows its parameters)"};
        if (!spec->tunable())
            return ParamProblem{name,
                                "is read at boot only (the team's geometry, ids and "
                                "network are not tunable at run time)"};
        Assignment a;
        a.spec = spec;
        a.width = paramWidth(spec->shape);
        ++i;
        int got = 0;
        while (i < words.size() && findParameter(words[i]) == nullptr) {
            if (got == a.width)
                return ParamProblem{name, "takes " + std::to_string(a.width) + " value" +
                                              (a.width == 1 ? "" : "s") + " (got more)"};
            if (!parseNumber(words[i], a.value[got]))
                return ParamProblem{name, "\"" + std::string(words[i]) + "\" is not a number"};
            ++got;
            ++i;
        }
        if (got != a.width)
            return ParamProblem{name, "takes " + std::to_string(a.width) + " value" +
                                          (a.width == 1 ? "" : "s") + " (got " +
                                          std::to_string(got) + ")"};
        if (auto problem = checkParamValue(*spec, std::span<const double>(a.value.data(), a.width)))
            return *problem;
        for (const Assignment& earlier : out)
            if (earlier.spec == spec) return ParamProblem{name, "is set twice in one change"};
        if (out.size() == static_cast<std::size_t>(kMaxParamChanges))
            return ParamProblem{name, "one change sets at most " +
                                          std::to_string(kMaxParamChanges) + " parameters"};
        out.push_back(a);
    }
    return out;
}

std::variant<Proposal, ParamProblem> ParamStore::prepare(std::span<const Assignment> change,
                                                         bool armed) const {
    Proposal p{current_, {}};
    ParamChangeSet changes;
    bool requires_disarmed = false;
    for (const Assignment& a : change) {
        if (a.spec == nullptr || !a.spec->tunable())
            return ParamProblem{a.spec ? paramName(*a.spec) : "?", "is not tunable at run time"};
        if (auto problem =
                checkParamValue(*a.spec, std::span<const double>(a.value.data(), a.width)))
            return *problem;
        double* target = a.spec->field(p.config);
        if (sameValues(target, a.value.data(), a.width)) continue;
        if (a.spec->guard == ParamGuard::kDisarmed) {
            if (armed)
                return ParamProblem{
                    paramName(*a.spec),
                    std::string("is refused while armed or flying: ") + a.spec->guard_reason};
            requires_disarmed = true;
        }
        if (changes.count == kMaxParamChanges)
            return ParamProblem{
                paramName(*a.spec),
                "one change sets at most " + std::to_string(kMaxParamChanges) + " parameters"};
        ParamChange& c = changes.changes[changes.count++];
        const std::string name = paramName(*a.spec);
        std::strncpy(c.name.data(), name.c_str(), c.name.size() - 1);
        c.width = a.width;
        c.from_slow_step = a.spec->apply == ParamApply::kPositionStep;
        for (int k = 0; k < a.width; ++k) {
            c.old_value[k] = target[k];
            c.new_value[k] = a.value[k];
            target[k] = a.value[k];
        }
    }
    if (changes.count == 0) return ParamProblem{"", "no change: every value is already in force"};
    if (auto problem = checkParameterSet(p.config)) return *problem;
    const LeaderParams params = makeLeaderParams(p.config);
    p.tunables = params.tunables;
    p.tunables.revision = revision_ + 1;
    // The followers' revision moves only with their values: a change of the
    // leader's own gains needs no push and no new confirmation.
    const FollowerTunables& f = p.tunables.followers;
    const bool followers_same = f.machine.command_timeout == followers_.machine.command_timeout &&
                                f.machine.command_hold == followers_.machine.command_hold &&
                                f.idle_command == followers_.idle_command;
    p.tunables.followers.revision = followers_same ? followers_.revision : p.tunables.revision;
    p.tunables.changes = changes;
    p.tunables.requires_disarmed = requires_disarmed;
    return p;
}

std::vector<Assignment> ParamStore::differencesTo(const BoardConfig& target) const {
    std::vector<Assignment> out;
    for (const ParamSpec& spec : parameterTable()) {
        if (!spec.tunable() || !paramApplies(spec, current_)) continue;
        const Assignment want = [&] {
            Assignment a;
            a.spec = &spec;
            a.width = paramWidth(spec.shape);
            const double* v = spec.value(target);
            for (int k = 0; k < a.width; ++k) a.value[k] = v[k];
            return a;
        }();
        if (!sameValues(spec.value(current_), want.value.data(), want.width)) out.push_back(want);
    }
    return out;
}

void ParamStore::commit(const Proposal& proposal) {
    current_ = proposal.config;
    revision_ = proposal.tunables.revision;
    followers_ = proposal.tunables.followers;
}

Assignment ParamStore::get(const ParamSpec& spec) const {
    Assignment a;
    a.spec = &spec;
    a.width = paramWidth(spec.shape);
    const double* v = spec.value(current_);
    for (int k = 0; k < a.width; ++k) a.value[k] = v[k];
    return a;
}

}  // namespace rigidlift::firmware::tuning
