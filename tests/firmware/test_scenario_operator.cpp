// The scenario's operator (firmware/scenario/scenario_operator.hpp), shared by the
// lockstep simulator and rigidlift-gcs --scenario, against hand-derived
// times: arm at 0 and every 0.5 s while disarmed, take-off on the first
// "armed", events at their times, fault events ignored.
#include <string>
#include <vector>

#include "firmware/scenario/scenario_operator.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
using namespace rigidlift::firmware::scenario;

namespace {

constexpr hal::Nanoseconds kMs = 1'000'000;

struct Sent {
    hal::Nanoseconds t;
    link::Command command;
};

// Runs the operator at 1 kHz to `end_ms`; the leader is disarmed until
// `armed_at_ms` (never when negative), armed from then on.
std::vector<Sent> fly(const Scenario& s, int end_ms, int armed_at_ms) {
    ScenarioOperator op(s);
    std::vector<Sent> out;
    for (int k = 0; k <= end_ms; ++k) {
        const Mode mode = armed_at_ms >= 0 && k >= armed_at_ms ? Mode::kArmed : Mode::kDisarmed;
        op.update(k * kMs, mode, [&](link::Command c) { out.push_back({k * kMs, c}); });
    }
    return out;
}

void expectSent(const std::vector<Sent>& got, const std::vector<Sent>& want) {
    std::string text;
    for (const Sent& s : got)
        text += std::to_string(s.t / kMs) + "ms:" + std::to_string(int(s.command)) + " ";
    CHECK_EQUAL_TEXT(want.size(), got.size(), text.c_str());
    for (std::size_t k = 0; k < want.size() && k < got.size(); ++k) {
        CHECK_EQUAL_TEXT(want[k].t, got[k].t, text.c_str());
        CHECK_TEXT(want[k].command == got[k].command, text.c_str());
    }
}

ScenarioEvent event(double t, EventKind kind, double duration = 0.0) {
    ScenarioEvent e;
    e.t = t;
    e.kind = kind;
    e.duration = duration;
    e.vehicle = 2;
    return e;
}

}  // namespace

TEST_GROUP(ScenarioOperator){};

TEST(ScenarioOperator, ArmRepeatsEveryHalfSecondUntilArmedThenTakesOffOnce) {
    Scenario s;
    // Disarmed until 1.2 s: arms at 0, 0.5 and 1.0 s; take-off at 1.2 s; nothing after.
    expectSent(fly(s, 3000, 1200), {{0, link::Command::kArm},
                                    {500 * kMs, link::Command::kArm},
                                    {1000 * kMs, link::Command::kArm},
                                    {1200 * kMs, link::Command::kTakeoff}});
}

TEST(ScenarioOperator, NeverArmedKeepsAsking) {
    Scenario s;
    const std::vector<Sent> got = fly(s, 2100, -1);
    expectSent(got, {{0, link::Command::kArm},
                     {500 * kMs, link::Command::kArm},
                     {1000 * kMs, link::Command::kArm},
                     {1500 * kMs, link::Command::kArm},
                     {2000 * kMs, link::Command::kArm}});
}

TEST(ScenarioOperator, WithoutAutoTakeoffArmedStaysArmed) {
    Scenario s;
    s.auto_takeoff = false;
    expectSent(fly(s, 3000, 300), {{0, link::Command::kArm}});
}

TEST(ScenarioOperator, EventsAtTheirTimesFaultsIgnored) {
    Scenario s;
    s.events = {event(0.0, EventKind::kArm),
                event(0.25, EventKind::kMocapDropout, 0.5),
                event(0.3, EventKind::kImuFault, 1.0),
                event(0.4, EventKind::kFollowerLinkLoss, 1.0),
                event(0.45, EventKind::kGroundLinkLoss, 1.0),
                event(0.5, EventKind::kImuStuck, 1.0),
                event(0.55, EventKind::kEscSilent, 1.0),
                event(0.6, EventKind::kRotorThrust, 1.0),
                event(2.0, EventKind::kLand),
                event(2.5005, EventKind::kDisarm)};
    // Armed at 0.2 s: the initial arm, then the t = 0 arm event in the same
    // tick, take-off at 0.2 s, land at 2.0 s, disarm at the first tick at or
    // after 2.5005 s (2.501 s).
    expectSent(fly(s, 3000, 200), {{0, link::Command::kArm},
                                   {0, link::Command::kArm},
                                   {200 * kMs, link::Command::kTakeoff},
                                   {2000 * kMs, link::Command::kLand},
                                   {2501 * kMs, link::Command::kDisarm}});
}

TEST(ScenarioOperator, AnOperatorTakeoffKillOrDisarmEventEndsTheAutomaticArming) {
    Scenario s;
    s.events = {event(0.7, EventKind::kKill)};
    // Never armed: arms at 0 and 0.5 s, the kill at 0.7 s, then no more arms.
    expectSent(fly(s, 2000, -1), {{0, link::Command::kArm},
                                  {500 * kMs, link::Command::kArm},
                                  {700 * kMs, link::Command::kKill}});
    s.events = {event(0.2, EventKind::kTakeoff)};
    expectSent(fly(s, 2000, 600), {{0, link::Command::kArm}, {200 * kMs, link::Command::kTakeoff}});
}

TEST(ScenarioOperator, ALateCallSendsOneArmNotABurst) {
    Scenario s;
    ScenarioOperator op(s);
    std::vector<Sent> out;
    auto at = [&](hal::Nanoseconds t) {
        op.update(t, Mode::kDisarmed, [&](link::Command c) { out.push_back({t, c}); });
    };
    at(0);
    at(1700 * kMs);  // 1.7 s without a call: the 0.5, 1.0 and 1.5 s repeats are one
    at(1999 * kMs);
    at(2000 * kMs);
    expectSent(out, {{0, link::Command::kArm},
                     {1700 * kMs, link::Command::kArm},
                     {2000 * kMs, link::Command::kArm}});
}
