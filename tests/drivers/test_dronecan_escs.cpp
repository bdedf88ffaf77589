// DroneCanEscs against the simulated CAN bus with four DroneCAN ESC models
// (hal/host), a recording RotorSink and a manual (lockstep) clock. Each tick:
// the driver's write(), then the bus step (models hear it and answer), then
// 1 ms passes.
#include <vector>

#include "drivers/dronecan/messages.hpp"
#include "drivers/dronecan/transport.hpp"
#include "drivers/dronecan_escs.hpp"
#include "hal/host/esc_model.hpp"
#include "hal/host/lockstep_clock.hpp"
#include "hal/host/sim_can_bus.hpp"

#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::drivers;
using hal::host::EscModel;
using hal::host::EscModelConfig;
using hal::host::EscModelFault;

namespace {

constexpr hal::Nanoseconds kMs = 1'000'000;

struct RecordingSink final : hal::host::RotorSink {
    std::array<double, 4> command{};
    std::array<bool, 4> running{};
    void setRotor(int rotor, double c, bool run) noexcept override {
        command[rotor] = c;
        running[rotor] = run;
    }
};

struct Recorder final : hal::host::CanFrameObserver {
    std::vector<hal::CanFrame> from_driver;
    void onBusFrame(hal::Nanoseconds, const hal::CanFrame& f, bool driver) noexcept override {
        if (driver) from_driver.push_back(f);
    }
};

int dataType(const hal::CanFrame& f) {
    return static_cast<int>((f.id >> 8) & 0xFFFF);
}

}  // namespace

TEST_GROUP(DroneCanEscs) {
    hal::host::LockstepClock clock;
    hal::host::SimCanBus bus{clock};
    RecordingSink sink;
    Recorder recorder;
    DroneCanEscConfig config;
    std::vector<EscModel*> models;
    DroneCanEscs* escs = nullptr;

    void setup() override {
        // Mixer rotor k is ESC index esc_index[k]: rotor 0 -> 2, 1 -> 0, 2 -> 3, 3 -> 1.
        config.esc_index = {2, 0, 3, 1};
        config.rpm_per_command = 20000.0;  // what the models do (EscModelConfig default)
        const char* why = nullptr;
        CHECK(checkDroneCanEscConfig(config, why));
        for (int k = 0; k < 4; ++k) {
            EscModelConfig m;
            m.node_id = 20 + k;
            m.esc_index = config.esc_index[k];
            m.rotor = k;
            models.push_back(new EscModel(bus, sink, m));
        }
        bus.setObserver(&recorder);
        escs = new DroneCanEscs(bus.driverEndpoint(), clock, config);
    }
    void teardown() override {
        delete escs;
        for (EscModel* m : models) delete m;
    }
    void tick(const hal::RotorCommands& c, bool armed, int n = 1) {
        for (int k = 0; k < n; ++k) {
            escs->write(c, armed);
            bus.step();
            clock.advance(kMs);
        }
    }
};

TEST(DroneCanEscs, ConfigChecks) {
    DroneCanEscConfig c;
    const char* why = nullptr;
    c.esc_index = {0, 1, 1, 3};
    CHECK_FALSE(checkDroneCanEscConfig(c, why));
    c = DroneCanEscConfig{};
    c.node_id = 0;
    CHECK_FALSE(checkDroneCanEscConfig(c, why));
}

TEST(DroneCanEscs, CommandsArriveInEscIndexOrder) {
    const hal::RotorCommands c{0.1, 0.2, 0.3, 0.4};
    tick(c, true, 5);
    // round(8191 c): 0.1 -> 819 (819.1), 0.2 -> 1638 (1638.2), 0.3 -> 2457
    // (2457.3), 0.4 -> 3276 (3276.4). cmd[esc_index[k]] = value_k:
    // cmd = [rotor 1, rotor 3, rotor 0, rotor 2] = [1638, 3276, 819, 2457].
    const std::array<int, 4> expected{1638, 3276, 819, 2457};
    for (int i = 0; i < 4; ++i) CHECK_EQUAL(expected[i], escs->lastRawCommand()[i]);
    // On the wire: the first frame of the run is a RawCommand, tid 0, single frame.
    const hal::CanFrame& first = recorder.from_driver.front();
    CHECK_EQUAL(dronecan::kRawCommandId, dataType(first));
    CHECK_EQUAL(1, static_cast<int>(first.id & 0x7F));  // node id 1
    CHECK_EQUAL(8, first.size);
    CHECK_EQUAL(0xC0, first.data[7]);
    dronecan::RawCommand raw;
    CHECK(dronecan::decodeRawCommand(first.data.data(), 7, raw));
    for (int i = 0; i < 4; ++i) CHECK_EQUAL(expected[i], raw.cmd[i]);
    // Each model drives its own rotor with its index's value / 8191.
    for (int k = 0; k < 4; ++k) {
        DOUBLES_EQUAL(expected[config.esc_index[k]] / 8191.0, sink.command[k], 1e-12);
        CHECK(sink.running[k]);
    }
    // Disarmed: zeros whatever the commands.
    tick(c, false, 1);
    for (int i = 0; i < 4; ++i) CHECK_EQUAL(0, escs->lastRawCommand()[i]);
    // Out-of-range commands clamp to [0, 1].
    tick({-0.5, 1.5, 0.0, 1.0}, true, 1);
    CHECK_EQUAL(8191, escs->lastRawCommand()[0]);  // rotor 1 (1.5) is index 0
    CHECK_EQUAL(0, escs->lastRawCommand()[2]);     // rotor 0 (-0.5) is index 2
}

TEST(DroneCanEscs, TransferIdsIncrementPerDataTypeAndNodeStatusAt1Hz) {
    tick({}, false, 1001);
    int raw = 0, arming = 0, node = 0;
    for (const hal::CanFrame& f : recorder.from_driver) {
        const int tid = f.data[f.size - 1] & 0x1F;
        // The count outside the macro: CHECK_EQUAL evaluates its arguments again
        // to print them, which would count a failing frame twice.
        int* count = dataType(f) == dronecan::kRawCommandId     ? &raw
                     : dataType(f) == dronecan::kArmingStatusId ? &arming
                     : dataType(f) == dronecan::kNodeStatusId   ? &node
                                                                : nullptr;
        if (count == nullptr) continue;
        CHECK_EQUAL(*count % 32, tid);
        ++*count;
    }
    CHECK_EQUAL(1001, raw);
    CHECK_EQUAL(11, arming);  // t = 0, 100, ..., 1000 ms: 10 Hz
    CHECK_EQUAL(2, node);     // t = 0 and 1000 ms
}

TEST(DroneCanEscs, MissingBeforeTheFirstStatusThenHealthy) {
    CHECK_EQUAL(static_cast<int>(hal::EscFault::kMissing), static_cast<int>(escs->health().fault));
    tick({}, false, 3);  // the models' first Status (poll 1) is read on tick 2
    CHECK_EQUAL(static_cast<int>(hal::EscFault::kNone), static_cast<int>(escs->health().fault));
    for (int k = 0; k < 4; ++k) {
        const EscTelemetry t = escs->telemetry(k);
        CHECK(t.seen);
        CHECK_EQUAL(20 + k, t.node_id);  // index -> rotor mapping of the Status
        DOUBLES_EQUAL(16.0, t.voltage, 0.0);
        DOUBLES_EQUAL(310.0, t.temperature, 0.0);
    }
    CHECK_EQUAL(0u, escs->receiverCounters().bad_crc);
}

TEST(DroneCanEscs, SilentEscIsMissing) {
    tick({}, false, 50);
    models[2]->setFault(EscModelFault::kSilent);
    tick({}, false, 150);  // 150 ms < status_timeout 200 ms (+ the last 20 ms period)
    CHECK_EQUAL(static_cast<int>(hal::EscFault::kNone), static_cast<int>(escs->health().fault));
    tick({}, false, 100);
    CHECK_EQUAL(static_cast<int>(hal::EscFault::kMissing), static_cast<int>(escs->health().fault));
    CHECK_EQUAL(2, escs->health().rotor);
}

TEST(DroneCanEscs, RisingErrorCount) {
    tick({}, false, 50);
    models[1]->setFault(EscModelFault::kErrorCount);
    tick({}, false, 25);  // one Status with a rise (every 20 ms): one rise is not yet a fault
    CHECK_EQUAL(static_cast<int>(hal::EscFault::kNone), static_cast<int>(escs->health().fault));
    tick({}, false, 40);  // two more rises within 1 s
    CHECK_EQUAL(static_cast<int>(hal::EscFault::kErrorCount),
                static_cast<int>(escs->health().fault));
    CHECK_EQUAL(1, escs->health().rotor);
    CHECK(escs->telemetry(1).error_count >= 2u);
    // It stops rising: after error_window (1 s) the fault clears.
    models[1]->setFault(EscModelFault::kNone);
    tick({}, false, 1100);
    CHECK_EQUAL(static_cast<int>(hal::EscFault::kNone), static_cast<int>(escs->health().fault));
}

// One fault is reported: a silent rotor (which the leader allocates around)
// before a lower-numbered rotor that only counts errors.
TEST(DroneCanEscs, ASilentRotorIsReportedBeforeAnotherOnesErrors) {
    tick({}, false, 50);
    models[0]->setFault(EscModelFault::kErrorCount);
    models[3]->setFault(EscModelFault::kSilent);
    tick({}, false, 300);  // past status_timeout, and three error rises on rotor 0
    CHECK_EQUAL(static_cast<int>(hal::EscFault::kMissing), static_cast<int>(escs->health().fault));
    CHECK_EQUAL(3, escs->health().rotor);
}

TEST(DroneCanEscs, StuckRpm) {
    tick({}, false, 50);
    models[3]->setFault(EscModelFault::kStuckRpm);  // stuck at 0 rpm
    const hal::RotorCommands c{0.5, 0.5, 0.5, 0.5};
    tick(c, true, 400);  // within rpm_grace (500 ms): the others spin up, 3 is not yet a fault
    CHECK_EQUAL(static_cast<int>(hal::EscFault::kNone), static_cast<int>(escs->health().fault));
    // Healthy ones: 20000 * 0.5 = 10000 rpm after 8 time constants of 50 ms.
    CHECK(std::abs(escs->telemetry(0).rpm - 10000) < 50);
    tick(c, true, 200);
    CHECK_EQUAL(static_cast<int>(hal::EscFault::kRpmMismatch),
                static_cast<int>(escs->health().fault));
    CHECK_EQUAL(3, escs->health().rotor);
    // Below rpm_check_min_command it is not checked.
    tick({0.1, 0.1, 0.1, 0.1}, true, 1);
    CHECK_EQUAL(static_cast<int>(hal::EscFault::kNone), static_cast<int>(escs->health().fault));
}

TEST(DroneCanEscs, CorruptedStatusFramesAreDroppedSoTheEscGoesMissing) {
    tick({}, false, 50);
    models[0]->setFault(EscModelFault::kCorruptCrc);
    tick({}, false, 300);
    CHECK(escs->receiverCounters().bad_crc >= 10u);  // 300 ms at 50 Hz
    CHECK_EQUAL(static_cast<int>(hal::EscFault::kMissing), static_cast<int>(escs->health().fault));
    CHECK_EQUAL(0, escs->health().rotor);
}

TEST(DroneCanEscs, BusOff) {
    tick({}, false, 50);
    bus.setBusOff(true);
    tick({}, false, 1);
    CHECK_EQUAL(static_cast<int>(hal::EscFault::kBusOff), static_cast<int>(escs->health().fault));
    CHECK_EQUAL(-1, escs->health().rotor);
    CHECK(escs->counters().send_failures > 0u);
    bus.setBusOff(false);
    tick({}, false, 5);
    CHECK_EQUAL(static_cast<int>(hal::EscFault::kNone), static_cast<int>(escs->health().fault));
    CHECK_EQUAL(1u, bus.driverEndpoint().status().restarts);
}

TEST(DroneCanEscs, DisarmSendsZerosThenArmingStatusZero) {
    tick({0.5, 0.5, 0.5, 0.5}, true, 30);
    for (int k = 0; k < 4; ++k) CHECK(sink.running[k]);
    recorder.from_driver.clear();
    escs->write({0.5, 0.5, 0.5, 0.5}, false);
    // First the zero RawCommand (7 zero bytes + tail), then ArmingStatus 0, in the same call.
    CHECK(recorder.from_driver.size() >= 2u);
    const hal::CanFrame& raw = recorder.from_driver[0];
    CHECK_EQUAL(dronecan::kRawCommandId, dataType(raw));
    for (int k = 0; k < 7; ++k) CHECK_EQUAL(0, raw.data[k]);
    const hal::CanFrame& arm = recorder.from_driver[1];
    CHECK_EQUAL(dronecan::kArmingStatusId, dataType(arm));
    CHECK_EQUAL(2, arm.size);
    CHECK_EQUAL(0, arm.data[0]);
    bus.step();
    for (int k = 0; k < 4; ++k) {
        CHECK_FALSE(sink.running[k]);
        CHECK_FALSE(models[k]->armed());
    }
    // stop(): the same two frames at once, even when already disarmed.
    recorder.from_driver.clear();
    escs->stop();
    CHECK_EQUAL(2u, recorder.from_driver.size());
    CHECK_EQUAL(dronecan::kRawCommandId, dataType(recorder.from_driver[0]));
    CHECK_EQUAL(dronecan::kArmingStatusId, dataType(recorder.from_driver[1]));
}

TEST(DroneCanEscs, ModelTimeoutStopsAndHoldVariantHolds) {
    EscModelConfig hold = models[1]->config();
    hold.hold_on_timeout = true;
    // An ESC like models[1] that holds, on a bus of its own fed by hand.
    hal::host::SimCanBus bus2{clock};
    RecordingSink sink2;
    EscModel holding(bus2, sink2, hold);
    hal::CanFrame frame;
    tick({0.5, 0.5, 0.5, 0.5}, true, 50);
    // Feed the holding ESC the same traffic by hand: ArmingStatus 255, RawCommand.
    std::uint8_t payload[7];
    const int values[] = {4096, 4096, 4096, 4096};
    dronecan::encodeRawCommand(values, 4, payload);
    dronecan::encodeTransfer(dronecan::composeMessageId(7, dronecan::kRawCommandId, 1), 0, payload,
                             7, 0, &frame, 1);
    hal::CanFrame arm;
    std::uint8_t a[1] = {255};
    dronecan::encodeTransfer(dronecan::composeMessageId(7, dronecan::kArmingStatusId, 1), 0, a, 1,
                             0, &arm, 1);
    bus2.driverEndpoint().send(arm);
    bus2.driverEndpoint().send(frame);
    bus2.step();
    DOUBLES_EQUAL(4096 / 8191.0, sink2.command[1], 1e-12);
    // Commands stop (the driver is no longer called): 250 ms later.
    for (int k = 0; k < 250; ++k) {
        clock.advance(kMs);
        bus.step();
        bus2.step();
    }
    // The default ESC (timeout 200 ms) stopped its rotor...
    CHECK_FALSE(sink.running[0]);
    DOUBLES_EQUAL(0.0, sink.command[0], 0.0);
    // ...the holding one keeps the last throttle.
    CHECK(sink2.running[1]);
    DOUBLES_EQUAL(4096 / 8191.0, sink2.command[1], 1e-12);
}

TEST(DroneCanEscs, ModelRequiresArming) {
    // Throttle without ArmingStatus 255 is ignored (AM32's REQUIRE_ARMING).
    hal::host::SimCanBus bus2{clock};
    RecordingSink sink2;
    EscModelConfig m;
    m.esc_index = 0;
    m.rotor = 0;
    EscModel esc(bus2, sink2, m);
    std::uint8_t payload[7];
    const int values[] = {8191, 0, 0, 0};
    dronecan::encodeRawCommand(values, 4, payload);
    hal::CanFrame frame;
    dronecan::encodeTransfer(dronecan::composeMessageId(7, dronecan::kRawCommandId, 1), 0, payload,
                             7, 0, &frame, 1);
    bus2.driverEndpoint().send(frame);
    bus2.step();
    CHECK_EQUAL(8191, esc.lastRawValue());
    CHECK_FALSE(sink2.running[0]);
    m.requires_arming = false;
    EscModel free_esc(bus2, sink2, m);
    bus2.driverEndpoint().send(frame);
    bus2.step();
    CHECK(sink2.running[0]);
}

TEST(DroneCanEscs, ADisarmLostOnTheBusIsSentAgainAtTheNextWrite) {
    const hal::RotorCommands c{0.3, 0.3, 0.3, 0.3};
    tick(c, true, 20);
    for (EscModel* m : models) CHECK(m->armed());
    // The disarm's frames cannot go out (bus off): RawCommand zeros and
    // ArmingStatus 0 both fail.
    bus.setBusOff(true);
    escs->write({}, false);
    bus.setBusOff(false);
    bus.step();
    for (EscModel* m : models) CHECK(m->armed());  // nothing reached them
    // The next write says it again at once, not one arming period (100 ms) later.
    recorder.from_driver.clear();
    clock.advance(kMs);
    tick({}, false, 1);
    int arming = 0;
    for (const hal::CanFrame& f : recorder.from_driver)
        arming += dataType(f) == drivers::dronecan::kArmingStatusId;
    CHECK_EQUAL(1, arming);
    for (EscModel* m : models) {
        CHECK_FALSE(m->armed());
        DOUBLES_EQUAL(0.0, m->throttle(), 0.0);
    }
    // stop() reports whether both frames left.
    bus.setBusOff(true);
    CHECK_FALSE(escs->stop());
    bus.setBusOff(false);
    CHECK(escs->stop());
}
