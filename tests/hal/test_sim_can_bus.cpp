// The simulated CAN bus (hal/host/sim_can_bus) and the candump log
// (hal/host/candump_log): delivery order and timing, bus-off, the candump -l
// line format.
#include <cstdio>
#include <cstring>
#include <string>

#include "hal/host/candump_log.hpp"
#include "hal/host/lockstep_clock.hpp"
#include "hal/host/sim_can_bus.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift::hal;
using namespace rigidlift::hal::host;

namespace {

struct EchoNode final : CanNode {
    SimCanBus& bus;
    int heard = 0;
    int polls = 0;
    explicit EchoNode(SimCanBus& b) : bus(b) { bus.attach(*this); }
    void onFrame(const CanFrame& f, Nanoseconds) noexcept override {
        ++heard;
        CanFrame echo = f;
        echo.data[0] = static_cast<std::uint8_t>(echo.data[0] + 1);
        bus.transmit(echo);
    }
    void poll(Nanoseconds) noexcept override { ++polls; }
};

}  // namespace

TEST_GROUP(SimCanBus){};

TEST(SimCanBus, DeliversOnStepAndAnswersNextRead) {
    LockstepClock clock;
    SimCanBus bus(clock);
    EchoNode node(bus);
    CanFrame f;
    f.id = 0x1404067F;
    f.size = 1;
    f.data[0] = 5;
    CHECK(bus.driverEndpoint().send(f));
    CHECK_EQUAL(0, node.heard);  // not before step()
    CanFrame in;
    CHECK_FALSE(bus.driverEndpoint().receive(in));
    bus.step();
    CHECK_EQUAL(1, node.heard);
    CHECK_EQUAL(1, node.polls);
    CHECK(bus.driverEndpoint().receive(in));
    CHECK_EQUAL(6, in.data[0]);
    CHECK_FALSE(bus.driverEndpoint().receive(in));
    // Bus-off: sends fail and are counted; a restart is counted.
    bus.setBusOff(true);
    CHECK_FALSE(bus.driverEndpoint().send(f));
    CHECK(bus.driverEndpoint().status().bus_off);
    CHECK_EQUAL(1u, bus.driverEndpoint().status().send_failures);
    bus.setBusOff(false);
    CHECK_EQUAL(1u, bus.driverEndpoint().status().restarts);
    // A full queue refuses and counts.
    int accepted = 0;
    while (bus.driverEndpoint().send(f)) ++accepted;
    CHECK_EQUAL(SimCanBus::kQueueCapacity, accepted);
}

TEST(SimCanBus, CandumpLineFormat) {
    // protocols.md A5's frame at 1700000000.123456 s on can1:
    // "(1700000000.123456) can1 1404067F#135B055FF3C75DD3".
    CanFrame f;
    f.id = 0x1404067F;
    f.size = 8;
    const std::uint8_t bytes[] = {0x13, 0x5B, 0x05, 0x5F, 0xF3, 0xC7, 0x5D, 0xD3};
    std::memcpy(f.data.data(), bytes, 8);
    char line[96];
    const std::size_t n = formatCandumpLine(line, sizeof line, 1700000000123456789LL, "can1", f);
    STRCMP_EQUAL("(1700000000.123456) can1 1404067F#135B055FF3C75DD3\n",
                 std::string(line, n).c_str());
    // Eight hex digits even for a small id; microseconds zero-padded; empty data.
    CanFrame small;
    small.id = 0x15516;
    small.size = 0;
    const std::size_t m = formatCandumpLine(line, sizeof line, 2000007000LL, "can2", small);
    STRCMP_EQUAL("(2.000007) can2 00015516#\n", std::string(line, m).c_str());
    CHECK_EQUAL(0u, formatCandumpLine(line, 10, 0, "can1", f));  // too small
}

TEST(SimCanBus, CandumpLogObservesTheBus) {
    LockstepClock clock(1500 * 1000);  // 1.5 ms
    SimCanBus bus(clock);
    EchoNode node(bus);
    std::FILE* file = std::tmpfile();
    CandumpLog log(file, "can1", 1700000000LL * 1000000000LL);
    bus.setObserver(&log);
    CanFrame f;
    f.id = 0x07044C01;
    f.size = 2;
    f.data[0] = 0xFF;
    f.data[1] = 0xC0;
    bus.driverEndpoint().send(f);
    bus.step();  // the echo: 0x00 0xC0 (0xFF + 1 wraps)
    CHECK_EQUAL(2u, log.lines());
    CHECK(log.flush());
    std::rewind(file);
    char text[256] = {};
    const std::size_t n = std::fread(text, 1, sizeof text - 1, file);
    std::fclose(file);
    STRCMP_EQUAL(
        "(1700000000.001500) can1 07044C01#FFC0\n"
        "(1700000000.001500) can1 07044C01#00C0\n",
        std::string(text, n).c_str());
}
