// The ground station's motion capture from the live SIL's world
// (firmware/gcs/world_mocap.hpp): StartFrame every 100 ms until the first
// MocapFrame, fixes stamped with our clock at receipt, bad datagrams counted.
#include <deque>
#include <vector>

#include "firmware/gcs/world_mocap.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::firmware;
namespace wire = rigidlift::hal::host::wire;

namespace {

class ManualClock final : public hal::Clock {
  public:
    hal::Nanoseconds now() const noexcept override { return t; }
    hal::Nanoseconds t = 5'000'000'000;  // the gcs's clock is not the world's
};

class QueueLink final : public hal::DatagramLink {
  public:
    bool send(std::span<const std::uint8_t> d) noexcept override {
        sent.emplace_back(d.begin(), d.end());
        return true;
    }
    int receive(std::span<std::uint8_t> buffer) noexcept override {
        if (inbox.empty()) return 0;
        const std::vector<std::uint8_t> d = inbox.front();
        inbox.pop_front();
        if (d.size() > buffer.size()) return -1;
        std::copy(d.begin(), d.end(), buffer.begin());
        return static_cast<int>(d.size());
    }
    template <class M>
    void deliver(const M& m) {
        std::vector<std::uint8_t> d(wire::kMaxSize);
        d.resize(wire::encode(m, d));
        inbox.push_back(d);
    }
    std::vector<std::vector<std::uint8_t>> sent;
    std::deque<std::vector<std::uint8_t>> inbox;
};

constexpr hal::Nanoseconds kMs = 1'000'000;

}  // namespace

TEST_GROUP(WorldMocap) {
    ManualClock clock;
    QueueLink link;
};

TEST(WorldMocap, AsksTheWorldToStartEvery100msUntilTheFirstFrame) {
    WorldMocapSource source(link, clock);
    for (int k = 0; k < 1000; ++k) {  // 1 s at 1 kHz: t = 0, 0.1, ..., 0.9 s
        source.tick();
        clock.t += kMs;
    }
    CHECK_EQUAL(10u, link.sent.size());
    CHECK_EQUAL(10u, source.counters().start_sent);
    wire::Type type{};
    CHECK(wire::peek(link.sent[0], type) == wire::Status::kOk);
    CHECK(type == wire::Type::kStart);
    wire::StartFrame start;
    start.slot = 9;
    CHECK(wire::decode(link.sent[0], start) == wire::Status::kOk);
    CHECK_EQUAL(0, start.slot);
    MocapFix fix;
    CHECK_FALSE(source.poll(fix));
    CHECK_FALSE(source.started());

    wire::MocapFrame frame;
    frame.world_time = 0;
    frame.position = {0.5, -0.25, 0.1};
    frame.yaw = 0.3;
    link.deliver(frame);
    const hal::Nanoseconds arrival = clock.t;
    source.tick();
    CHECK(source.started());
    CHECK_EQUAL(arrival, source.firstFrameTime());
    CHECK(source.poll(fix));
    CHECK(fix.valid);
    CHECK_EQUAL(arrival, fix.time);  // our clock at receipt, not world_time
    DOUBLES_EQUAL(-0.25, fix.position.y(), 0.0);
    DOUBLES_EQUAL(0.3, fix.yaw, 0.0);
    CHECK_FALSE(source.poll(fix));  // once
    for (int k = 0; k < 500; ++k) {
        clock.t += kMs;
        source.tick();
    }
    CHECK_EQUAL(10u, link.sent.size());  // no StartFrame once started
}

TEST(WorldMocap, BadDatagramsAreCountedAndDropped) {
    WorldMocapSource source(link, clock);
    link.inbox.push_back({1, 2, 3, 4, 5, 6, 7, 8, 9, 10});  // no magic
    wire::MotorFrame motors;  // a valid wire message, but not one for us
    motors.slot = 1;
    link.deliver(motors);
    link.inbox.push_back(std::vector<std::uint8_t>(wire::kMaxSize + 1, 0));  // oversize
    wire::MocapFrame frame;
    frame.position = {1.0, 2.0, 3.0};
    link.deliver(frame);
    link.inbox.back().pop_back();  // one byte short
    link.deliver(frame);
    link.inbox.back().back() = 2;  // the last byte is `crashed`, a boolean
    source.tick();
    CHECK_EQUAL(4u, source.counters().bad);
    CHECK(source.counters().last_bad == wire::Status::kBadField);
    CHECK_EQUAL(1u, source.counters().oversize);
    CHECK_EQUAL(0u, source.counters().frames);
    MocapFix fix;
    CHECK_FALSE(source.poll(fix));
    CHECK_FALSE(source.started());
    link.deliver(frame);  // and a good one still gets through
    source.tick();
    CHECK_EQUAL(1u, source.counters().frames);
    CHECK(source.poll(fix));
    DOUBLES_EQUAL(3.0, fix.position.z(), 0.0);
}

// A flood at the ground station's world port: each tick reads at most
// hal::kMaxDatagramsPerTick datagrams; the rest wait, none is lost, and the
// fix is the newest frame read so far.
TEST(WorldMocap, EachTickReadsAtMostTheBoundAndTheRestWait) {
    WorldMocapSource source(link, clock);
    constexpr int kFrames = 2 * hal::kMaxDatagramsPerTick + 4;
    for (int i = 0; i < kFrames; ++i) {
        wire::MocapFrame frame;
        frame.position = {0.0, 0.0, static_cast<double>(i)};
        link.deliver(frame);
    }
    source.tick();
    CHECK_EQUAL(static_cast<std::uint64_t>(hal::kMaxDatagramsPerTick), source.counters().frames);
    CHECK_EQUAL(static_cast<std::size_t>(kFrames - hal::kMaxDatagramsPerTick), link.inbox.size());
    CHECK_EQUAL(1u, source.counters().ticks_at_bound);
    MocapFix fix;
    CHECK(source.poll(fix));
    DOUBLES_EQUAL(hal::kMaxDatagramsPerTick - 1, fix.position.z(), 0.0);
    source.tick();
    source.tick();  // bound + bound + 4: the third tick does not reach the bound
    CHECK_EQUAL(static_cast<std::uint64_t>(kFrames), source.counters().frames);
    CHECK(link.inbox.empty());
    CHECK_EQUAL(2u, source.counters().ticks_at_bound);
    CHECK(source.poll(fix));
    DOUBLES_EQUAL(kFrames - 1, fix.position.z(), 0.0);
}
